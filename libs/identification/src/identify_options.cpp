// The identification options' constraints (identify.hpp).
#include "dteach/core/validate.hpp"
#include "dteach/identification/identify.hpp"
#include "validate_unit.hpp"

namespace dteach::identification {

void IdentifyOptions::validate() const {
  const Validator v("identify option");
  if (!inertial && !friction && !elasticity) {
    v.fail("inertial, friction, elasticity", "all off, so there is nothing to identify");
  }
  filter.validate();
  detail::check(v, "label_margin_s", label_margin_s, at_least(0.0), unbounded(), "[s]");
  detail::check(v, "prior_weight", prior_weight, at_least(0.0), unbounded(), "[-]");
  detail::check(v, "loss_scale", loss_scale, above(0.0), unbounded(), "[Nm]");
  v.in_range("max_iterations", max_iterations, at_least(1.0), unbounded());
  detail::check(v, "min_range_rad", min_range_rad, above(0.0), unbounded(), "[rad]");
  v.in_range("threads", threads, at_least(1.0), unbounded());
  detail::check(v, "recognizer_a", recognizer_a, unbounded(), below(1.0),
                "(<= 0: Table 2's 0.99)");
}

}  // namespace dteach::identification
