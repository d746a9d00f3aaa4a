#!/usr/bin/env python3
"""Writes one native dteach CSV log again in the layouts of the loggers people really use, with
Python's csv module (a writer dteach did not write), for the column-map tests:

  libfranka.csv       libfranka logToCSV (newer releases: "time,success_rate,state.q[0],..."):
                      all 87 columns, time in ms since robot start, values at ostream's default
                      6 significant digits, one dropped packet (row) per second
  libfranka_old.csv   the same in libfranka 0.x's header spelling ("state.q[0], state.q[1], ...")
  franka_ros.csv      franka_msgs/FrankaState exported with `rostopic echo -p`: every field of
                      the message, header stamps in ns since the epoch with +-30 us jitter
  joint_states.csv    sensor_msgs/JointState exported with `rostopic echo -p` (effort = tau_J)
  logger.csv          a hand-written logger: time_ns (epoch), degrees, 1-based
                      panda_joint<j>_position/_velocity, 0-based tau_ext_hat_filtered_<j> with
                      the opposite sign; logger_columns.yaml is its column map
  ms_as_s.csv         the native layout with t in ms (a unit mistake)
  degrees.csv         the native layout with q and dq in degrees (a unit mistake)

The layouts follow the writers' documented field orders (libfranka src/log.cpp and
src/logging/robot_state_log.cpp; franka_msgs/msg/FrankaState.msg; rostopic's -p output: one
column per array element, the index appended to the field name). Usage:
  foreign_logs.py NATIVE.csv OUTDIR
The native log's time steps must be whole milliseconds (libfranka's time base).
"""
import csv
import math
import os
import sys

EPOCH_NS = 1702800000000000000  # 2023-12-17T08:00:00Z
DOF = 7


def read_native(path):
    meta, rows, header = [], [], None
    with open(path, newline="") as f:
        for line in f:
            if line.startswith("#"):
                meta.append(line.rstrip("\n"))
                continue
            if header is None:
                header = line.strip().split(",")
                continue
            if line.strip():
                rows.append(line.strip().split(","))
    cols = {name: i for i, name in enumerate(header)}
    out = []
    for r in rows:
        rec = {"t": float(r[cols["t"]])}
        for ch in ("q", "dq", "tau_J", "tau_ext"):
            rec[ch] = [float(r[cols[f"{ch}{j + 1}"]]) for j in range(DOF)]
        rec["state"] = r[cols["state"]] if "state" in cols else "locked"
        out.append(rec)
    return meta, header, rows, out


class Lcg:
    """A fixed pseudo-random sequence (Numerical Recipes' LCG), so the files are reproducible."""

    def __init__(self, seed):
        self.x = seed

    def uniform(self, lo, hi):
        self.x = (1664525 * self.x + 1013904223) % 2**32
        return lo + (hi - lo) * self.x / 2**32


def g6(v):
    return "%g" % v  # std::ostream's default: 6 significant digits


def names(prefix, n, sep=""):
    return [f"{prefix}{sep}{i}" for i in range(n)]


def write_libfranka(recs, path, old):
    arr = lambda name, n: [f"{name}[{i}]" for i in range(n)]
    header = ["time", "success_rate"]
    for f in ("state.q", "state.q_d", "state.dq", "state.dq_d", "state.tau_J",
              "state.tau_ext_hat_filtered", "cmd.q_d", "cmd.dq_d"):
        header += arr(f, 7)
    header += arr("cmd.O_T_EE_d", 16) + arr("cmd.O_dP_EE_d", 6) + arr("cmd.tau_J_d", 7)
    identity = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0.3, 0, 0.5, 1]
    with open(path, "w", newline="") as f:
        if old:
            # libfranka 0.x: ", " inside each array's names, "," between them (csv cannot write that)
            f.write(", ".join(header[:2]) + ", " + ",".join(
                ", ".join(header[k:k + n]) for k, n in _groups()) + "\n")
        w = csv.writer(f, lineterminator="\n")
        if not old:
            w.writerow(header)
        for k, r in enumerate(recs):
            if k % 1000 == 777:
                continue  # a dropped packet
            ms = 3600000 + round(r["t"] * 1000)
            row = [str(ms), "1"]
            # tau_ext_hat_filtered: the torque the robot applies, dteach's tau_ext negated
            # (docs/formats.md "Column presets")
            for v in (r["q"], r["q"], r["dq"], r["dq"], r["tau_J"], [-x for x in r["tau_ext"]],
                      r["q"], r["dq"]):
                row += [g6(x) for x in v]
            row += [g6(x) for x in identity] + ["0"] * 6 + [g6(x) for x in r["tau_J"]]
            w.writerow(row)


def _groups():
    # the arrays after time and success_rate, as (first column, length)
    sizes = [7] * 8 + [16, 6, 7]
    k = 2
    for n in sizes:
        yield k, n
        k += n


STATE_TO_MODE = {"closed": 0, "locked": 1, "force_free": 3, "tracking": 2, "emergency_stop": 4}

FRANKA_STATE_FIELDS = [  # franka_msgs/msg/FrankaState.msg after the header, in order
    ("cartesian_collision", 6), ("cartesian_contact", 6), ("q", 7), ("q_d", 7), ("dq", 7),
    ("dq_d", 7), ("theta", 7), ("dtheta", 7), ("tau_J", 7), ("dtau_J", 7), ("tau_J_d", 7),
    ("K_F_ext_hat_K", 6), ("elbow", 2), ("elbow_d", 2), ("joint_collision", 7),
    ("joint_contact", 7), ("O_F_ext_hat_K", 6), ("tau_ext_hat_filtered", 7), ("m_ee", 0),
    ("F_x_Cee", 3), ("I_ee", 9), ("m_load", 0), ("F_x_Cload", 3), ("I_load", 9), ("m_total", 0),
    ("F_x_Ctotal", 3), ("I_total", 9), ("O_T_EE", 16), ("O_T_EE_d", 16), ("F_T_EE", 16),
    ("EE_T_K", 16), ("time", 0), ("control_command_success_rate", 0), ("robot_mode", 0),
]
ERROR_FLAGS = ["joint_position_limits_violation", "cartesian_position_limits_violation",
               "self_collision_avoidance_violation", "joint_velocity_violation",
               "cartesian_velocity_violation", "force_control_safety_violation", "joint_reflex",
               "cartesian_reflex"]


def stamps(recs, seed):
    rng = Lcg(seed)
    return [EPOCH_NS + round(r["t"] * 1e9) + round(rng.uniform(-30000, 30000)) for r in recs]


def write_franka_ros(recs, path):
    header = ["%time", "field.header.seq", "field.header.stamp", "field.header.frame_id"]
    for name, n in FRANKA_STATE_FIELDS:
        header += [f"field.{name}"] if n == 0 else names(f"field.{name}", n)
    for group in ("current_errors", "last_motion_errors"):
        header += [f"field.{group}.{flag}" for flag in ERROR_FLAGS]
    st = stamps(recs, 11)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for k, r in enumerate(recs):
            source = {"q": r["q"], "q_d": r["q"], "dq": r["dq"], "dq_d": r["dq"], "theta": r["q"],
                      "dtheta": r["dq"], "tau_J": r["tau_J"], "tau_J_d": r["tau_J"],
                      "tau_ext_hat_filtered": [-x for x in r["tau_ext"]], "m_ee": [0.73], "m_total": [0.73],
                      "time": [r["t"]], "control_command_success_rate": [1.0],
                      "robot_mode": [STATE_TO_MODE.get(r["state"], 2)]}
            row = [st[k] + 250000, k, st[k], ""]
            for name, n in FRANKA_STATE_FIELDS:
                vals = source.get(name, [0.0] * max(n, 1))
                row += [repr(v) if isinstance(v, float) else str(v) for v in vals]
            row += ["False"] * (2 * len(ERROR_FLAGS))
            w.writerow(row)


def write_joint_states(recs, path):
    header = ["%time", "field.header.seq", "field.header.stamp", "field.header.frame_id"]
    for f in ("name", "position", "velocity", "effort"):
        header += names(f"field.{f}", DOF)
    st = stamps(recs, 23)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for k, r in enumerate(recs):
            row = [st[k] + 250000, k, st[k], ""] + [f"panda_joint{j + 1}" for j in range(DOF)]
            row += [repr(v) for v in r["q"] + r["dq"] + r["tau_J"]]
            w.writerow(row)


def write_logger(recs, path, map_path):
    deg = 180.0 / math.pi
    header = ["time_ns"] + [f"panda_joint{j + 1}_position" for j in range(DOF)]
    header += [f"panda_joint{j + 1}_velocity" for j in range(DOF)]
    header += [f"tau_ext_hat_filtered_{j}" for j in range(DOF)]
    st = stamps(recs, 37)
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for k, r in enumerate(recs):
            w.writerow([st[k]] + [repr(v * deg) for v in r["q"] + r["dq"]] +
                       [repr(-v) for v in r["tau_ext"]])
    with open(map_path, "w") as f:
        f.write("# The hand-written logger of foreign_logs.py\n"
                "columns:\n"
                "  time: {column: time_ns, unit: ns}\n"
                "  angles: deg\n"
                "  q: panda_joint{j}_position\n"
                "  dq: panda_joint{j}_velocity\n"
                "  tau_ext: {pattern: 'tau_ext_hat_filtered_{j}', first_index: 0, sign: -1}\n")


def write_native_variant(meta, header, rows, path, t_scale=1.0, angle_scale=1.0):
    cols = {name: i for i, name in enumerate(header)}
    scaled = [cols[f"{ch}{j + 1}"] for ch in ("q", "dq") for j in range(DOF)]
    with open(path, "w", newline="") as f:
        for m in meta:
            f.write(("# robot: panda" if m.startswith("# robot:") else m) + "\n")
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        for r in rows:
            r = list(r)
            r[cols["t"]] = repr(float(r[cols["t"]]) * t_scale)
            for c in scaled:
                r[c] = repr(float(r[c]) * angle_scale)
            w.writerow(r)


def write_labels(native_csv, path, shift):
    """The native log's labels sidecar for a foreign file, its times moved by `shift` [s]."""
    src = native_csv[:-len(".csv")] + ".labels.csv"
    if not os.path.exists(src):
        return
    with open(src, newline="") as f:
        rows = list(csv.reader(f))
    col = {n: i for i, n in enumerate(rows[0])}
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(rows[0])
        for r in rows[1:]:
            for k in ("t_start", "t_end"):
                r[col[k]] = repr(float(r[col[k]]) + shift)
            w.writerow(r)


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: foreign_logs.py NATIVE.csv OUTDIR")
    meta, header, rows, recs = read_native(sys.argv[1])
    steps = {round((b["t"] - a["t"]) * 1e6) for a, b in zip(recs, recs[1:])}
    if any(s % 1000 for s in steps):
        sys.exit(f"foreign_logs.py: {sys.argv[1]}: needs whole-millisecond steps "
                 f"(found {sorted(steps)[:5]} us)")
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    write_libfranka(recs, os.path.join(out, "libfranka.csv"), old=False)
    # libfranka's times are kept (robot start + 3600 s), the epoch stamps become relative
    write_labels(sys.argv[1], os.path.join(out, "libfranka.labels.csv"), 3600.0)
    write_labels(sys.argv[1], os.path.join(out, "logger.labels.csv"), 0.0)
    write_libfranka(recs, os.path.join(out, "libfranka_old.csv"), old=True)
    write_franka_ros(recs, os.path.join(out, "franka_ros.csv"))
    write_joint_states(recs, os.path.join(out, "joint_states.csv"))
    write_logger(recs, os.path.join(out, "logger.csv"), os.path.join(out, "logger_columns.yaml"))
    write_native_variant(meta, header, rows, os.path.join(out, "ms_as_s.csv"), t_scale=1000.0)
    write_native_variant(meta, header, rows, os.path.join(out, "degrees.csv"),
                         angle_scale=180.0 / math.pi)


if __name__ == "__main__":
    main()
