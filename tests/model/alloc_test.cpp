// Workspace dynamics calls do not allocate: counted with a malloc family interposed in this test
// binary only. Replacing operator new alone would miss Eigen, whose dynamic matrices allocate
// with std::malloc directly; libstdc++'s operator new also ends in malloc, so this counts both.
// glibc-specific (__libc_* entry points), which is the platform dteach targets.
#include <gtest/gtest.h>

#include <atomic>
#include <cstddef>
#include <cstdlib>

#include "dteach/model/model.hpp"
#include "dteach/model/kdl_workspace.hpp"
#include "fixtures.hpp"

#include "../common/alloc_counter.hpp"

#if defined(DTEACH_COUNTS_ALLOCS)

namespace dteach::model {
namespace {

// Volatile sinks keep the compiler from eliding the probe allocations below.
int* volatile g_int_sink = nullptr;
double* volatile g_double_sink = nullptr;

using test::allocations;

// The counter must see both allocation paths, or the zero below would prove nothing.
TEST(AllocationCounter, SeesOperatorNewAndEigen) {
  const long before = allocations();
  g_int_sink = new int(3);
  const long after_new = allocations();
  Eigen::VectorXd v(100);
  g_double_sink = v.data();
  const long after_eigen = allocations();
  delete g_int_sink;
  EXPECT_GT(after_new, before);
  EXPECT_GT(after_eigen, after_new);
}

TEST(Workspace, DynamicsCallsDoNotAllocate) {
  const RobotModel model = RobotModel::panda();
  Workspace ws(model);
  std::mt19937_64 rng(7);
  const JointVector q = testing::random_q(model.calibration(), rng);
  const JointVector dq = testing::random_vector(7, 2.0, rng);
  const JointVector ddq = testing::random_vector(7, 5.0, rng);
  const Eigen::Vector3d point(0.01, 0.02, 0.1);
  JointVector g, c, h, tau;
  Eigen::MatrixXd m, j;
  Eigen::Vector3d p;
  auto all = [&] {
    ws.gravity(q, g);
    ws.mass_matrix(q, m);
    ws.coriolis(q, dq, c);
    ws.bias(q, dq, h);
    ws.inverse_dynamics(q, dq, ddq, tau);
    p = ws.position(q, 6, point);
    ws.jacobian(q, 6, point, j);
    ws.jacobian(q, 2, point, j);
  };
  all();  // first call sizes the outputs
  const long before = allocations();
  for (int k = 0; k < 100; ++k) all();
  const long during = allocations() - before;
  EXPECT_EQ(during, 0) << "allocations in 100 rounds of dynamics calls";
  EXPECT_EQ(g.size(), 7);
  EXPECT_EQ(j.cols(), 7);
}

}  // namespace
}  // namespace dteach::model
#endif
