#include "dteach/scoring/recognize.hpp"

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/number.hpp"

namespace dteach::scoring {

double window_dt_hint(const log::LogHeader& h) noexcept {
  double hint = 1e-4;
  if (h.meta.nominal_rate_hz > 0.0) hint = std::min(hint, 0.5 / h.meta.nominal_rate_hz);
  return hint;
}

void require_recognizable(const log::LogHeader& h, const recognizer::Params& params) {
  const Where w{h.ref.file.string(), h.ref.log, -1, ""};
  if (!h.layout.has_channel(log::Channel::tau_ext)) {
    throw InputError(context_message(
        w,
        "has no tau_ext (estimated contact torque), only tau_J; the recognizer needs tau_ext: "
        "fill it with `dteach estimate LOG -o OUT` (model-based, default Panda model; "
        "--urdf/--calibration for another robot) or export your controller's estimate"));
  }
  if (static_cast<int>(params.c1.size()) != h.layout.dof) {
    throw ConfigError(context_message(
        w, "the recognizer parameters have " + std::to_string(params.c1.size()) +
               " c1 thresholds but the log has " + std::to_string(h.layout.dof) + " joints"));
  }
  // A window shorter than one sample interval holds none (each interval starts a period before
  // the sample that ends it): int_v = int_f = 0 for every candidate, R2/R3 silently off.
  const double rate = h.meta.nominal_rate_hz;
  if (rate > 0.0 && std::isfinite(rate) && params.s * rate < 1.0 - 1e-9) {
    throw ConfigError(context_message(
        w, "the recognizer's s = " + format_shortest(params.s) +
               " s is shorter than the log's sample period (" + format_shortest(1.0 / rate) +
               " s, metadata nominal_rate_hz = " + format_shortest(rate) +
               " Hz): its zero-speed and zero-force windows would hold no sample, so R2/R3 "
               "could never reject; give s >= " +
               format_shortest(1.0 / rate) + " s"));
  }
  // The window buffer is sized from the log's metadata: name the field, not the internals.
  const double entries = recognizer::Recognizer::window_entries(params.s, window_dt_hint(h));
  if (entries > recognizer::kMaxWindowEntries) {
    throw InputError(context_message(
        w, "metadata nominal_rate_hz = " + format_shortest(h.meta.nominal_rate_hz) +
               " Hz with the recognizer's s = " + format_shortest(params.s) +
               " s needs a window of " + format_shortest(entries) + " samples, more than " +
               format_shortest(recognizer::kMaxWindowEntries) +
               "; the rate is implausible (fix nominal_rate_hz) or s too long"));
  }
}

namespace {

void run_block(recognizer::Recognizer& r, const log::SampleBlock& b, recognizer::Result& res) {
  const auto& dq = b[log::Channel::dq];
  const auto& f = b[log::Channel::tau_ext];
  const auto n = static_cast<std::size_t>(b.rows());
  const auto values = n * static_cast<std::size_t>(r.dof());
  r.step_block({std::span<const double>(b.t.data(), n), std::span<const double>(dq.data(), values),
                std::span<const double>(f.data(), values)},
               res.events);
}

/// Same through the offset remover (a separate loop: the default path stays exactly as it was).
void run_block(recognizer::Recognizer& r, recognizer::OffsetRemover& o, const log::SampleBlock& b,
               recognizer::Result& res) {
  const auto& dq = b[log::Channel::dq];
  const auto& f = b[log::Channel::tau_ext];
  const auto dof = static_cast<std::size_t>(r.dof());
  for (log::Index i = 0; i < b.rows(); ++i) {
    const recognizer::Sample s{b.t[i], std::span<const double>(dq.row(i).data(), dof),
                               std::span<const double>(f.row(i).data(), dof)};
    if (auto e = r.step(o.correct(s, r))) res.events.push_back(*e);
  }
}

recognizer::Result finish(const recognizer::Recognizer& r, recognizer::Result res) {
  res.samples = r.state().samples;
  res.skipped = r.state().skipped;
  return res;
}

log::LogHeader header_of(const log::JointLog& log) {
  log::LogHeader h;
  h.ref.log = log.meta.name;
  h.meta = log.meta;
  h.layout = log.layout;
  return h;
}

}  // namespace

recognizer::Result recognize(log::LogReader& reader, const recognizer::Params& params,
                             log::Index block_rows, const recognizer::OffsetParams& offset) {
  const log::LogHeader& h = reader.header();
  require_recognizable(h, params);
  recognizer::Recognizer r(params, h.layout.dof, window_dt_hint(h));
  recognizer::Result res;
  log::SampleBlock block;
  if (offset.mode == recognizer::ZeroOffset::none) {
    while (reader.next(block, block_rows)) run_block(r, block, res);
  } else {
    recognizer::OffsetRemover o(offset, params.c1);
    while (reader.next(block, block_rows)) run_block(r, o, block, res);
  }
  return finish(r, std::move(res));
}

recognizer::Result recognize(const log::JointLog& log, const recognizer::Params& params,
                             const recognizer::OffsetParams& offset) {
  const log::LogHeader h = header_of(log);
  require_recognizable(h, params);
  recognizer::Recognizer r(params, log.dof(), window_dt_hint(h));
  recognizer::Result res;
  if (offset.mode == recognizer::ZeroOffset::none) {
    run_block(r, log.samples, res);
  } else {
    recognizer::OffsetRemover o(offset, params.c1);
    run_block(r, o, log.samples, res);
  }
  return finish(r, std::move(res));
}

void remove_offsets(log::JointLog& log, const recognizer::Params& params,
                    const recognizer::OffsetParams& offset) {
  if (offset.mode == recognizer::ZeroOffset::none) return;
  const log::LogHeader h = header_of(log);
  require_recognizable(h, params);
  recognizer::Recognizer r(params, log.dof(), window_dt_hint(h));
  recognizer::OffsetRemover o(offset, params.c1);
  auto& dq = log.samples[log::Channel::dq];
  auto& f = log.samples[log::Channel::tau_ext];
  const auto dof = static_cast<std::size_t>(log.dof());
  for (log::Index i = 0; i < log.samples.rows(); ++i) {
    const recognizer::Sample s{log.samples.t[i], std::span<const double>(dq.row(i).data(), dof),
                               std::span<const double>(f.row(i).data(), dof)};
    const recognizer::Sample c = o.correct(s, r);
    (void)r.step(c);
    for (std::size_t j = 0; j < dof; ++j) f(i, static_cast<Eigen::Index>(j)) = c.tau_ext[j];
  }
}

}  // namespace dteach::scoring
