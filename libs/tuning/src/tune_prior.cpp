// The second-threshold rule of a tuning prior (tune_prior.hpp).
#include "dteach/tuning/tune_prior.hpp"

#include <algorithm>

#include "dteach/core/error.hpp"

namespace dteach::tuning {

double transmission_tau_r(std::span<const Transmission> joints, std::string_view origin) {
  double tau = 0.0;
  for (const Transmission& j : joints) {
    try {
      tau = std::max(tau, recognizer::decay_time_constant(j.stiffness, j.damping, j.motor_inertia));
    } catch (const ConfigError& e) {
      throw ConfigError("joint '" + j.joint + "' of " + std::string(origin) + ": " + e.what());
    }
  }
  return tau;
}

bool set_second_threshold(recognizer::Params& prior, std::string_view mode,
                          const std::function<double()>& tau_r) {
  if (!mode.empty()) recognizer::set_param(prior, "c2_mode", mode);
  if (prior.c2_mode != recognizer::C2Mode::decay) return false;
  prior.tau_r = tau_r();
  prior.a_min = std::min(prior.a_min, prior.a);
  return true;
}

}  // namespace dteach::tuning
