// Per-state tuning (tune_states.hpp): the logs cut by state, then the existing Tune() per state.
#include "dteach/tuning/tune_states.hpp"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "dteach/core/error.hpp"

namespace dteach::tuning {

std::string_view to_string(TuneState s) noexcept {
  return s == TuneState::force_free ? "force_free" : "locked";
}

namespace {

bool in_state(const log::JointLog& lg, log::Index i, TuneState state) {
  if (!lg.layout.has_state) return state == TuneState::locked;
  const bool free = lg.samples.state[i] == static_cast<int>(log::BehaviorState::force_free);
  return free == (state == TuneState::force_free);
}

/// Rows [first, last] of `lg` as a log of their own.
log::JointLog rows(const log::JointLog& lg, log::Index first, log::Index last) {
  log::JointLog out;
  out.meta = lg.meta;
  out.layout = lg.layout;
  const log::Index n = last - first + 1;
  out.samples.resize(lg.layout, n);
  out.samples.t = lg.samples.t.segment(first, n);
  for (log::Channel c : log::kAllChannels) {
    if (lg.layout.has_channel(c)) out.samples[c] = lg.samples[c].middleRows(first, n);
  }
  if (lg.layout.has_state) out.samples.state = lg.samples.state.segment(first, n);
  return out;
}

TuneData::Entry entry(log::JointLog lg, const TuneData::Entry& from, std::string name) {
  TuneData::Entry e;
  e.file = from.file;
  e.name = std::move(name);
  e.log = std::move(lg);
  e.log.meta.name = e.name;
  const auto& t = e.log.samples.t;
  e.duration_s = t.size() > 0 ? t[t.size() - 1] - t[0] : 0.0;
  if (e.log.layout.has_state) {
    for (log::Index i = 0; i < t.size(); ++i) {
      e.timeline.add(t[i], static_cast<log::BehaviorState>(e.log.samples.state[i]));
    }
  }
  return e;
}

/// The `tuning:` section of a calibration_yaml() text (its body, after the key line).
std::string tuning_body(const std::string& yaml) {
  const std::string key = "\ntuning:\n";
  const std::size_t at = yaml.find(key);
  return at == std::string::npos ? std::string() : yaml.substr(at + key.size());
}

}  // namespace

TuneData state_data(const TuneData& data, TuneState state, const recognizer::Params& prior,
                    double c1_factor) {
  TuneData out;
  out.files = data.files;
  for (const TuneData::Entry& from : data.logs) {
    const log::JointLog& lg = from.log;
    const log::Index n = lg.size();
    const bool tau = lg.layout.has_channel(log::Channel::tau_ext);
    int piece = 0;
    for (log::Index i = 0; i < n;) {
      if (!in_state(lg, i, state)) {
        ++i;
        continue;
      }
      log::Index end = i;  // last row of the run
      while (end + 1 < n && in_state(lg, end + 1, state)) ++end;
      // The first row after prior.s of quiet inside the run (the log's own first row needs none:
      // the recognizer starts there anyway).
      log::Index first = i;
      if (i > 0 && tau) {
        log::Index quiet_since = -1;
        first = -1;
        for (log::Index j = i; j <= end; ++j) {
          bool quiet = true;
          for (int k = 0; k < lg.dof(); ++k) {
            const double floor = prior.c1[static_cast<std::size_t>(k)] / c1_factor;
            quiet = quiet && std::abs(lg.tau_ext()(j, k)) < floor;
          }
          if (!quiet) {
            quiet_since = -1;
            continue;
          }
          if (quiet_since < 0) quiet_since = j;
          if (lg.samples.t[j] - lg.samples.t[quiet_since] >= prior.s - 1e-9) {
            first = j;
            break;
          }
        }
      }
      const log::Index last = end + 1 < n ? end + 1 : end;
      if (first >= 0 && last > first) {
        log::JointLog cut = rows(lg, first, last);
        const double t0 = lg.samples.t[first], t_state_end = lg.samples.t[end];
        for (const log::Label& l : lg.labels) {
          if (l.t_start >= t0 && l.t_start <= t_state_end) cut.labels.push_back(l);
        }
        out.logs.push_back(
            entry(std::move(cut), from,
                  from.name + "@" + std::string(to_string(state)) + std::to_string(++piece)));
      }
      i = end + 1;
    }
  }
  return out;
}

StatesSummary TuneStates(const TuneOptions& options, const recognizer::ParamSets& priors,
                         const TuneData& data, const Progress& progress) {
  priors.validate();
  StatesSummary out;
  // One job for the caller: the force_free set's solves continue the locked set's count, so
  // that done never goes back. While the locked set runs, the force_free set's share of the
  // total is the locked set's plan: the same options, so the same starts and temperatures (its
  // own total replaces it when it starts, should its prior free other parameters).
  std::int64_t before = 0;  // solves of the set already tuned
  std::int64_t ahead = -1;  // the force_free set's planned solves, once known
  std::int64_t done = 0;    // solves of the set being tuned
  for (TuneState state : {TuneState::locked, TuneState::force_free}) {
    TuneOptions o = options;
    o.prior = state == TuneState::locked ? priors.locked : priors.force_free;
    const TuneData pieces = state_data(data, state, o.prior, o.c1_factor);
    const bool last = state == TuneState::force_free;
    Progress sub;
    if (progress) {
      sub = [&, last](std::int64_t d, std::int64_t t) {
        if (ahead < 0) ahead = t;
        done = d;
        progress(before + d, before + t + (last ? 0 : ahead));
      };
    }
    try {
      (last ? out.force_free : out.locked) = Tune(o, pieces, sub);
      before += done;
      done = 0;
    } catch (const InputError& e) {
      throw InputError("tune --per-state: " + std::string(to_string(state)) + " state (" +
                       std::to_string(pieces.logs.size()) + " pieces of the logs): " + e.what());
    }
  }
  return out;
}

std::string StatesSummary::brief_report() const {
  return "locked set: " + locked.brief_report() + "force_free set: " + force_free.brief_report();
}

std::string StatesSummary::full_report() const {
  return "== locked set (every state but force_free) ==\n" + locked.full_report() +
         "\n== force_free set ==\n" + force_free.full_report();
}

std::string calibration_yaml(const StatesSummary& s, const TuneData& data,
                             const Provenance& provenance) {
  const std::string comment =
      "Per-state recognizer sets tuned by `dteach tune --per-state` (docs/formats.md) from\n"
      "labelled logs: the base map is the locked set, `force_free:` the force-free one.\n"
      "The `tuning:` / `tuning_force_free:` sections record each set's data, split, options\n"
      "and exact metrics; the recognizer parameter loaders ignore them.";
  std::string out = recognizer::to_yaml(s.tuned(), comment);
  // Of the data only the input files are written, and state_data() copies them unchanged: each
  // set's section is the same from `data` as from the pieces it was tuned on.
  out += "tuning:\n" + tuning_body(calibration_yaml(s.locked, data, provenance));
  out += "tuning_force_free:\n" + tuning_body(calibration_yaml(s.force_free, data, provenance));
  return out;
}

}  // namespace dteach::tuning
