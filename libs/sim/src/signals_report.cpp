// Signal generator reports: status names, the brief and the full report.
#include "dteach/sim/signals.hpp"

#include <string>

#include "signals_detail.hpp"

namespace dteach::sim {

using namespace detail;  // NOLINT(google-build-using-namespace): the files' private header

std::string_view to_string(SignalStatus s) noexcept {
  switch (s) {
    case SignalStatus::ok:
      return "ok";
    case SignalStatus::infeasible:
      return "infeasible";
  }
  return "invalid";
}

namespace detail {

std::string event_line(const EventTruth& e) {
  std::string s = "  " + fmtp(e.t_start) + ".." + fmtp(e.t_end) + " s " +
                  std::string(log::to_string(e.kind)) + " (" +
                  std::string(log::to_string(e.state)) + ")";
  if (e.joint > 0) s += " joint " + std::to_string(e.joint);
  if (e.fast_taps) s += " fast double tap";
  switch (e.fast_taps ? log::LabelKind::double_tap : e.kind) {
    case log::LabelKind::double_tap:
    case log::LabelKind::single_tap:
      for (std::size_t i = 0; i < e.pulses.size(); ++i) {
        s += ", tap" + std::to_string(i + 1) + " " + fmtp(e.pulses[i].amplitude, 2) + " Nm/" +
             fmtp(1000.0 * e.pulses[i].duration, 0) + " ms at " + fmtp(e.pulses[i].t_peak);
      }
      if (e.pulses.size() == 2) {
        s += ", interval " + fmtp(e.interval_s) + " s, ratio " + fmtp(e.amplitude_ratio, 2);
      }
      s += ", resonance " + fmtp(e.resonance_hz, 1) + " Hz zeta " + fmtp(e.damping_ratio, 3) +
           " rebound " + fmtp(e.rebound, 2);
      if (e.state == log::BehaviorState::force_free) {
        s += ", preamble " + fmtp(e.force_nm, 1) + " Nm settle " + fmtp(e.settle_s, 2) + " s";
      }
      break;
    case log::LabelKind::pseudo_double_tap:
      s += ", cruise " + fmtp(e.force_nm, 1) + " Nm, humps " + fmtp(e.pulses[0].amplitude, 2) +
           "/" + fmtp(e.pulses[1].amplitude, 2) + " Nm, interval " + fmtp(e.interval_s) +
           " s, min motion " + fmtp(e.min_motion_deg, 2) + " deg/0.1 s, draws " +
           std::to_string(e.attempts);
      break;
    case log::LabelKind::push:
      s += ", plateau " + fmtp(e.force_nm, 2) + " Nm, ramps " + fmtp(e.ramp_up_s, 2) + "/" +
           fmtp(e.ramp_down_s, 2) + " s, plateau " + fmtp(e.plateau_s, 2) + " s";
      break;
    default:
      s += ", force " + fmtp(e.force_nm, 1) + " Nm for " + fmtp(e.plateau_s, 2) + " s";
      break;
  }
  return s + "\n";
}

}  // namespace detail

std::string SignalSummary::brief_report() const {
  const SignalOptions& o = options;
  long long samples = 0;
  for (const auto& l : logs) samples += static_cast<long long>(l.size());
  std::string s = std::string(kSignalsGenerator) + " v" + std::to_string(kSignalsVersion) +
                  " seed " + std::to_string(o.seed) + ": " + std::to_string(o.logs) + " logs x " +
                  fmt(o.duration_s) + " s at " + fmt(o.rate_hz) + " Hz (jitter " + fmt(o.jitter) +
                  "), dof " + std::to_string(o.dof) + ", " + std::to_string(samples) +
                  " samples: " + std::string(to_string(status)) + "\n";
  if (!ok()) return s + "  " + message + "\n";
  s += "  events per log: " + counts_text(o.counts()) + "\n  labels:";
  for (int k = 0; k < log::kLabelKindCount; ++k) {
    const long long c = label_counts[static_cast<std::size_t>(k)];
    if (c > 0)
      s += " " + std::string(log::to_string(static_cast<log::LabelKind>(k))) + " " +
           std::to_string(c);
  }
  return s + "\n";
}

std::string SignalSummary::full_report() const {
  std::string s = brief_report();
  for (std::size_t i = 0; i < logs.size(); ++i) {
    const auto& l = logs[i];
    s += "log " + l.meta.name + ": " + std::to_string(l.size()) + " samples, t " + fmtp(l.t()[0]) +
         ".." + fmtp(l.t()[l.size() - 1]) + " s, " + std::to_string(l.labels.size()) +
         " labels, q0 " + show(truth[i].q0) + "\n";
    for (const auto& e : truth[i].events) s += event_line(e);
  }
  return s;
}


}  // namespace dteach::sim
