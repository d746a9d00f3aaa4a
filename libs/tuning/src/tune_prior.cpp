// The second-threshold rule of a tuning prior (tune_prior.hpp).
#include "dteach/tuning/tune_prior.hpp"

#include <algorithm>
#include <string>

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

void set_second_thresholds(std::span<recognizer::Params* const> priors,
                           const SecondThresholdOptions& o, const SecondThresholdNames& names,
                           const std::function<double()>& transmission_tau_r) {
  const std::string tau = std::string(names.tau_r);
  const std::string transmission = std::string(names.transmission);
  if (o.tau_r && o.transmission) {
    throw ConfigError("tune " + tau + " and " + transmission + ": give one (" + transmission +
                      " only computes tau_r, which " + tau + " gives)");
  }
  for (recognizer::Params* prior : priors) {
    const bool decay = set_second_threshold(
        *prior, o.mode, [&] { return o.tau_r ? *o.tau_r : transmission_tau_r(); });
    if (!decay && (o.tau_r || o.transmission)) {
      throw ConfigError("tune " + tau + " / " + transmission + ": only with " +
                        std::string(names.decay) + " (or a decay prior)");
    }
  }
}

}  // namespace dteach::tuning
