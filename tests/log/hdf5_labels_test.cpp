// HDF5 format v1, dataset 'labels': labels outside the log, inverted, of an unknown kind, on a
// joint the log does not have, or without a joint member are refused with a located error.
#include <gtest/gtest.h>

#include <string>

#include "hdf5_fixture.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach;
using namespace dteach::log;
using namespace hdf5_fixture;

TEST_F(Hdf5BadLogTest, LabelOutsideTheTimeRange) {
  mutate([&](hid_t g) { raw_labels(g, {{0, 12.01, 12.02, 1}, {0, 50.0, 51.0, 0}}); });
  expect_has(open_error(),
             {path_.string(), "log 'run'", "labels", "label 2", "outside the log's time range"});
}

TEST_F(Hdf5BadLogTest, LabelEndBeforeStart) {
  mutate([&](hid_t g) { raw_labels(g, {{1, 12.05, 12.02, 1}}); });
  expect_has(open_error(), {path_.string(), "log 'run'", "label 1", "t_end < t_start"});
}

TEST_F(Hdf5BadLogTest, UnknownLabelKindCode) {
  mutate([&](hid_t g) { raw_labels(g, {{42, 12.01, 12.02, 1}}); });
  expect_has(open_error(), {path_.string(), "log 'run'", "label 1", "unknown label kind code 42"});
}

TEST_F(Hdf5BadLogTest, LabelJointBeyondDof) {
  mutate([&](hid_t g) { raw_labels(g, {{0, 12.01, 12.02, 5}}); });
  expect_has(open_error(), {path_.string(), "label 1", "joint 5", "1..4"});
}

TEST_F(Hdf5BadLogTest, LabelsWithoutAJointMember) {
  mutate([&](hid_t g) { raw_labels(g, {{0, 12.01, 12.02, 1}}, true); });
  expect_has(open_error(), {path_.string(), "log 'run'", "dataset 'labels'", "no member 'joint'"});
}

}  // namespace
