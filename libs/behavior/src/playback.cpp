#include "dteach/behavior/playback.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "dteach/core/error.hpp"
#include "dteach/core/validate.hpp"
#include "vector_norm.hpp"

namespace dteach::behavior {

namespace {

using detail::norm;

}  // namespace

void PlaybackParams::validate(int dof) const {
  recognizer.validate(dof);
  offset.validate();
  const Validator v("playback parameter");
  v.size("collision_threshold", collision_threshold.size(), dof);
  v.positive_each("collision_threshold", collision_threshold);
  v.size("v_max", v_max.size(), dof);
  v.positive_each("v_max", v_max);
  v.size("a_max", a_max.size(), dof);
  v.positive_each("a_max", a_max);
  v.positive("reach_tol", reach_tol);
  v.non_negative("settle_max_s", settle_max_s);
  v.positive("estop_speed", estop_speed);
  v.positive("estop_max_s", estop_max_s);
  v.positive("yield_force", yield_force);
  v.non_negative("yield_min_s", yield_min_s);
  v.non_negative("release_s", release_s);
  v.positive("rearm_max_s", rearm_max_s);
  v.positive("min_dt_hint", min_dt_hint);
}

PlaybackMachine::PlaybackMachine(PlaybackParams params, const Trajectory& traj)
    : params_(
          (traj.validate({"", traj.name, -1, ""}), params.validate(traj.dof()), std::move(params))),
      dof_(traj.dof()),
      rec_(params_.recognizer, dof_, params_.min_dt_hint),
      offset_(params_.offset, params_.recognizer.c1) {
  const Eigen::Index n = traj.size();
  q_ = traj.q;
  dq_ = SampleMatrix::Zero(n, dof_);
  times_.resize(n);
  if (params_.mode == PlaybackMode::tracking) {
    for (Eigen::Index i = 0; i < n; ++i) times_[i] = traj.t[i] - traj.t[0];
    for (Eigen::Index i = 0; i + 1 < n; ++i)
      dq_.row(i) = (q_.row(i + 1) - q_.row(i)) / (times_[i + 1] - times_[i]);
  } else {
    // P7: each segment's duration from the limits of a rest-to-rest cubic (peak speed 1.5 d/T,
    // peak acceleration 6 d/T^2), Catmull-Rom tangents at the inner via points.
    times_[0] = 0.0;
    for (Eigen::Index i = 0; i + 1 < n; ++i) {
      double T = 0.01;
      for (int j = 0; j < dof_; ++j) {
        const double d = std::abs(q_(i + 1, j) - q_(i, j));
        const auto ju = static_cast<std::size_t>(j);
        T = std::max({T, 1.5 * d / params_.v_max[ju], std::sqrt(6.0 * d / params_.a_max[ju])});
      }
      times_[i + 1] = times_[i] + T;
    }
    for (Eigen::Index i = 1; i + 1 < n; ++i)
      dq_.row(i) = (q_.row(i + 1) - q_.row(i - 1)) / (times_[i + 1] - times_[i - 1]);
  }
  state_.q_from = state_.q_to = state_.q_hold = JointVector::Zero(dof_);
  out_.q_set = JointVector::Zero(dof_);
  out_.dq_set = JointVector::Zero(dof_);
}

void PlaybackMachine::enter(BehaviorState s, double t) noexcept {
  state_.state = s;
  state_.t_entered = t;
}

void PlaybackMachine::start_profile(double t, std::span<const double> q) noexcept {
  // P2: one scaling s(t) in [0, 1] for all joints (a straight line in joint space), trapezoidal
  // in s with the tightest joint's limits: s' <= min v_i / d_i, s'' <= min a_i / d_i.
  state_.profile_started = true;
  state_.t_profile0 = t;
  double vs = 1e300, as = 1e300;
  for (int j = 0; j < dof_; ++j) {
    state_.q_from[j] = q[static_cast<std::size_t>(j)];
    state_.q_to[j] = q_(state_.first, j);
    const double d = std::abs(state_.q_to[j] - state_.q_from[j]);
    if (d > 0.0) {
      vs = std::min(vs, params_.v_max[static_cast<std::size_t>(j)] / d);
      as = std::min(as, params_.a_max[static_cast<std::size_t>(j)] / d);
    }
  }
  state_.profile_vs = vs;
  state_.profile_as = as;
  if (vs >= 1e300) {
    state_.profile_T = 0.0;
  } else if (vs * vs / as >= 1.0) {
    state_.profile_T = 2.0 / std::sqrt(as);
    state_.profile_vs = std::sqrt(as);
  } else {
    state_.profile_T = 1.0 / vs + vs / as;
  }
}

// P11: the first joint with a non-finite q, dq or tau_ext (-1: all finite). Every comparison
// with a NaN is false, so without this a faulty estimate would never be a collision.
int PlaybackMachine::non_finite_joint(const PlaybackInput& in) const noexcept {
  for (int j = 0; j < dof_; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    if (!std::isfinite(in.q[ju]) || !std::isfinite(in.dq[ju]) || !std::isfinite(in.tau_ext[ju]))
      return j;
  }
  return -1;
}

// P3: any joint over its threshold; the worst ratio names the joint. P11: any non-finite input.
bool PlaybackMachine::check_collision(const PlaybackInput& in) noexcept {
  const int bad = non_finite_joint(in);
  if (bad >= 0) {
    react(in, Trigger::non_finite_input, bad, std::numeric_limits<double>::quiet_NaN(),
          std::numeric_limits<double>::quiet_NaN());
    return true;
  }
  int k = -1;
  double worst = 1.0;
  for (int j = 0; j < dof_; ++j) {
    const auto ju = static_cast<std::size_t>(j);
    const double r = std::abs(in.tau_ext[ju]) / params_.collision_threshold[ju];
    if (r > worst) worst = r, k = j;
  }
  if (k < 0) return false;
  const auto ku = static_cast<std::size_t>(k);
  react(in, Trigger::collision, k, std::abs(in.tau_ext[ku]), params_.collision_threshold[ku]);
  return true;
}

void PlaybackMachine::react(const PlaybackInput& in, Trigger why, int joint, double value,
                            double threshold) noexcept {
  const BehaviorState from = state_.state;
  if (from == BehaviorState::tracking || from == BehaviorState::via_point) {
    // P5: the points passed are executed and erased; the next one is the new start. Passed
    // means commanded: between host ticks the set point runs on at its velocity up to this
    // tick's plan time, so with points closer than the host period more than cur + 1 were
    // commanded already (the host extrapolated past them).
    const Eigen::Index n = times_.size();
    const double tau = in.t - state_.t_track0 + times_[state_.first];
    Eigen::Index next = std::min<Eigen::Index>(state_.cur + 1, n - 1);
    while (next < n - 1 && times_[next] < tau - 1e-9) ++next;
    state_.first = next;
  }
  Event e;
  e.t = in.t;
  e.from = from;
  e.to = BehaviorState::emergency_stop;
  e.trigger = why;
  e.joint = joint;
  e.value = value;
  e.threshold = threshold;
  e.point = state_.first;
  emit(e);
  ++state_.collisions;
  enter(BehaviorState::emergency_stop, in.t);
  state_.t_reaction = in.t;
  // Frozen where the reaction began; a non-finite measurement keeps the last command instead.
  bool q_ok = true;
  for (int j = 0; j < dof_; ++j) q_ok = q_ok && std::isfinite(in.q[static_cast<std::size_t>(j)]);
  if (q_ok) {
    for (int j = 0; j < dof_; ++j) state_.q_hold[j] = in.q[static_cast<std::size_t>(j)];
  } else {
    state_.q_hold = out_.q_set;
  }
}

void PlaybackMachine::follow(double t) noexcept {
  const Eigen::Index n = times_.size();
  const double tau = t - state_.t_track0 + times_[state_.first];
  while (state_.cur + 1 < n && times_[state_.cur + 1] <= tau + 1e-9) ++state_.cur;
  if (state_.cur >= n - 1) {
    out_.q_set = q_.row(n - 1).transpose();
    out_.dq_set.setZero();
    Event e;
    e.t = t;
    e.from = state_.state;
    e.to = BehaviorState::done;
    e.trigger = Trigger::end_of_trajectory;
    e.point = n - 1;
    emit(e);
    enter(BehaviorState::done, t);
    return;
  }
  const Eigen::Index i = state_.cur;
  const double h = times_[i + 1] - times_[i];
  const double u = std::clamp((tau - times_[i]) / h, 0.0, 1.0);
  if (params_.mode == PlaybackMode::tracking) {  // P9
    for (int j = 0; j < dof_; ++j) {
      out_.q_set[j] = q_(i, j) + u * (q_(i + 1, j) - q_(i, j));
      out_.dq_set[j] = dq_(i, j);
    }
  } else {
    // Cubic Hermite; the current start has zero tangent (the arm starts from rest there).
    const double u2 = u * u, u3 = u2 * u;
    const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2,
                 h11 = u3 - u2;
    const double d00 = (6 * u2 - 6 * u) / h, d10 = 3 * u2 - 4 * u + 1, d01 = (-6 * u2 + 6 * u) / h,
                 d11 = 3 * u2 - 2 * u;
    for (int j = 0; j < dof_; ++j) {
      const double m0 = i == state_.first ? 0.0 : dq_(i, j);
      const double m1 = dq_(i + 1, j);
      out_.q_set[j] = h00 * q_(i, j) + h10 * h * m0 + h01 * q_(i + 1, j) + h11 * h * m1;
      out_.dq_set[j] = d00 * q_(i, j) + d10 * m0 + d01 * q_(i + 1, j) + d11 * m1;
    }
  }
  out_.point = static_cast<long long>(i);
  out_.moving_setpoint = true;
}

const PlaybackOutput& PlaybackMachine::step(const PlaybackInput& in) noexcept {
  if (params_.offset.mode == recognizer::ZeroOffset::none) return advance(in);
  PlaybackInput c = in;
  c.tau_ext = offset_.step(in.t, in.dq, in.tau_ext, rec_.state().phase != recognizer::Phase::idle);
  return advance(c);
}

const PlaybackOutput& PlaybackMachine::advance(const PlaybackInput& in) noexcept {
  out_.events.clear();
  out_.point = -1;
  out_.moving_setpoint = false;
  const std::optional<recognizer::Event> ev = rec_.step({in.t, in.dq, in.tau_ext});
  const double f = norm(in.tau_ext);
  const bool finite = non_finite_joint(in) < 0;
  if (state_.state == BehaviorState::closed) {  // P1
    Event e;
    e.t = in.t;
    e.from = BehaviorState::closed;
    e.to = BehaviorState::back_to_start;
    e.trigger = Trigger::start;
    e.point = state_.first;
    emit(e);
    enter(BehaviorState::back_to_start, in.t);
    state_.profile_started = false;
    for (int j = 0; j < dof_; ++j) state_.q_hold[j] = in.q[static_cast<std::size_t>(j)];
  }
  switch (state_.state) {
    case BehaviorState::back_to_start: {
      if (!finite) {  // P11, armed or not
        check_collision(in);
        break;
      }
      if (!state_.profile_started) {
        // P4: the interpolation (and collision detection) starts once the contact that
        // restarted it (the double tap's tail) has cleared.
        bool quiet = true;
        for (int j = 0; j < dof_; ++j) {
          const auto ju = static_cast<std::size_t>(j);
          quiet = quiet && std::abs(in.tau_ext[ju]) <= params_.collision_threshold[ju];
        }
        if (quiet) {
          start_profile(in.t, in.q);
        } else if (in.t - state_.t_entered >= params_.rearm_max_s - 1e-9) {
          check_collision(in);
          break;
        } else {
          out_.q_set = state_.q_hold;
          out_.dq_set.setZero();
          break;
        }
      }
      if (check_collision(in)) break;
      const double T = state_.profile_T, vs = state_.profile_vs, as = state_.profile_as;
      const double tau = in.t - state_.t_profile0;
      double s = 1.0, sd = 0.0;
      if (tau < T) {
        const double ta = vs / as;
        if (tau < ta) {
          s = 0.5 * as * tau * tau, sd = as * tau;
        } else if (tau < T - ta) {
          s = 0.5 * as * ta * ta + vs * (tau - ta), sd = vs;
        } else {
          s = 1.0 - 0.5 * as * (T - tau) * (T - tau), sd = as * (T - tau);
        }
        out_.moving_setpoint = true;
      }
      double err = 0.0;
      for (int j = 0; j < dof_; ++j) {
        const double d = state_.q_to[j] - state_.q_from[j];
        out_.q_set[j] = state_.q_from[j] + s * d;
        out_.dq_set[j] = sd * d;
        err = std::max(err, std::abs(in.q[static_cast<std::size_t>(j)] - state_.q_to[j]));
      }
      if (tau >= T && (err < params_.reach_tol || tau - T >= params_.settle_max_s - 1e-9)) {
        Event e;
        e.t = in.t;
        e.from = BehaviorState::back_to_start;
        e.to = params_.mode == PlaybackMode::tracking ? BehaviorState::tracking
                                                      : BehaviorState::via_point;
        e.trigger = Trigger::reached_start;
        e.value = err;
        e.threshold = params_.reach_tol;
        e.point = state_.first;
        emit(e);
        enter(e.to, in.t);
        state_.t_track0 = in.t;
        state_.cur = state_.first;
        follow(in.t);
      }
      break;
    }
    case BehaviorState::tracking:
    case BehaviorState::via_point:
      if (check_collision(in)) break;
      follow(in.t);
      break;
    default:
      break;
  }
  if (state_.state == BehaviorState::emergency_stop) {
    const double v = norm(in.dq);
    // P6; P11: never on non-finite input (the compliant equilibrium would be the bad q).
    const bool stopped = finite && (v < params_.estop_speed || in.controller_stopped);
    const bool late = finite && in.t - state_.t_entered >= params_.estop_max_s - 1e-9;
    if (stopped || late) {
      Event e;
      e.t = in.t;
      e.from = BehaviorState::emergency_stop;
      e.to = BehaviorState::compliant;
      e.trigger = stopped ? Trigger::stopped : Trigger::estop_timeout;
      e.value = stopped ? v : in.t - state_.t_entered;
      e.threshold = stopped ? params_.estop_speed : params_.estop_max_s;
      emit(e);
      enter(BehaviorState::compliant, in.t);
      for (int j = 0; j < dof_; ++j) state_.q_hold[j] = in.q[static_cast<std::size_t>(j)];
      Event r;
      r.t = in.t;
      r.from = r.to = BehaviorState::compliant;
      r.trigger = Trigger::request_clear;
      emit(r);
      state_.yielding = false;
      state_.t_over = state_.t_under = -1.0;
    }
  } else if (state_.state == BehaviorState::compliant && !finite) {
    check_collision(in);  // P11: back to the e-stop
  } else if (state_.state == BehaviorState::compliant) {
    // P12: only a double tap that began in COMPLIANT (and after the sample that triggered the
    // reaction, which may be the same tick) restarts. One whose first excursion began before
    // (the collision spike, a rebound during the e-stop) is not the human's request.
    if (ev && ev->recognized && ev->t_start >= state_.t_entered - 1e-9 &&
        ev->t_start > state_.t_reaction + 1e-9) {
      ++state_.double_taps;
      ++state_.restarts;
      Event e;
      e.t = in.t;
      e.from = BehaviorState::compliant;
      e.to = BehaviorState::back_to_start;
      e.trigger = Trigger::double_tap;
      e.joint = ev->joint;
      e.tap = *ev;
      e.point = state_.first;
      emit(e);
      enter(BehaviorState::back_to_start, in.t);
      state_.profile_started = false;
      for (int j = 0; j < dof_; ++j) state_.q_hold[j] = in.q[static_cast<std::size_t>(j)];
    } else {
      if (ev) {
        Event e;
        e.t = in.t;
        e.from = e.to = BehaviorState::compliant;
        e.trigger = Trigger::tap_rejected;
        e.joint = ev->joint;
        e.tap = *ev;
        if (ev->recognized) e.value = ev->t_start, e.threshold = state_.t_entered;
        emit(e);
      }
      // P8: yield / back to equilibrium notices (Table 3, times 3 and 4).
      if (f > params_.yield_force) {
        state_.t_under = -1.0;
        if (state_.t_over < 0.0) state_.t_over = in.t;
        if (!state_.yielding && in.t - state_.t_over >= params_.yield_min_s - 1e-9) {
          state_.yielding = true;
          Event e;
          e.t = in.t;
          e.from = e.to = BehaviorState::compliant;
          e.trigger = Trigger::external_force;
          e.value = f;
          e.threshold = params_.yield_force;
          emit(e);
        }
      } else {
        state_.t_over = -1.0;
        if (state_.yielding) {
          if (state_.t_under < 0.0) state_.t_under = in.t;
          if (in.t - state_.t_under >= params_.release_s - 1e-9) {
            state_.yielding = false;
            Event e;
            e.t = in.t;
            e.from = e.to = BehaviorState::compliant;
            e.trigger = Trigger::force_released;
            e.value = f;
            e.threshold = params_.yield_force;
            emit(e);
          }
        }
      }
    }
  }
  out_.state = state_.state;
  switch (state_.state) {
    case BehaviorState::emergency_stop:
      out_.mode = controller::Mode::emergency_stop;
      out_.q_set = state_.q_hold;
      out_.dq_set.setZero();
      break;
    case BehaviorState::compliant:
      out_.mode = controller::Mode::compliant;
      out_.q_set = state_.q_hold;
      out_.dq_set.setZero();
      break;
    case BehaviorState::back_to_start:
      out_.mode = controller::Mode::position;
      // Not armed yet (P4), including the restart tick itself: hold where the restart found
      // the arm, not the compliant equilibrium of the tick before.
      if (!state_.profile_started) {
        out_.q_set = state_.q_hold;
        out_.dq_set.setZero();
      }
      break;
    case BehaviorState::done:
      out_.mode = controller::Mode::position;
      out_.q_set = q_.row(times_.size() - 1).transpose();
      out_.dq_set.setZero();
      break;
    default:
      out_.mode = controller::Mode::position;
      break;
  }
  return out_;
}

}  // namespace dteach::behavior
