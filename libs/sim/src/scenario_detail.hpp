#pragma once
// Private to libs/sim: what the scenario files share (scenario_load.cpp: YAML and the files it
// names; scenario_validate.cpp: Scenario::validate; scenario_run.cpp: Simulate and the reports).
#include <array>
#include <cstdio>
#include <string>

#include "dteach/core/number.hpp"
#include "dteach/sim/scenario.hpp"
#include "text.hpp"

namespace dteach::sim::detail {

/// A Draw as the YAML writes it: `0.2` or `[0.1, 0.3]`.
inline std::string show_draw(const Draw& d) {
  return d.lo == d.hi ? num(d.lo) : "[" + num(d.lo) + ", " + num(d.hi) + "]";
}

}  // namespace dteach::sim::detail
