// Writes ROS 2 bag fixtures with independent, well-kept writer libraries (never dteach's own
// code): @mcap/core's McapWriter for MCAP, @foxglove/cdr's CdrWriter for the CDR payloads,
// @foxglove/wasm-zstd and lz4js for chunk compression (installed by scripts/setup into
// scripts/npm/node_modules). The sqlite3 storage is written by make_db3.py from the message dump
// this script leaves (messages.bin). Topic and type names are franka_ros2 v0.1.x's:
//   /franka_robot_state_broadcaster/robot_state  franka_msgs/msg/FrankaState
//   /joint_states                                sensor_msgs/msg/JointState
//
//   node make_bags.mjs session NATIVE.csv OUTDIR   the session of a dteach CSV, every storage
//   node make_bags.mjs bad OUTDIR                  small malformed bags (one per error case)
//   node make_bags.mjs tiny OUTDIR                 the same with 6 samples (fuzz corpus seeds)
//   node make_bags.mjs cdr OUTDIR                  single CDR payloads for the decoder unit test
//   node make_bags.mjs large OUT.mcap MB           a zstd-chunked bag of about MB megabytes
import fs from "node:fs";
import path from "node:path";
import { createRequire } from "node:module";

const require = createRequire(new URL("../../../scripts/npm/package.json", import.meta.url));
const { McapWriter } = require("@mcap/core");
const { CdrWriter, EncapsulationKind } = require("@foxglove/cdr");
const zstd = require("@foxglove/wasm-zstd");
const lz4 = require("lz4js");

export const FRANKA_TOPIC = "/franka_robot_state_broadcaster/robot_state";
export const JOINT_TOPIC = "/joint_states";
const ORIGIN_NS = 1702800000123456789n; // header stamp of the first sample [ns since the epoch]

// ------------------------------------------------------------------ schemas (ros2msg text)

const HEADER_DEF =
  "================================================================================\n" +
  "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n" +
  "================================================================================\n" +
  "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

const JOINT_STATE_SCHEMA =
  "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n" +
  HEADER_DEF;

// franka_ros2 v0.1.x franka_msgs/msg/FrankaState: [name, array length] in declaration order.
const FRANKA_ARRAYS = [
  ["cartesian_collision", 6], ["cartesian_contact", 6], ["q", 7], ["q_d", 7], ["dq", 7],
  ["dq_d", 7], ["ddq_d", 7], ["theta", 7], ["dtheta", 7], ["tau_j", 7], ["dtau_j", 7],
  ["tau_j_d", 7], ["k_f_ext_hat_k", 6], ["elbow", 2], ["elbow_d", 2], ["elbow_c", 2],
  ["delbow_c", 2], ["ddelbow_c", 2], ["joint_collision", 7], ["joint_contact", 7],
  ["o_f_ext_hat_k", 6], ["o_dp_ee_d", 6], ["p_dp_ee_c", 6], ["o_ddp_ee_c", 6],
  ["tau_ext_hat_filtered", 7], ["m_ee", 0], ["f_x_cee", 3], ["i_ee", 9], ["m_load", 0],
  ["f_x_cload", 3], ["i_load", 9], ["m_total", 0], ["f_x_ctotal", 3], ["i_total", 9],
  ["o_t_ee", 16], ["o_t_ee_d", 16], ["o_t_ee_c", 16], ["f_t_ee", 16], ["f_t_ne", 16],
  ["ne_t_ee", 16], ["ee_t_k", 16], ["time", 0], ["control_command_success_rate", 0],
];
const ERROR_FIELDS = 36; // franka_msgs/msg/Errors: 36 bools

function frankaSchema() {
  let s = "std_msgs/Header header\n";
  for (const [name, n] of FRANKA_ARRAYS) s += (n === 0 ? "float64 " : `float64[${n}] `) + name + "\n";
  s += "uint8 ROBOT_MODE_OTHER=0\nuint8 ROBOT_MODE_IDLE=1 # constants are not fields\n";
  s += "uint8 robot_mode\nErrors current_errors\nErrors last_motion_errors\n";
  s += "================================================================================\nMSG: franka_msgs/Errors\n";
  for (let i = 0; i < ERROR_FIELDS; ++i) s += `bool error_${i}\n`;
  return s + HEADER_DEF;
}

// ------------------------------------------------------------------ CDR payloads

function header(w, stampNs) {
  w.int32(Number(stampNs / 1000000000n));
  w.uint32(Number(stampNs % 1000000000n));
  w.string("panda_link0");
}

/** FrankaState with q, dq, tau_j and tau_ext_hat_filtered given; the other arrays are filled
 * with a recognisable pattern (index-dependent) so a decoder reading the wrong offset fails. */
export function frankaState(stampNs, s, kind = EncapsulationKind.CDR_LE) {
  const w = new CdrWriter({ kind, size: 4096 });
  header(w, stampNs);
  let k = 0;
  for (const [name, n] of FRANKA_ARRAYS) {
    const given = { q: s.q, dq: s.dq, tau_j: s.tau_J, tau_ext_hat_filtered: s.tau_ext }[name];
    if (n === 0) {
      w.float64(1000 + k++);
      continue;
    }
    const v = given ?? Array.from({ length: n }, (_, i) => 1000 + k * 10 + i);
    ++k;
    w.float64Array(v, false);
  }
  w.uint8(2); // robot_mode: ROBOT_MODE_MOVE
  for (let i = 0; i < 2 * ERROR_FIELDS; ++i) w.uint8(0);
  return w.data;
}

// The JointState as franka_ros2's joint_state_broadcaster publishes it, but with the joints in
// another order than the robot's (and the gripper's): the reader must match them by name.
export const JOINT_ORDER = [3, 0, 6, 1, 5, 2, 4];
export const JOINT_NAMES = [
  "panda_finger_joint1", ...JOINT_ORDER.map((j) => `panda_joint${j + 1}`), "panda_finger_joint2",
];

export function jointState(stampNs, s, kind = EncapsulationKind.CDR_LE, names = JOINT_NAMES) {
  const w = new CdrWriter({ kind, size: 2048 });
  header(w, stampNs);
  w.sequenceLength(names.length);
  for (const n of names) w.string(n);
  const pick = (v) => [0.04, ...JOINT_ORDER.map((j) => v[j]), 0.04].slice(0, names.length);
  w.float64Array(pick(s.q), true);
  w.float64Array(pick(s.dq), true);
  w.float64Array(pick(s.tau_J), true);
  return w.data;
}

// ------------------------------------------------------------------ the session

function readNativeCsv(file) {
  const lines = fs.readFileSync(file, "utf8").split("\n");
  let i = 0;
  while (lines[i].startsWith("#") || lines[i].trim() === "") ++i;
  const cols = lines[i].split(",");
  const rows = [];
  for (++i; i < lines.length; ++i) {
    if (lines[i].trim() === "") continue;
    const cells = lines[i].split(",");
    const get = (p) => Array.from({ length: 7 }, (_, j) => Number(cells[cols.indexOf(`${p}${j + 1}`)]));
    const tau_ext = get("tau_ext");
    // A synthetic-signal log has no tau_J: the bag carries tau_ext plus a fixed gravity-like load,
    // so that tau_J and tau_ext differ (the reference CSV holds the same values).
    const tau_J = cols.includes("tau_J1") ? get("tau_J") : tau_ext.map((v, j) => v + 2 * (j + 1));
    rows.push({ t: Number(cells[cols.indexOf("t")]), q: get("q"), dq: get("dq"), tau_J, tau_ext });
  }
  return rows;
}

/** Stamps on an integer-nanosecond clock; the log's times are then (stamp - first) / 1e9, the
 * same double the reader computes. Receive times lag by 150..250 us (deterministic). */
function stamps(rows) {
  return rows.map((r, k) => {
    const rel = BigInt(Math.round(r.t * 1e9));
    const stamp = ORIGIN_NS + rel;
    return { stamp, receive: stamp + 150000n + BigInt((k * 7919) % 100000), t: Number(rel) / 1e9 };
  });
}

function writeReferenceCsv(file, rows, times) {
  const head = ["t"];
  for (const p of ["q", "dq", "tau_J", "tau_ext"]) for (let j = 1; j <= 7; ++j) head.push(`${p}${j}`);
  let out = "# robot: panda\n# dof: 7\n# source: make_bags.mjs reference of the bag session\n" + head.join(",") + "\n";
  rows.forEach((r, k) => {
    out += [times[k].t, ...r.q, ...r.dq, ...r.tau_J, ...r.tau_ext].map(String).join(",") + "\n";
  });
  fs.writeFileSync(file, out);
}

class FileWritable {
  constructor(file) {
    this.fd = fs.openSync(file, "w");
    this.pos = 0n;
  }
  async write(buf) {
    fs.writeSync(this.fd, buf);
    this.pos += BigInt(buf.byteLength);
  }
  position() {
    return this.pos;
  }
  close() {
    fs.closeSync(this.fd);
  }
}

const COMPRESS = {
  none: undefined,
  lz4: (data) => ({ compression: "lz4", compressedData: Uint8Array.from(lz4.compress(data)) }),
  zstd: (data) => ({ compression: "zstd", compressedData: new Uint8Array(zstd.compress(data, 3)) }),
};

/** One MCAP file of `messages` ({topic, receive, data}); options: compression, summary, chunkSize,
 * schemas (topic -> [type, text]), compressChunk override. */
async function writeMcap(file, messages, o) {
  const w = new FileWritable(file);
  const summary = o.summary !== false;
  const writer = new McapWriter({
    writable: w,
    useChunks: true,
    chunkSize: o.chunkSize ?? 64 * 1024,
    compressChunk: o.compressChunk ?? COMPRESS[o.compression ?? "none"],
    useStatistics: summary,
    useSummaryOffsets: summary,
    useChunkIndex: summary,
    useMessageIndex: summary,
    useAttachmentIndex: summary,
    useMetadataIndex: summary,
    repeatSchemas: summary,
    repeatChannels: summary,
  });
  await writer.start({ profile: "ros2", library: "make_bags.mjs (@mcap/core 2.2.2)" });
  const channel = {};
  for (const [topic, [type, text]] of Object.entries(o.schemas)) {
    const schemaId = await writer.registerSchema({
      name: type, encoding: "ros2msg", data: new TextEncoder().encode(text),
    });
    channel[topic] = await writer.registerChannel({
      topic, schemaId, messageEncoding: "cdr", metadata: new Map([["offered_qos_profiles", ""]]),
    });
  }
  let seq = 0;
  for (const m of messages) {
    await writer.addMessage({
      channelId: channel[m.topic], sequence: seq++, logTime: m.receive, publishTime: m.receive, data: m.data,
    });
  }
  await writer.end();
  w.close();
}

const SCHEMAS = () => ({
  [FRANKA_TOPIC]: ["franka_msgs/msg/FrankaState", frankaSchema()],
  [JOINT_TOPIC]: ["sensor_msgs/msg/JointState", JOINT_STATE_SCHEMA],
  "/rosout": ["rcl_interfaces/msg/Log", "builtin_interfaces/Time stamp\nuint8 level\nstring name\nstring msg\n"],
});

function sessionMessages(rows, times, kind = EncapsulationKind.CDR_LE) {
  const out = [];
  rows.forEach((r, k) => {
    const { stamp, receive } = times[k];
    out.push({ topic: JOINT_TOPIC, receive, stamp, data: jointState(stamp, r, kind) });
    out.push({ topic: FRANKA_TOPIC, receive: receive + 1000n, stamp, data: frankaState(stamp, r, kind) });
    if (k % 500 === 0) {
      const w = new CdrWriter({ kind });
      w.int32(0).uint32(0).uint8(20).string("recorder").string(`sample ${k}`);
      out.push({ topic: "/rosout", receive: receive + 2000n, stamp, data: w.data });
    }
  });
  return out;
}

function metadataYaml(storage, files, messages, topics) {
  const counts = {};
  for (const m of messages) counts[m.topic] = (counts[m.topic] ?? 0) + 1;
  const start = messages[0].receive;
  const end = messages[messages.length - 1].receive;
  let y = "rosbag2_bagfile_information:\n  version: 5\n";
  y += `  storage_identifier: ${storage}\n  duration:\n    nanoseconds: ${end - start}\n`;
  y += `  starting_time:\n    nanoseconds_since_epoch: ${start}\n  message_count: ${messages.length}\n`;
  y += "  topics_with_message_count:\n";
  for (const [topic, [type]] of Object.entries(topics)) {
    y += `    - topic_metadata:\n        name: ${topic}\n        type: ${type}\n`;
    y += `        serialization_format: cdr\n        offered_qos_profiles: ""\n      message_count: ${counts[topic] ?? 0}\n`;
  }
  y += '  compression_format: ""\n  compression_mode: ""\n  relative_file_paths:\n';
  for (const f of files) y += `    - ${f}\n`;
  return y;
}

/** The dump make_db3.py turns into a .db3: per message u8 topic index, u64 receive [ns],
 * u32 length, the CDR bytes (little endian). */
function writeDump(file, messages, topics) {
  const names = Object.keys(topics);
  const parts = [];
  for (const m of messages) {
    const h = Buffer.alloc(13);
    h.writeUInt8(names.indexOf(m.topic), 0);
    h.writeBigUInt64LE(m.receive, 1);
    h.writeUInt32LE(m.data.byteLength, 9);
    parts.push(h, Buffer.from(m.data));
  }
  fs.writeFileSync(file, Buffer.concat(parts));
  fs.writeFileSync(file + ".topics.json", JSON.stringify(Object.entries(topics).map(([n, [t]]) => [n, t])));
}

async function bagDir(dir, name, messages, o) {
  fs.mkdirSync(dir, { recursive: true });
  const file = `${name}_0.mcap`;
  await writeMcap(path.join(dir, file), messages, o);
  fs.writeFileSync(path.join(dir, "metadata.yaml"), metadataYaml("mcap", [file], messages, o.schemas));
}

async function session(csv, out) {
  await zstd.isLoaded;
  fs.mkdirSync(out, { recursive: true });
  const rows = readNativeCsv(csv);
  const times = stamps(rows);
  writeReferenceCsv(path.join(out, "session.csv"), rows, times);
  const labels = csv.replace(/\.csv$/, ".labels.csv");
  const msgs = sessionMessages(rows, times);
  const schemas = SCHEMAS();
  const names = [];
  for (const c of ["none", "lz4", "zstd"]) {
    await bagDir(path.join(out, `bag_${c}`), `bag_${c}`, msgs, { compression: c, schemas });
    names.push(`bag_${c}`);
  }
  // Bare .mcap files: without summary (streamed), and big-endian CDR.
  await writeMcap(path.join(out, "nosummary.mcap"), msgs, { compression: "zstd", summary: false, schemas });
  await writeMcap(path.join(out, "bigendian.mcap"), sessionMessages(rows, times, EncapsulationKind.CDR_BE),
                  { compression: "lz4", schemas });
  // Only the JointState topic: the default choice then falls to it.
  await writeMcap(path.join(out, "jointstates.mcap"), msgs.filter((m) => m.topic === JOINT_TOPIC),
                  { compression: "none", schemas: { [JOINT_TOPIC]: schemas[JOINT_TOPIC] } });
  names.push("nosummary", "bigendian", "jointstates");
  writeDump(path.join(out, "messages.bin"), msgs, schemas);
  fs.writeFileSync(path.join(out, "bag_db3.metadata.yaml"), metadataYaml("sqlite3", ["bag_db3_0.db3"], msgs, schemas));
  names.push("bag_db3", "session");
  if (fs.existsSync(labels)) for (const n of names) fs.copyFileSync(labels, path.join(out, `${n}.labels.csv`));
}

// ------------------------------------------------------------------ malformed bags

/** Offsets of the top-level records of an MCAP file (a test-side walk, for patching bytes). */
function records(buf) {
  const out = [];
  let p = 8;
  while (p + 9 <= buf.length) {
    const len = Number(buf.readBigUInt64LE(p + 1));
    out.push({ op: buf[p], at: p, len });
    p += 9 + len;
  }
  return out;
}

async function bad(out, count = 120, chunkSize = 16 * 1024) {
  await zstd.isLoaded;
  fs.mkdirSync(out, { recursive: true });
  const rows = [];
  for (let k = 0; k < count; ++k) {
    const v = (a) => Array.from({ length: 7 }, (_, j) => a + 0.001 * k + 0.01 * j);
    rows.push({ t: k / 100, q: v(0.1), dq: v(0), tau_J: v(1), tau_ext: v(0.5) });
  }
  const times = stamps(rows);
  const msgs = sessionMessages(rows, times).filter((m) => m.topic !== "/rosout");
  const schemas = SCHEMAS();
  delete schemas["/rosout"];
  const small = { schemas, chunkSize };

  // A recording cut short: no summary, the last chunk incomplete.
  await writeMcap(path.join(out, "full.mcap"), msgs, { ...small, summary: false });
  const full = fs.readFileSync(path.join(out, "full.mcap"));
  const chunks = records(full).filter((r) => r.op === 0x06);
  const last = chunks[chunks.length - 1];
  fs.writeFileSync(path.join(out, "truncated.mcap"), full.subarray(0, last.at + 9 + Math.floor(last.len / 2)));
  fs.writeFileSync(path.join(out, "truncated.json"), JSON.stringify({
    messages: msgs.filter((m) => m.topic === FRANKA_TOPIC).length, chunks: chunks.length,
    last_chunk_at: last.at, size: last.at + 9 + Math.floor(last.len / 2),
  }));
  fs.unlinkSync(path.join(out, "full.mcap"));

  // One flipped byte inside an uncompressed chunk's records: the chunk CRC no longer matches.
  await writeMcap(path.join(out, "crc.mcap"), msgs, small);
  const crc = fs.readFileSync(path.join(out, "crc.mcap"));
  const first = records(crc).find((r) => r.op === 0x06);
  crc[first.at + 9 + first.len - 20] ^= 0x40;
  fs.writeFileSync(path.join(out, "crc.mcap"), crc);
  fs.writeFileSync(path.join(out, "crc.json"), JSON.stringify({ chunk_at: first.at }));

  // A compression no reader knows.
  await writeMcap(path.join(out, "compression.mcap"), msgs,
                  { ...small, compressChunk: (d) => ({ compression: "brotli", compressedData: d }) });

  // A JointState schema whose position is float32[]: not the declared type's layout.
  const wrong = JOINT_STATE_SCHEMA.replace("float64[] position", "float32[] position");
  await writeMcap(path.join(out, "schema.mcap"), msgs.filter((m) => m.topic === JOINT_TOPIC),
                  { ...small, schemas: { [JOINT_TOPIC]: ["sensor_msgs/msg/JointState", wrong] } });

  // A bag directory whose metadata.yaml names a storage file that is not there.
  fs.mkdirSync(path.join(out, "nostorage"), { recursive: true });
  fs.writeFileSync(path.join(out, "nostorage", "metadata.yaml"),
                   metadataYaml("mcap", ["nostorage_0.mcap"], msgs, schemas));

  // JointState messages with the given names, values first + 0, 1, ... in every array.
  const named = (names, first) => rows.map((r, k) => ({ topic: JOINT_TOPIC, receive: times[k].receive,
    data: (() => {
      const w = new CdrWriter({ kind: EncapsulationKind.CDR_LE });
      header(w, times[k].stamp);
      w.sequenceLength(names.length);
      for (const n of names) w.string(n);
      for (let a = 0; a < 3; ++a) w.float64Array(names.map((_, i) => first + i), true);
      return w.data;
    })() }));
  const jointOnly = { ...small, schemas: { [JOINT_TOPIC]: schemas[JOINT_TOPIC] } };
  // JointState without panda_joint4: the robot's joint is missing.
  await writeMcap(path.join(out, "missingjoint.mcap"),
                  named(JOINT_NAMES.filter((n) => n !== "panda_joint4"), 0), jointOnly);
  // JointState naming panda_joint2 twice (a first entry with other values): which is the joint's
  // is a guess, so the bag is refused.
  await writeMcap(path.join(out, "doublejoint.mcap"), named(["panda_joint2", ...JOINT_NAMES], 9),
                  jointOnly);

  // Two JointState topics and no FrankaState: the choice is the user's.
  const two = msgs.filter((m) => m.topic === JOINT_TOPIC);
  await writeMcap(path.join(out, "twotopics.mcap"),
                  [...two, ...two.map((m) => ({ ...m, topic: "/franka/joint_states" }))],
                  { ...small, schemas: { [JOINT_TOPIC]: schemas[JOINT_TOPIC],
                                         "/franka/joint_states": schemas[JOINT_TOPIC] } });
}

// ------------------------------------------------------------------ decoder unit fixtures

async function cdr(out) {
  fs.mkdirSync(out, { recursive: true });
  // The values the decoder test expects (tests/log/cdr_test.cpp states them again).
  const s = {
    q: [0.1, -0.2, 0.3, -1.5, 0.05, 1.6, 0.7],
    dq: [0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.07],
    tau_J: [1.5, -2.5, 3.5, -4.5, 5.5, -6.5, 7.5],
    tau_ext: [0.25, 0.5, 0.75, 1, 1.25, 1.5, 1.75],
  };
  const stamp = 1702800000n * 1000000000n + 123456789n;
  for (const [kind, tag] of [[EncapsulationKind.CDR_LE, "le"], [EncapsulationKind.CDR_BE, "be"]]) {
    fs.writeFileSync(path.join(out, `jointstate_${tag}.bin`), jointState(stamp, s, kind));
    fs.writeFileSync(path.join(out, `frankastate_${tag}.bin`), frankaState(stamp, s, kind));
  }
  fs.writeFileSync(path.join(out, "frankastate.msg"), frankaSchema());
  fs.writeFileSync(path.join(out, "jointstate.msg"), JOINT_STATE_SCHEMA);
}

// ------------------------------------------------------------------ a large bag

async function large(file, mb) {
  await zstd.isLoaded;
  const target = mb * 1024 * 1024;
  const w = new FileWritable(file);
  const compressChunk = (data) => ({ compression: "zstd", compressedData: new Uint8Array(zstd.compress(data, 1)) });
  const writer = new McapWriter({ writable: w, chunkSize: 4 * 1024 * 1024, compressChunk });
  await writer.start({ profile: "ros2", library: "make_bags.mjs (@mcap/core 2.2.2)" });
  const schemaId = await writer.registerSchema({
    name: "franka_msgs/msg/FrankaState", encoding: "ros2msg", data: new TextEncoder().encode(frankaSchema()),
  });
  const channelId = await writer.registerChannel({ topic: FRANKA_TOPIC, schemaId, messageEncoding: "cdr", metadata: new Map() });
  // A pool of noise-filled states larger than a chunk, so zstd cannot squeeze the bag to nothing;
  // each message is a pool entry with its own header stamp (1 kHz like libfranka).
  let x = 12345; // xorshift32: integer arithmetic, no short cycles
  const rnd = () => {
    x ^= x << 13;
    x ^= x >>> 17;
    x ^= x << 5;
    return (x >>> 0) / 4294967296;
  };
  const pool = [];
  for (let i = 0; i < 2048; ++i) {
    const v = (a) => Array.from({ length: 7 }, () => a * (rnd() - 0.5));
    const data = frankaState(0n, { q: v(1), dq: v(0.1), tau_J: v(10), tau_ext: v(1) });
    const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
    // The filler arrays too (past q .. tau_j, before the final mode and error bytes).
    for (let off = 28 + 8 * 50; off + 8 <= data.byteLength - 80; off += 8) view.setFloat64(off, rnd(), true);
    pool.push(data);
  }
  let k = 0;
  while (w.position() < BigInt(target)) {
    const stamp = ORIGIN_NS + BigInt(k) * 1000000n;
    const data = pool[k % pool.length].slice();
    const view = new DataView(data.buffer, data.byteOffset, data.byteLength);
    view.setInt32(4, Number(stamp / 1000000000n), true);
    view.setUint32(8, Number(stamp % 1000000000n), true);
    await writer.addMessage({ channelId, sequence: k, logTime: stamp, publishTime: stamp, data });
    ++k;
  }
  await writer.end();
  w.close();
  process.stdout.write(`${k}\n`);
}

const [mode, a, b] = process.argv.slice(2);
if (mode === "session") await session(a, b);
else if (mode === "bad") await bad(a);
else if (mode === "tiny") await bad(a, 6, 4096); // the fuzz corpus seeds (tests/fuzz/corpus/mcap_log)
else if (mode === "cdr") await cdr(a);
else if (mode === "large") await large(a, Number(b));
else {
  console.error("usage: make_bags.mjs session NATIVE.csv OUTDIR | bad OUTDIR | cdr OUTDIR | large OUT.mcap MB");
  process.exit(2);
}
