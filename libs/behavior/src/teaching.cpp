#include "dteach/behavior/teaching.hpp"

#include <cmath>
#include <optional>
#include <utility>

#include "dteach/core/error.hpp"
#include "dteach/core/validate.hpp"
#include "vector_norm.hpp"

namespace dteach::behavior {

namespace {

using detail::norm;

}  // namespace

void TeachingParams::validate(int dof) const {
  recognizer.validate(dof);
  if (force_free_recognizer) force_free_recognizer->validate(dof);
  offset.validate();
  const Validator v("teaching parameter");
  if (!Validator::within(teach_force, above(0.0), unbounded()))
    v.fail("teach_force", teach_force, "must be a finite number > 0 [Nm]");
  if (!Validator::within(idle_timeout_s, at_least(0.0), unbounded()))
    v.fail("idle_timeout_s", idle_timeout_s,
           "must be a finite number >= 0 (0 disables the timeout)");
  if (median_window < 1 || median_window % 2 == 0)
    v.fail("median_window", std::to_string(median_window), "must be odd and >= 1 samples");
  v.non_negative("min_segment_s", min_segment_s);
  if (max_points < 2 || max_points > 100000000)
    v.fail("max_points", std::to_string(max_points), "must be in [2, 1e8]");
  if (!Validator::within(min_dt_hint, above(0.0), unbounded()))
    v.fail("min_dt_hint", min_dt_hint, "must be a finite number > 0 [s]");
}

TeachingMachine::TeachingMachine(TeachingParams params, int dof)
    : params_((params.validate(dof), std::move(params))),
      dof_(dof),
      rec_(params_.recognizer, dof, params_.min_dt_hint),
      rec_free_(params_.per_state()
                    ? std::optional<recognizer::Recognizer>(
                          std::in_place, *params_.force_free_recognizer, dof, params_.min_dt_hint)
                    : std::nullopt),
      offset_(params_.offset, params_.recognizer.c1) {
  const auto n = static_cast<std::size_t>(dof);
  state_.q_lock = JointVector::Zero(dof);
  state_.seg_t.assign(params_.max_points, 0.0);
  state_.seg_q.assign(params_.max_points * n, 0.0);
  state_.seg_tau.assign(params_.max_points * n, 0.0);
  out_.q_set = JointVector::Zero(dof);
  out_.dq_set = JointVector::Zero(dof);
}

void TeachingMachine::lock(double t, Trigger why, std::span<const double> q,
                           const Event& base) noexcept {
  Event e = base;
  e.t = t;
  e.from = state_.state;
  e.to = BehaviorState::locked;
  e.trigger = why;
  const bool from_free = state_.state == BehaviorState::force_free;
  state_.state = BehaviorState::locked;
  state_.t_entered = t;
  state_.tap_since_lock = false;
  // T8. A non-finite measurement keeps the joint's previous lock: a NaN set point would stay.
  for (int j = 0; j < dof_; ++j) {
    const double v = q[static_cast<std::size_t>(j)];
    if (std::isfinite(v)) state_.q_lock[j] = v;
  }
  if (from_free) {
    // T4: the segment ends where the demonstration ended: before the excursion of the double
    // tap that locks (its first tap moves a force-free arm), or at the last effective force.
    std::size_t keep = state_.seg_n;
    if (why == Trigger::double_tap) {
      while (keep > 0 && state_.seg_t[keep - 1] >= base.tap.t_start) --keep;
    } else if (why == Trigger::no_teaching_force) {
      while (keep > 1 && state_.seg_t[keep - 1] > state_.t_last_force) --keep;
    }
    state_.seg_keep = keep;
    state_.seg_end = why;
    ++state_.segments;
    const bool save =
        keep >= 2 && state_.seg_t[keep - 1] - state_.seg_t[0] >= params_.min_segment_s - 1e-9;
    if (!save) state_.seg_keep = 0;
    out_.segment_done = save;
    e.point = save ? static_cast<long long>(keep) : 0;
  }
  emit(e);
}

const TeachingOutput& TeachingMachine::step(const TeachingInput& in) noexcept {
  if (params_.offset.mode == recognizer::ZeroOffset::none) return advance(in);
  TeachingInput c = in;
  // With per-state sets the bias holds while either recognizer has a candidate open.
  const bool open = rec_.state().phase != recognizer::Phase::idle ||
                    (rec_free_ && rec_free_->state().phase != recognizer::Phase::idle);
  c.tau_ext = offset_.step(in.t, in.dq, in.tau_ext, open);
  return advance(c);
}

void TeachingMachine::reject_stale(double t, const recognizer::Event& tap) noexcept {
  Event e;
  e.t = t;
  e.from = e.to = state_.state;
  e.trigger = Trigger::tap_rejected;
  e.joint = tap.joint;
  e.tap = tap;
  e.value = tap.t_start;  // began before the state was entered ...
  e.threshold = state_.t_entered;  // ... at this time
  emit(e);
}

const TeachingOutput& TeachingMachine::advance(const TeachingInput& in) noexcept {
  out_.events.clear();
  out_.recorded = false;
  out_.segment_done = false;
  if (state_.state == BehaviorState::closed) {  // T1
    // Locking needs a position to hold: wait for a sample whose q is finite.
    for (int j = 0; j < dof_; ++j) {
      if (!std::isfinite(in.q[static_cast<std::size_t>(j)])) {
        out_.state = state_.state;
        out_.mode = controller::Mode::position;
        return out_;
      }
    }
    Event e;
    e.t = in.t;
    e.from = BehaviorState::closed;
    e.to = BehaviorState::locked;
    e.trigger = Trigger::start;
    emit(e);
    state_.state = BehaviorState::locked;
    state_.t_entered = in.t;
    for (int j = 0; j < dof_; ++j) state_.q_lock[j] = in.q[static_cast<std::size_t>(j)];
  }
  // T10: both sets see every sample (each keeps its own window and hold-off across a switch);
  // the set of the state the arm is in at this sample decides, the other's outcome is dropped.
  std::optional<recognizer::Event> ev = rec_.step({in.t, in.dq, in.tau_ext});
  if (rec_free_) {
    std::optional<recognizer::Event> ev_free = rec_free_->step({in.t, in.dq, in.tau_ext});
    if (state_.state == BehaviorState::force_free) ev = ev_free;
  }
  const double f = norm(in.tau_ext);
  if (ev && !ev->recognized) {  // T7: rejected candidates are notices
    Event e;
    e.t = in.t;
    e.from = e.to = state_.state;
    e.trigger = Trigger::tap_rejected;
    e.joint = ev->joint;
    e.tap = *ev;
    emit(e);
  }
  if (state_.state == BehaviorState::locked) {
    // T9: only a double tap that began after the lock frees the arm; one whose first excursion
    // began before (its first tap still in force-free, or before the session) is ignored.
    const bool fresh = ev && ev->recognized && ev->t_start >= state_.t_entered - 1e-9;
    if (ev && ev->recognized && !fresh) reject_stale(in.t, *ev);
    if (fresh) {
      Event e;
      e.t = in.t;
      e.from = BehaviorState::locked;
      e.to = BehaviorState::force_free;
      e.trigger = Trigger::double_tap;
      e.joint = ev->joint;
      e.tap = *ev;
      emit(e);
      ++state_.double_taps;
      state_.tap_since_lock = true;
      state_.state = BehaviorState::force_free;
      state_.t_entered = in.t;
      state_.t_last_force = in.t;
      state_.seg_n = 0;
      state_.seg_keep = 0;
    }
  } else if (ev && ev->recognized && ev->t_start < state_.t_entered - 1e-9) {
    // T10: a double tap whose first excursion began before force-free was entered (the
    // force-free set's view of the taps that unlocked) does not lock again.
    reject_stale(in.t, *ev);
  } else if (ev && ev->recognized) {  // force-free
    Event e;
    e.joint = ev->joint;
    e.tap = *ev;
    ++state_.double_taps;
    lock(in.t, Trigger::double_tap, in.q, e);
  }
  if (state_.state == BehaviorState::force_free) {
    const auto n = static_cast<std::size_t>(dof_);
    if (state_.seg_n < params_.max_points) {
      const std::size_t i = state_.seg_n++;
      state_.seg_t[i] = in.t;
      for (std::size_t j = 0; j < n; ++j) {
        state_.seg_q[i * n + j] = in.q[j];
        state_.seg_tau[i * n + j] = in.tau_ext[j];
      }
      out_.recorded = true;
    }
    if (f > params_.teach_force) state_.t_last_force = in.t;  // T2, T3
    if (state_.seg_n >= params_.max_points) {
      Event e;
      e.value = static_cast<double>(state_.seg_n);
      lock(in.t, Trigger::segment_full, in.q, e);
    } else if (params_.idle_timeout_s > 0.0 &&
               in.t - state_.t_last_force >= params_.idle_timeout_s - 1e-9) {
      Event e;
      e.value = in.t - state_.t_last_force;
      e.threshold = params_.teach_force;
      lock(in.t, Trigger::no_teaching_force, in.q, e);
    }
  }
  out_.state = state_.state;
  if (state_.state == BehaviorState::force_free) {
    out_.mode = controller::Mode::force_free;
    for (int j = 0; j < dof_; ++j) out_.q_set[j] = in.q[static_cast<std::size_t>(j)];
  } else {
    out_.mode = controller::Mode::position;
    out_.q_set = state_.q_lock;
  }
  return out_;
}

const TeachingOutput& TeachingMachine::finish(double t) noexcept {
  out_.events.clear();
  out_.recorded = false;
  out_.segment_done = false;
  if (state_.state == BehaviorState::force_free) {
    const auto n = static_cast<std::size_t>(dof_);
    const std::size_t last = state_.seg_n > 0 ? state_.seg_n - 1 : 0;
    std::span<const double> q(state_.seg_q.data() + last * n, n);
    Event e;
    lock(t, Trigger::session_end, q, e);
  }
  out_.state = state_.state;
  out_.mode = controller::Mode::position;
  out_.q_set = state_.q_lock;
  return out_;
}

RecordedSegment TeachingMachine::segment() const noexcept {
  if (!out_.segment_done) return {};
  const std::size_t k = state_.seg_keep;
  const auto n = static_cast<std::size_t>(dof_);
  return {{state_.seg_t.data(), k},
          {state_.seg_q.data(), k * n},
          {state_.seg_tau.data(), k * n},
          state_.seg_end};
}

}  // namespace dteach::behavior
