#include "dteach/core/error.hpp"

#include <gtest/gtest.h>

namespace dteach {
namespace {

TEST(Where, FormatsOnlyTheKnownParts) {
  Where w;
  EXPECT_EQ(w.str(), "");
  w.file = "a.csv";
  EXPECT_EQ(w.str(), "file 'a.csv'");
  w.log = "run1";
  w.row = 12;
  w.column = "dq3";
  EXPECT_EQ(w.str(), "file 'a.csv', log 'run1', row 12, column 'dq3'");
  Where only_row;
  only_row.row = 0;  // row 0 is a valid HDF5 sample index and must be reported
  EXPECT_EQ(only_row.str(), "row 0");
}

TEST(ContextMessage, PrefixesWhereOrPassesThrough) {
  Where w;
  EXPECT_EQ(context_message(w, "bad"), "bad");
  w.file = "x.h5";
  EXPECT_EQ(context_message(w, "bad"), "file 'x.h5': bad");
}

TEST(ErrorHierarchy, AllDeriveFromError) {
  EXPECT_THROW(throw InputError("i"), Error);
  EXPECT_THROW(throw ConfigError("c"), Error);
  EXPECT_THROW(throw IoError("o"), Error);
  try {
    throw InputError("file 'f': row 3: expected a number");
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "file 'f': row 3: expected a number");
  }
}

}  // namespace
}  // namespace dteach
