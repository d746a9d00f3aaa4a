// HDF5 format v1, write side: reproducible bytes, appends in uneven pieces, the file layout of
// docs/formats.md, atomic commit, refusal of misuse and bad options.
#include <gtest/gtest.h>

#include <array>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <functional>
#include <iterator>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "hdf5_fixture.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach;
using namespace dteach::log;
using namespace hdf5_fixture;

TEST_F(Hdf5Test, SameLogsGiveAByteIdenticalFile) {
  // Reproducible datasets: no object timestamps or other run-dependent bytes in the file.
  Spec s;
  s.labels = true;
  s.state = true;
  const JointLog log = make_log("run1", s);
  write_one(file("a.h5"), log);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));  // HDF5 times have 1 s resolution
  write_one(file("b.h5"), log);
  auto slurp = [](const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  };
  const std::string a = slurp(file("a.h5"));
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == slurp(file("b.h5")));
}

TEST_F(Hdf5Test, WriterAppendsInUnevenPiecesAcrossChunks) {
  Spec s;
  s.n = 90;
  s.state = true;
  const JointLog log = make_log("pieces", s);
  const fs::path f = file("pieces.h5");
  {
    Hdf5Writer w(f, {.chunk_rows = 16, .deflate_level = 1, .shuffle = true});
    w.begin_log(log.meta, log.layout);
    Index pos = 0;
    for (const Index len : {Index{1}, Index{2}, Index{17}, Index{0}, Index{30}, Index{40}}) {
      SampleBlock b;
      b.resize(log.layout, len);
      b.t = log.samples.t.segment(pos, len);
      for (Channel c : kAllChannels) {
        if (log.layout.has_channel(c)) b[c] = log.samples[c].middleRows(pos, len);
      }
      b.state = log.samples.state.segment(pos, len);
      w.append(b);
      pos += len;
    }
    ASSERT_EQ(pos, s.n);
    w.end_log(log.labels);
    w.commit();
  }
  expect_same_log(log, read_log(ref_of(f, "pieces")));
  expect_same_log(log, read_streaming(ref_of(f, "pieces"), 13));
}

// ------------------------------------------------------------------ writer

TEST_F(Hdf5Test, WrittenFileFollowsFormatV1) {
  Spec s;
  s.n = 50;
  s.dof = 2;
  s.state = true;
  s.labels = true;
  const JointLog log = make_log("fmt", s);
  const fs::path f = file("fmt.h5");
  write_one(f, log, {.chunk_rows = 8, .deflate_level = 3, .shuffle = true});

  H fid(H5Fopen(f.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  {
    H a(H5Aopen(fid, "dteach_format", H5P_DEFAULT), H5Aclose);
    H type(H5Aget_type(a), H5Tclose);
    ASSERT_EQ(H5Tget_class(type), H5T_STRING);
    char* p = nullptr;
    ASSERT_GE(H5Aread(a, type, &p), 0);
    EXPECT_STREQ(p, "dteach-log");
    H5free_memory(p);
    H v(H5Aopen(fid, "schema_version", H5P_DEFAULT), H5Aclose);
    std::int32_t version = 0;
    ASSERT_GE(H5Aread(v, H5T_NATIVE_INT32, &version), 0);
    EXPECT_EQ(version, 1);
  }
  H g(H5Gopen2(fid, "fmt", H5P_DEFAULT), H5Gclose);
  for (const char* name :
       {"robot", "dof", "nominal_rate_hz", "source", "schema_version", "operator"}) {
    EXPECT_GT(H5Aexists(g, name), 0) << name;
  }
  H q(H5Dopen2(g, "q", H5P_DEFAULT), H5Dclose);
  H qtype(H5Dget_type(q), H5Tclose);
  EXPECT_GT(H5Tequal(qtype, H5T_IEEE_F64LE), 0);
  H qspace(H5Dget_space(q), H5Sclose);
  std::array<hsize_t, 2> dims{}, maxdims{};
  ASSERT_EQ(H5Sget_simple_extent_dims(qspace, dims.data(), maxdims.data()), 2);
  EXPECT_EQ(dims[0], 50u);
  EXPECT_EQ(dims[1], 2u);
  EXPECT_EQ(maxdims[0], H5S_UNLIMITED);
  H dcpl(H5Dget_create_plist(q), H5Pclose);
  std::array<hsize_t, 2> chunk{};
  ASSERT_EQ(H5Pget_chunk(dcpl, 2, chunk.data()), 2);
  EXPECT_EQ(chunk[0], 8u);
  EXPECT_EQ(chunk[1], 2u);
  EXPECT_EQ(H5Pget_nfilters(dcpl), 2);
  H state(H5Dopen2(g, "state", H5P_DEFAULT), H5Dclose);
  H stype(H5Dget_type(state), H5Tclose);
  EXPECT_GT(H5Tequal(stype, H5T_STD_I32LE), 0);
  H labels(H5Dopen2(g, "labels", H5P_DEFAULT), H5Dclose);
  H ltype(H5Dget_type(labels), H5Tclose);
  ASSERT_EQ(H5Tget_class(ltype), H5T_COMPOUND);
  EXPECT_EQ(H5Tget_nmembers(ltype), 4);
  for (const char* m : {"kind", "t_start", "t_end", "joint"})
    EXPECT_GE(H5Tget_member_index(ltype, m), 0) << m;
}

TEST_F(Hdf5Test, NothingAppearsWhenAnExceptionHappensBeforeCommit) {
  const fs::path f = file("out.h5");
  const JointLog log = make_log("run", Spec{});
  try {
    Hdf5Writer w(f);
    w.begin_log(log.meta, log.layout);
    w.append(log.samples);
    EXPECT_EQ(dir_entries().size(), 1u) << "the temporary file exists while writing";
    EXPECT_FALSE(fs::exists(f));
    throw std::runtime_error("caller failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_FALSE(fs::exists(f));
  EXPECT_TRUE(dir_entries().empty()) << "temporary file left behind";

  // A writer error mid-log, then destruction: still nothing, and an existing target survives.
  std::ofstream(f) << "previous contents";
  {
    Hdf5Writer w(f);
    w.begin_log(log.meta, log.layout);
    SampleBlock wrong;
    Layout other = log.layout;
    other.dof = 3;
    wrong.resize(other, 4);
    EXPECT_THROW(w.append(wrong), Error);
  }
  ASSERT_EQ(dir_entries().size(), 1u);
  std::ifstream in(f);
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "previous contents");
}

TEST_F(Hdf5Test, CommitReplacesAnExistingTarget) {
  const fs::path f = file("out.h5");
  std::ofstream(f) << "old";
  const JointLog log = make_log("run", Spec{});
  write_one(f, log);
  expect_same_log(log, read_log(ref_of(f, "run")));
  EXPECT_EQ(dir_entries().size(), 1u);
}

TEST_F(Hdf5Test, WriterRefusesMisuse) {
  const JointLog log = make_log("run", Spec{});
  auto error_of = [](const std::function<void()>& f) -> std::string {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected dteach::Error";
    return {};
  };
  {
    Hdf5Writer w(file("dup.h5"));
    w.begin_log(log.meta, log.layout);
    w.append(log.samples);
    w.end_log(log.labels);
    expect_has(error_of([&] { w.begin_log(log.meta, log.layout); }),
               {"log 'run'", "already written"});
    // The refused duplicate leaves the writer usable.
    Metadata other = log.meta;
    other.name = "run2";
    w.begin_log(other, log.layout);
    expect_has(error_of([&] { w.begin_log(log.meta, log.layout); }), {"while log 'run2' is open"});
    expect_has(error_of([&] { w.commit(); }), {"commit() while log 'run2' is open"});
    w.append(log.samples);
    w.end_log({});
    w.commit();
    expect_has(error_of([&] { w.commit(); }), {"already committed"});
  }
  {
    Hdf5Writer w(file("misuse.h5"));
    expect_has(error_of([&] { w.append(log.samples); }), {"append() without begin_log()"});
    expect_has(error_of([&] { w.end_log({}); }), {"end_log() without begin_log()"});
    expect_has(error_of([&] { w.commit(); }), {"no log written"});
    Metadata bad = log.meta;
    bad.name = "a/b";
    expect_has(error_of([&] { w.begin_log(bad, log.layout); }), {"not a valid HDF5 group name"});
    bad.name = "x";
    bad.extra["dof"] = "7";
    expect_has(error_of([&] { w.begin_log(bad, log.layout); }), {"extra metadata key 'dof'"});
    bad.extra.clear();
    bad.robot = std::string("pan\0da", 6);
    expect_has(error_of([&] { w.begin_log(bad, log.layout); }), {"'robot'", "NUL"});
    Layout no_torque = log.layout;
    no_torque.set_channel(Channel::tau_J, false);
    no_torque.set_channel(Channel::tau_ext, false);
    expect_has(error_of([&] { w.begin_log(log.meta, no_torque); }), {"tau_J and tau_ext"});

    w.begin_log(log.meta, log.layout);
    expect_has(error_of([&] { w.end_log({}); }), {"no samples"});
    SampleBlock extra = log.samples;
    extra[Channel::tau_ext_true] = log.samples[Channel::q];
    expect_has(error_of([&] { w.append(extra); }), {"tau_ext_true", "layout has no tau_ext_true"});
    SampleBlock narrow = log.samples;
    narrow[Channel::dq] = log.samples[Channel::dq].leftCols(3);
    expect_has(error_of([&] { w.append(narrow); }), {"dq is 100x3, expected 100x7"});
    w.append(log.samples);
    // Labels outside the written range are refused, and a corrected call goes through.
    const std::vector<Label> late = {{LabelKind::push, 100.0, 101.0, 0}};
    expect_has(input_error([&] { w.end_log(late); }), {"label 1", "outside the log's time range"});
    w.end_log(log.labels);
    w.commit();
  }
  {
    Hdf5Writer w(file("order.h5"));
    w.begin_log(log.meta, log.layout);
    SampleBlock back = log.samples;
    back.t[10] = back.t[9];
    expect_has(input_error([&] { w.append(back); }),
               {"log 'run'", "row 10", "strictly increasing"});
    expect_has(error_of([&] { w.end_log({}); }), {"unusable after an earlier error"});
  }
  EXPECT_FALSE(fs::exists(file("order.h5")));
}

TEST_F(Hdf5Test, WriteOptionsValidateNamesTheField) {
  auto config_error = [](const Hdf5WriteOptions& o) -> std::string {
    try {
      o.validate();
    } catch (const ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << "expected ConfigError";
    return {};
  };
  expect_has(config_error({.chunk_rows = 0}), {"chunk_rows", "0", "1.."});
  expect_has(config_error({.chunk_rows = Index{1} << 30}), {"chunk_rows", "1073741824"});
  expect_has(config_error({.deflate_level = 10}), {"deflate_level", "10", "0..9"});
  expect_has(config_error({.deflate_level = -1}), {"deflate_level", "-1"});
  EXPECT_NO_THROW(Hdf5WriteOptions{}.validate());
  EXPECT_THROW(Hdf5Writer(file("x.h5"), {.deflate_level = 12}), ConfigError);
  EXPECT_TRUE(dir_entries().empty());
}

TEST_F(Hdf5Test, UncreatableTargetIsAnIoError) {
  const fs::path f = file("no/such/dir/out.h5");
  try {
    Hdf5Writer w(f);
    ADD_FAILURE() << "expected IoError";
  } catch (const IoError& e) {
    expect_has(e.what(), {f.string(), "cannot create"});
  }
}

}  // namespace
