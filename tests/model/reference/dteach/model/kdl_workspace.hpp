#pragma once
/// The KDL reference dynamics for tests and benchmarks (tests/model/reference): model::Workspace.
/// Until the last production callers move to model::RecursiveDynamics the class is still
/// declared in dteach/model/model.hpp; tests and benchmarks include this header for it.
#include "dteach/model/model.hpp"
