// Identification data: pairing link and motor logs, NaN rows, resampling of jittery logs onto a
// uniform grid, zero-phase filtering and differentiation, contact-free masks
// (docs/identification.md).
#include "identify_data.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"
#include "dteach/identification/filter.hpp"

namespace dteach::identification::detail {

namespace {

std::string log_name(const log::JointLog& l) { return "log '" + l.meta.name + "'"; }

double median_step(const Eigen::VectorXd& t, const std::vector<Eigen::Index>& rows) {
  std::vector<double> d;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    if (rows[i] == rows[i - 1] + 1) d.push_back(t(rows[i]) - t(rows[i - 1]));
  }
  if (d.empty()) return 0.0;
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  return d[d.size() / 2];
}

struct Segment {
  std::vector<Eigen::Index> rows;
};

void append_rows(SampleMatrix& dst, const SampleMatrix& src,
                 const std::vector<Eigen::Index>& keep) {
  const Eigen::Index r0 = dst.rows();
  dst.conservativeResize(r0 + static_cast<Eigen::Index>(keep.size()), src.cols());
  for (std::size_t i = 0; i < keep.size(); ++i)
    dst.row(r0 + static_cast<Eigen::Index>(i)) = src.row(keep[i]);
}

}  // namespace

Prepared prepare(const IdentifyOptions& o, int dof, const std::vector<double>& noise_sd,
                 std::span<const log::JointLog> logs, bool need_motor, bool keep_raw) {
  Prepared p;
  p.dof = dof;
  p.threads = o.threads;
  p.range = Eigen::VectorXd::Zero(dof);
  p.speed_max = Eigen::VectorXd::Zero(dof);
  Eigen::VectorXd qmin = Eigen::VectorXd::Constant(dof, INFINITY);
  Eigen::VectorXd qmax = Eigen::VectorXd::Constant(dof, -INFINITY);
  for (double s : noise_sd) p.noise_sd_max = std::max(p.noise_sd_max, s);

  std::map<std::string, const log::JointLog*> motors;
  std::vector<const log::JointLog*> links;
  for (const log::JointLog& l : logs) {
    if (log::is_motor_log(l.meta)) {
      motors[l.meta.name] = &l;
    } else {
      links.push_back(&l);
    }
  }
  if (links.empty()) throw InputError("identify: no link log among the inputs (only motor logs)");
  bool all_motor = true;
  for (const log::JointLog* l : links) {
    if (!motors.count(log::motor_log_name(l->meta.name))) all_motor = false;
  }
  p.has_motor = all_motor;
  if (need_motor && !all_motor) {
    for (const log::JointLog* l : links) {
      if (!motors.count(log::motor_log_name(l->meta.name))) {
        throw InputError(
            log_name(*l) + ": no motor log '" + log::motor_log_name(l->meta.name) +
            "' (theta, dtheta, tau_m): motor-side friction, B and elasticity need one");
      }
    }
  }

  // The grid: the median step over all link logs, so every log is resampled to one rate.
  double h = 0.0;
  {
    std::vector<double> steps;
    for (const log::JointLog* l : links) {
      std::vector<Eigen::Index> all(static_cast<std::size_t>(l->size()));
      std::iota(all.begin(), all.end(), Eigen::Index{0});
      const double s = median_step(l->t(), all);
      if (s > 0.0) steps.push_back(s);
    }
    if (steps.empty()) throw InputError("identify: the logs have fewer than 2 samples each");
    std::sort(steps.begin(), steps.end());
    h = steps[steps.size() / 2];
  }
  p.h = h;
  const double rate = 1.0 / h;
  o.filter.validate(rate);
  const double fc = o.filter.cutoff_hz;
  // The filter's start-up transient lasts a few time constants: 2 / fc is where the 4th-order
  // zero-phase Butterworth's impulse response has decayed below 1e-3.
  const double edge_s = 2.0 / fc;
  const auto edge = static_cast<Eigen::Index>(std::ceil(edge_s * rate));

  for (const log::JointLog* lp : links) {
    const log::JointLog& l = *lp;
    const std::string w = log_name(l);
    if (l.dof() != dof) {
      throw InputError(w + ": " + std::to_string(l.dof()) + " joints, the model has " +
                       std::to_string(dof));
    }
    if (!l.layout.has_channel(log::Channel::tau_J)) {
      throw InputError(w + ": no tau_J column (identification needs the joint torques)");
    }
    const log::JointLog* m = nullptr;
    if (p.has_motor) {
      m = motors.at(log::motor_log_name(l.meta.name));
      if (m->size() != l.size() || m->dof() != dof || !(m->t().array() == l.t().array()).all() ||
          !m->layout.has_channel(log::Channel::tau_J)) {
        throw InputError(log_name(*m) +
                         ": must have the same timestamps, dof and a tau_J (tau_m) "
                         "column as its link log '" +
                         l.meta.name + "'");
      }
    }
    ++p.link_logs;
    if (m) ++p.motor_logs;
    const Eigen::Index n = l.size();
    // Rows with any non-finite value are dropped; the segments between them are used apart.
    std::vector<char> ok(static_cast<std::size_t>(n), 1);
    long long bad = 0;
    Eigen::Index first_bad = -1;
    for (Eigen::Index r = 0; r < n; ++r) {
      bool f = std::isfinite(l.t()(r)) && l.q().row(r).allFinite() && l.dq().row(r).allFinite() &&
               l.tau_J().row(r).allFinite();
      if (m)
        f = f && m->q().row(r).allFinite() && m->dq().row(r).allFinite() &&
            m->tau_J().row(r).allFinite();
      if (!f) {
        ok[static_cast<std::size_t>(r)] = 0;
        ++bad;
        if (first_bad < 0) first_bad = r;
      }
    }
    if (bad > 0) {
      p.warnings.push_back(
          w + ": " + std::to_string(bad) + " row(s) with NaN/Inf dropped (first at row " +
          std::to_string(first_bad) + "); the segments between them are filtered apart");
    }
    // Contact-free mask from labels (any label marks an interaction).
    auto in_label = [&](double t) {
      for (const log::Label& lb : l.labels) {
        if (t >= lb.t_start - o.label_margin_s && t <= lb.t_end + o.label_margin_s) return true;
      }
      return false;
    };
    // Segments: consecutive finite rows without a gap longer than max(50 h, 0.05 s).
    const double gap = std::max(50.0 * h, 0.05);
    std::vector<Segment> segs;
    for (Eigen::Index r = 0; r < n; ++r) {
      if (!ok[static_cast<std::size_t>(r)]) continue;
      if (segs.empty() || segs.back().rows.back() != r - 1 ||
          l.t()(r) - l.t()(segs.back().rows.back()) > gap) {
        if (!segs.empty() && segs.back().rows.back() == r - 1) {
          p.warnings.push_back(w + ": gap of " + format_shortest(l.t()(r) - l.t()(r - 1)) +
                               " s at row " + std::to_string(r) + ": the log is split there");
        }
        segs.emplace_back();
      }
      segs.back().rows.push_back(r);
      for (int j = 0; j < dof; ++j) {
        qmin(j) = std::min(qmin(j), l.q()(r, j));
        qmax(j) = std::max(qmax(j), l.q()(r, j));
        p.speed_max(j) = std::max(p.speed_max(j), std::abs(l.dq()(r, j)));
      }
    }
    if (keep_raw && m) {
      std::vector<Eigen::Index> keep;
      for (Eigen::Index r = 0; r < n; ++r) {
        if (ok[static_cast<std::size_t>(r)]) keep.push_back(r);
      }
      append_rows(p.raw_q, l.q(), keep);
      append_rows(p.raw_dq, l.dq(), keep);
      append_rows(p.raw_tau, l.tau_J(), keep);
      append_rows(p.raw_theta, m->q(), keep);
      append_rows(p.raw_dtheta, m->dq(), keep);
    }
    for (const Segment& s : segs) {
      const double t0 = l.t()(s.rows.front());
      const double t1 = l.t()(s.rows.back());
      const auto nu = static_cast<Eigen::Index>(std::floor((t1 - t0) / h + 1e-9)) + 1;
      if (nu <= 2 * edge + 2) continue;  // too short to filter
      std::vector<double> ts, tu(static_cast<std::size_t>(nu));
      for (Eigen::Index r : s.rows) ts.push_back(l.t()(r));
      for (Eigen::Index k = 0; k < nu; ++k)
        tu[static_cast<std::size_t>(k)] = t0 + static_cast<double>(k) * h;
      auto channel = [&](const SampleMatrix& src, bool zoh) {
        SampleMatrix out(nu, dof);
        std::vector<double> x(ts.size()), y(static_cast<std::size_t>(nu));
        for (int j = 0; j < dof; ++j) {
          for (std::size_t i = 0; i < ts.size(); ++i) x[i] = src(s.rows[i], j);
          if (zoh) {
            zoh_cell_average(ts, x, tu, h, y);
          } else {
            interpolate_linear(ts, x, tu, y);
          }
          Eigen::VectorXd v = Eigen::Map<Eigen::VectorXd>(y.data(), nu);
          zero_phase_lowpass(v, rate, fc);
          out.col(j) = v;
        }
        return out;
      };
      auto derivative = [&](const SampleMatrix& x) {
        SampleMatrix d(nu, dof);
        for (int j = 0; j < dof; ++j) {
          Eigen::VectorXd col = x.col(j), dc(nu);
          central_difference(col, h, dc);
          d.col(j) = dc;
        }
        return d;
      };
      const SampleMatrix q = channel(l.q(), false);
      const SampleMatrix dq = channel(l.dq(), false);
      const SampleMatrix tau = channel(l.tau_J(), false);
      const SampleMatrix ddq = derivative(dq);
      std::vector<Eigen::Index> keep;
      for (Eigen::Index k = edge; k < nu - edge; ++k) {
        if (!in_label(tu[static_cast<std::size_t>(k)])) keep.push_back(k);
      }
      append_rows(p.q, q, keep);
      append_rows(p.dq, dq, keep);
      append_rows(p.ddq, ddq, keep);
      append_rows(p.tau, tau, keep);
      if (m) {
        const SampleMatrix th = channel(m->q(), false);
        const SampleMatrix dth = channel(m->dq(), false);
        const SampleMatrix taum = channel(m->tau_J(), true);
        append_rows(p.theta, th, keep);
        append_rows(p.dtheta, dth, keep);
        append_rows(p.ddtheta, derivative(dth), keep);
        append_rows(p.tau_m, taum, keep);
      }
    }
    // Ringing after taps: raw tau_J minus its 5 Hz zero-phase low-pass, from each tap label's start
    // to 0.6 s after its end (the free ring of a 30-130 Hz mode with zeta ~0.1 is gone by then).
    for (const log::Label& lb : l.labels) {
      if (lb.kind != log::LabelKind::single_tap) continue;
      std::vector<Eigen::Index> rows;
      for (Eigen::Index r = 0; r < n; ++r) {
        if (ok[static_cast<std::size_t>(r)] && l.t()(r) >= lb.t_start - 0.5 &&
            l.t()(r) <= lb.t_end + 0.6) {
          rows.push_back(r);
        }
      }
      if (rows.size() < 50) continue;
      SampleMatrix win(static_cast<Eigen::Index>(rows.size()), dof);
      for (int j = 0; j < dof; ++j) {
        Eigen::VectorXd x(win.rows());
        for (std::size_t i = 0; i < rows.size(); ++i)
          x(static_cast<Eigen::Index>(i)) = l.tau_J()(rows[i], j);
        Eigen::VectorXd slow = x;
        zero_phase_lowpass(slow, rate, 5.0);
        win.col(j) = x - slow;
      }
      // Keep only the part from the label's start (the 0.5 s before is the low-pass's run-in).
      Eigen::Index from = 0;
      while (from < win.rows() && l.t()(rows[static_cast<std::size_t>(from)]) < lb.t_start) ++from;
      p.tap_windows.push_back(win.bottomRows(win.rows() - from));
    }
  }
  for (int j = 0; j < dof; ++j) p.range(j) = qmax(j) >= qmin(j) ? qmax(j) - qmin(j) : 0.0;
  return p;
}

}  // namespace dteach::identification::detail
