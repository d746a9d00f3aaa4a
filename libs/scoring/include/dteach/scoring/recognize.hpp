#pragma once
/// The recognizer run over logs: the glue between the log readers and the algorithm, which
/// itself knows no file or log (dteach::recognizer needs only dteach::core).
#include "dteach/log/io.hpp"
#include "dteach/log/log.hpp"
#include "dteach/recognizer/offset.hpp"
#include "dteach/recognizer/recognizer.hpp"

namespace dteach::scoring {

/// Refuses a log without tau_ext (InputError explaining how to get it), one whose dof differs
/// from the params (ConfigError), and one whose nominal rate would need a window above
/// recognizer::kMaxWindowEntries (InputError naming nominal_rate_hz).
void require_recognizable(const log::LogHeader& header, const recognizer::Params& params);

/// Smallest sample spacing the window is sized for [s]: 1e-4 s, or half the nominal period of a
/// faster log (closer samples are merged, never lost: docs/recognizer.md).
[[nodiscard]] double window_dt_hint(const log::LogHeader& header) noexcept;

/// Streams a log through a Recognizer in blocks of `block_rows` samples; the events are the same
/// whatever the block size. With `offset` (mode != none) tau_ext passes an OffsetRemover gated by
/// the recognizer's phase first (docs/recognizer.md, "Beyond the paper").
[[nodiscard]] recognizer::Result recognize(log::LogReader& reader, const recognizer::Params& params,
                                           log::Index block_rows = 65536,
                                           const recognizer::OffsetParams& offset = {});
/// Same on a log in memory.
[[nodiscard]] recognizer::Result recognize(const log::JointLog& log,
                                           const recognizer::Params& params,
                                           const recognizer::OffsetParams& offset = {});
/// Replaces the log's tau_ext by what recognize() with `offset` feeds the recognizer (the
/// remover gated by a Recognizer with `params`), e.g. to tune on corrected data. No-op for none.
void remove_offsets(log::JointLog& log, const recognizer::Params& params,
                    const recognizer::OffsetParams& offset);

}  // namespace dteach::scoring
