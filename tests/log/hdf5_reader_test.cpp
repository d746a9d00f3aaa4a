// HDF5 format v1, read side: round trips, streaming at every block/chunk alignment, refusal of
// bad files and bad logs, corrupt chunks, and a file written the way an outside (h5py) writer
// would.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "hdf5_fixture.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach;
using namespace dteach::log;
using namespace hdf5_fixture;

// ------------------------------------------------------------------ round trips

TEST_F(Hdf5Test, WholeLogRoundTripIsBitExactWithEveryPart) {
  Spec s;
  s.tau_ext_true = true;
  s.state = true;
  s.labels = true;
  const JointLog log = make_log("run1", s);
  const fs::path f = file("all.h5");
  write_one(f, log);

  const std::vector<fs::path> paths = {f};
  const auto refs = list_logs(paths);
  ASSERT_EQ(refs.size(), 1u);
  EXPECT_EQ(refs[0].log, "run1");
  EXPECT_EQ(refs[0].format, Format::hdf5);
  const JointLog back = read_log(refs[0]);
  expect_same_log(log, back);
  EXPECT_EQ(back.meta.extra.at("site"), "lab 3, room: 2");
  EXPECT_EQ(back.meta.extra.at("empty"), "");
  EXPECT_TRUE(std::signbit(back.q()(0, 0))) << "-0.0 must survive";
  EXPECT_EQ(back.dq()(1, 1), std::numeric_limits<double>::denorm_min());

  auto reader = open_log(refs[0]);
  EXPECT_EQ(reader->header().samples, s.n);
  EXPECT_EQ(reader->header().t_first, log.t()[0]);
  EXPECT_EQ(reader->header().t_last, log.t()[s.n - 1]);
  EXPECT_EQ(reader->non_finite_count(), 0);
}

TEST_F(Hdf5Test, OptionalChannelsAbsentStayAbsent) {
  Spec s;
  s.dof = 3;
  s.tau_ext = false;  // tau_J only, no state, no labels, no tau_ext_true
  JointLog log = make_log("minimal", s);
  log.meta.extra.clear();
  log.meta.robot.clear();
  log.meta.source.clear();
  const fs::path f = file("minimal.h5");
  write_one(f, log, {.chunk_rows = 16, .deflate_level = 0, .shuffle = false});
  const JointLog back = read_log(ref_of(f, "minimal"));
  expect_same_log(log, back);
  EXPECT_FALSE(back.layout.has_channel(Channel::tau_ext));
  EXPECT_FALSE(back.layout.has_channel(Channel::tau_ext_true));
  EXPECT_FALSE(back.layout.has_state);
  EXPECT_EQ(back.tau_ext().rows(), 0);
  EXPECT_EQ(back.samples.state.size(), 0);
  EXPECT_TRUE(back.labels.empty());
  EXPECT_TRUE(back.meta.extra.empty());
}

TEST_F(Hdf5Test, SeveralLogsPerFileListedInNameOrder) {
  std::vector<JointLog> logs;
  Spec s;
  for (const char* name : {"zeta", "alpha", "mid"}) {
    s.seed += 1;
    s.n += 10;
    logs.push_back(make_log(name, s));
  }
  const fs::path b = file("b.h5");
  write_hdf5(b, logs);
  const fs::path a = file("a.hdf5");
  write_one(a, make_log("only", Spec{}));

  const std::vector<fs::path> paths = {dir_};
  const auto refs = list_logs(paths);
  ASSERT_EQ(refs.size(), 4u);
  EXPECT_EQ(refs[0].file, a);
  EXPECT_EQ(refs[0].log, "only");
  const std::vector<std::string> expected = {"alpha", "mid", "zeta"};
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(refs[i + 1].file, b);
    EXPECT_EQ(refs[i + 1].log, expected[i]);
  }
  // Each group holds its own log, not a neighbour's.
  for (const JointLog& log : logs) expect_same_log(log, read_log(ref_of(b, log.meta.name)));
}

TEST_F(Hdf5Test, EveryTopLevelGroupIsListedAndAnIncompleteOneFailsOnOpen) {
  const fs::path f = file("g.h5");
  write_one(f, make_log("real", Spec{}));
  {
    H fid(H5Fopen(f.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    H g(H5Gcreate2(fid, "aaa_notes", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    raw_doubles(fid, "top_level_dataset", {3}, {1, 2, 3});  // not a group: not a log
  }
  const std::vector<fs::path> paths = {f};
  const auto refs = list_logs(paths);
  ASSERT_EQ(refs.size(), 2u);
  EXPECT_EQ(refs[0].log, "aaa_notes");
  EXPECT_EQ(refs[1].log, "real");
  expect_has(input_error([&] { (void)open_log(refs[0]); }),
             {f.string(), "aaa_notes", "dataset 't' is missing"});
  expect_has(input_error([&] { (void)open_log(ref_of(f, "nope")); }),
             {f.string(), "log 'nope'", "aaa_notes, real"});
}

TEST_F(Hdf5Test, FileWithoutLogGroupsIsRefused) {
  const fs::path f = file("nolog.h5");
  {
    H fid(H5Fcreate(f.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    raw_int_attr(fid, "schema_version", 1);
  }
  const std::vector<fs::path> paths = {f};
  expect_has(input_error([&] { (void)list_logs(paths); }), {f.string(), "no log groups"});
}

// ------------------------------------------------------------------ streaming

TEST_F(Hdf5Test, StreamingGivesTheWholeLogAtEveryBlockAndChunkAlignment) {
  Spec s;
  s.n = 100;
  s.dof = 3;
  s.state = true;
  s.tau_ext_true = true;
  const JointLog log = make_log("s", s);
  for (const Index chunk : {Index{1}, Index{7}, Index{16}, Index{100}, Index{128}}) {
    const fs::path f = file("chunk" + std::to_string(chunk) + ".h5");
    write_one(f, log,
              {.chunk_rows = chunk, .deflate_level = chunk % 2 == 0 ? 4 : 0, .shuffle = true});
    for (const Index block : {Index{1}, Index{7}, std::max<Index>(chunk - 1, 1), chunk, chunk + 1,
                              s.n, s.n + 5, Index{64}}) {
      SCOPED_TRACE("chunk_rows " + std::to_string(chunk) + ", block " + std::to_string(block));
      expect_same_log(log, read_streaming(ref_of(f, "s"), block));
    }
  }
}

// Many joints, every channel and blocks spanning several chunks: row numbers and NaN counts
// must refer to the whole log, not to the block or chunk.
TEST_F(Hdf5Test, LargeBlocksKeepRowNumbersAndCounts) {
  Spec s;
  s.n = 5000;
  s.dof = 16;
  s.tau_ext_true = true;
  s.state = true;
  s.labels = true;
  JointLog log = make_log("big", s);
  for (const Index row : {Index{10}, Index{1999}, Index{4321}}) {
    log.samples[Channel::tau_J](row, 15) = std::numeric_limits<double>::infinity();
  }
  const fs::path f = file("big.h5");
  write_one(f, log, {.chunk_rows = 1000, .deflate_level = 1, .shuffle = true});
  for (const Index block : {Index{777}, Index{2048}, s.n, s.n + 5}) {
    SCOPED_TRACE("block " + std::to_string(block));
    expect_same_log(log, read_streaming(ref_of(f, "big"), block, {.allow_nan = true}));
    auto r = open_log(ref_of(f, "big"), {.allow_nan = true});
    SampleBlock b;
    while (r->next(b, block)) {
    }
    EXPECT_EQ(r->non_finite_count(), 3);
  }
  expect_has(input_error([&] { (void)read_log(ref_of(f, "big")); }),
             {"row 10", "column 'tau_J16'"});
  const double t2499 = log.t()[2499];
  with_group(f, "big", [&](hid_t g) { raw_set_t(g, 2500, t2499); });
  expect_has(input_error([&] { (void)read_log(ref_of(f, "big"), {.allow_nan = true}); }),
             {f.string(), "log 'big'", "row 2500", "column 't'"});
}

// A pass-through HDF5 filter that counts how often a chunk is decoded.
std::atomic<int> g_decodes{0};
size_t counting_filter(unsigned flags, size_t, const unsigned[], size_t nbytes, size_t*, void**) {
  if ((flags & H5Z_FLAG_REVERSE) != 0) ++g_decodes;
  return nbytes;
}

// Chunks larger than HDF5's default 1 MiB chunk cache must still be decoded once each when read
// in small blocks; with the default cache every block decoded its chunk again.
TEST_F(Hdf5Test, LargeChunksAreDecodedOncePerChunk) {
  constexpr H5Z_filter_t kFilterId = 300;  // 256..511 are reserved for testing
  const H5Z_class2_t filter = {H5Z_CLASS_T_VERS,      kFilterId, 1,       1,
                               "dteach test counter", nullptr,   nullptr, counting_filter};
  ASSERT_GE(H5Zregister(&filter), 0);
  constexpr hsize_t kRows = 70000;
  constexpr hsize_t kChunkRows = 65536;  // 65536 x 7 doubles = 3.7 MB per chunk
  const fs::path f = file("bigchunk.h5");
  {
    std::vector<double> t(kRows), m(kRows * 7);
    for (hsize_t i = 0; i < kRows; ++i) t[i] = static_cast<double>(i);
    for (size_t i = 0; i < m.size(); ++i) m[i] = static_cast<double>(i % 1000) * 0.5;
    H fid(H5Fcreate(f.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    H g(H5Gcreate2(fid, "run", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    raw_doubles(g, "t", {kRows}, t);
    raw_doubles(g, "dq", {kRows, 7}, m);
    raw_doubles(g, "tau_ext", {kRows, 7}, m);
    const std::array<hsize_t, 2> dims = {kRows, 7};
    const std::array<hsize_t, 2> chunk = {kChunkRows, 7};
    H space(H5Screate_simple(2, dims.data(), nullptr), H5Sclose);
    H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    ASSERT_GE(H5Pset_chunk(dcpl, 2, chunk.data()), 0);
    ASSERT_GE(H5Pset_filter(dcpl, kFilterId, H5Z_FLAG_MANDATORY, 0, nullptr), 0);
    H ds(H5Dcreate2(g, "q", H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
    ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, m.data()), 0);
  }
  g_decodes = 0;
  auto r = open_log(ref_of(f, "run"));
  SampleBlock b;
  Index rows = 0;
  double sum = 0.0;
  while (r->next(b, 1000)) {
    rows += b.rows();
    sum += b[Channel::q].sum();
  }
  EXPECT_EQ(rows, static_cast<Index>(kRows));
  double expected = 0.0;
  for (size_t i = 0; i < kRows * 7; ++i) expected += static_cast<double>(i % 1000) * 0.5;
  EXPECT_EQ(sum, expected);
  EXPECT_LE(g_decodes.load(), 3) << "2 chunks; 70 blocks must not decode them 70 times";
  EXPECT_GE(g_decodes.load(), 2);
  H5Zunregister(kFilterId);
}

TEST_F(Hdf5Test, NextRejectsANonPositiveBlockSize) {
  const fs::path f = file("z.h5");
  write_one(f, make_log("z", Spec{}));
  auto r = open_log(ref_of(f, "z"));
  SampleBlock b;
  EXPECT_THROW(r->next(b, 0), ConfigError);
  EXPECT_TRUE(r->next(b, 10)) << "the refused call must not consume samples";
  EXPECT_EQ(b.first, 0);
}

// ------------------------------------------------------------------ bad files

TEST_F(Hdf5Test, NonHdf5TextFileIsRefused) {
  const fs::path f = file("text.h5");
  std::ofstream(f) << "t,q1,dq1,tau_ext1\n0,1,2,3\n";
  const std::vector<fs::path> paths = {f};
  expect_has(input_error([&] { (void)list_logs(paths); }),
             {"file '" + f.string() + "'", "not an HDF5 file or truncated"});
  expect_has(input_error([&] { (void)open_log(ref_of(f, "run")); }),
             {f.string(), "log 'run'", "not an HDF5 file or truncated"});
}

TEST_F(Hdf5Test, TruncatedHdf5FileIsRefused) {
  const fs::path f = file("trunc.h5");
  Spec s;
  s.n = 2000;
  write_one(f, make_log("run", s), {.chunk_rows = 256, .deflate_level = 0, .shuffle = false});
  fs::resize_file(f, fs::file_size(f) / 2);
  const std::vector<fs::path> paths = {f};
  expect_has(input_error([&] { (void)list_logs(paths); }),
             {f.string(), "not an HDF5 file or truncated ("});
  expect_has(input_error([&] { (void)read_log(ref_of(f, "run")); }),
             {f.string(), "log 'run'", "truncated"});
}

TEST_F(Hdf5Test, EmptyFileIsRefused) {
  const fs::path f = file("empty.h5");
  std::ofstream(f).flush();
  ASSERT_EQ(fs::file_size(f), 0u);
  expect_has(input_error([&] { (void)open_log(ref_of(f, "run")); }),
             {f.string(), "log 'run'", "not an HDF5 file or truncated"});
}

TEST_F(Hdf5BadLogTest, MissingQ) {
  mutate([](hid_t g) { raw_delete(g, "q"); });
  expect_has(open_error(), {path_.string(), "log 'run'", "dataset 'q' is missing"});
}

TEST_F(Hdf5BadLogTest, MissingBothTorques) {
  mutate([](hid_t g) {
    raw_delete(g, "tau_J");
    raw_delete(g, "tau_ext");
  });
  expect_has(open_error(), {path_.string(), "log 'run'", "tau_J", "tau_ext"});
}

TEST_F(Hdf5BadLogTest, QAndDqWithDifferentDof) {
  mutate([&](hid_t g) {
    raw_delete(g, "dq");
    raw_doubles(g, "dq", {100, 3}, zeros(300));
  });
  expect_has(open_error(),
             {path_.string(), "log 'run'", "dataset 'dq'", "(100, 3)", "expected (100, 4)"});
}

TEST_F(Hdf5BadLogTest, TLengthMismatch) {
  mutate([&](hid_t g) {
    raw_delete(g, "t");
    std::vector<double> t(101);
    for (size_t i = 0; i < t.size(); ++i) t[i] = static_cast<double>(i);
    raw_doubles(g, "t", {101}, t);
  });
  expect_has(open_error(), {path_.string(), "log 'run'", "dataset 'q'", "(100, 4)", "101"});
}

TEST_F(Hdf5BadLogTest, TWithTwoDimensions) {
  mutate([&](hid_t g) {
    raw_delete(g, "t");
    raw_doubles(g, "t", {100, 1}, zeros(100));
  });
  expect_has(open_error(),
             {path_.string(), "log 'run'", "dataset 't'", "(100, 1)", "expected (N)"});
}

TEST_F(Hdf5BadLogTest, IntegerQIsRefused) {
  mutate([&](hid_t g) {
    raw_delete(g, "q");
    raw_doubles(g, "q", {100, 4}, zeros(400), H5T_STD_I32LE);
  });
  expect_has(open_error(), {path_.string(), "dataset 'q'", "integer", "expected floating point"});
}

TEST_F(Hdf5BadLogTest, NonIncreasingTimestampAcrossABlockBoundary) {
  mutate([&](hid_t g) { raw_set_t(g, 32, 11.0); });  // t[31] is about 12.03
  auto r = open_log(ref_of(path_, "run"));
  SampleBlock b;
  ASSERT_TRUE(r->next(b, 32)) << "rows 0..31 are fine";
  const std::string msg = input_error([&] { r->next(b, 32); });
  expect_has(msg, {path_.string(), "log 'run'", "row 32", "column 't'", "strictly increasing"});
  EXPECT_THROW(r->next(b, 32), InputError) << "a failed reader must not resume";
}

TEST_F(Hdf5BadLogTest, DuplicateTimestampAcrossABlockBoundary) {
  const double t39 = make_log("run", spec_).t()[39];
  mutate([&](hid_t g) { raw_set_t(g, 40, t39); });
  auto r = open_log(ref_of(path_, "run"));
  SampleBlock b;
  ASSERT_TRUE(r->next(b, 40));
  expect_has(input_error([&] { r->next(b, 40); }),
             {path_.string(), "log 'run'", "row 40", "column 't'", "not after the previous one"});
  // The whole-log path finds it too.
  expect_has(open_error(), {"row 40", "column 't'"});
}

TEST_F(Hdf5BadLogTest, NonFiniteLastTimestampIsRefusedAtOpen) {
  mutate([&](hid_t g) { raw_set_t(g, 99, std::numeric_limits<double>::infinity()); });
  expect_has(input_error([&] { (void)open_log(ref_of(path_, "run")); }),
             {path_.string(), "log 'run'", "row 99", "column 't'", "not finite"});
}

TEST_F(Hdf5BadLogTest, UnknownStateCode) {
  mutate([&](hid_t g) {
    std::vector<std::int64_t> state(100, 2);
    state[3] = 42;
    raw_ints(g, "state", state, H5T_STD_I8LE);
  });
  expect_has(open_error(), {path_.string(), "log 'run'", "row 3", "column 'state'", "42"});
}

TEST_F(Hdf5BadLogTest, SchemaVersion2) {
  mutate([&](hid_t g) { raw_int_attr(g, "schema_version", 2); });
  expect_has(open_error(),
             {path_.string(), "log 'run'", "schema_version' is 2", "supports schema version 1"});
}

TEST_F(Hdf5BadLogTest, RootSchemaVersion2) {
  {
    H fid(H5Fopen(path_.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
    raw_int_attr(fid, "schema_version", 2);
  }
  expect_has(open_error(), {path_.string(), "root group attribute 'schema_version' is 2",
                            "supports schema version 1"});
}

TEST_F(Hdf5BadLogTest, DofAttributeContradictingQ) {
  mutate([&](hid_t g) { raw_int_attr(g, "dof", 6); });
  expect_has(open_error(), {path_.string(), "log 'run'", "dof 6", "4 joints"});
}

TEST_F(Hdf5BadLogTest, RobotAttributeOfTheWrongType) {
  mutate([&](hid_t g) {
    ASSERT_GE(H5Adelete(g, "robot"), 0);
    raw_int_attr(g, "robot", 3);
  });
  expect_has(open_error(), {path_.string(), "log 'run'", "attribute 'robot'", "expected a string"});
}

TEST_F(Hdf5Test, CorruptChunkIsAnInputErrorNamingDatasetAndRows) {
  Spec s;
  s.n = 2000;
  s.dof = 2;
  const fs::path f = file("corrupt.h5");
  write_one(f, make_log("run", s), {.chunk_rows = 256, .deflate_level = 4, .shuffle = true});
  haddr_t addr = 0;
  hsize_t size = 0;
  {
    H fid(H5Fopen(f.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
    H ds(H5Dopen2(fid, "run/q", H5P_DEFAULT), H5Dclose);
    H space(H5Dget_space(ds), H5Sclose);
    std::array<hsize_t, 2> offset{};
    unsigned mask = 0;
    ASSERT_GE(H5Dget_chunk_info(ds, space, 3, offset.data(), &mask, &addr, &size), 0);
    ASSERT_EQ(offset[0], 768u) << "chunk 3 holds rows 768..1023";
  }
  {
    std::fstream io(f, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(static_cast<std::streamoff>(addr));
    const std::string junk(static_cast<size_t>(size), 'x');
    io.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  auto r = open_log(ref_of(f, "run"));
  SampleBlock b;
  ASSERT_TRUE(r->next(b, 500));
  expect_has(input_error([&] { r->next(b, 500); }),
             {f.string(), "log 'run'", "dataset 'q'", "rows 500..999", "cannot read"});
}

TEST_F(Hdf5Test, NanInTauExtIsRefusedUnlessAllowedThenCounted) {
  Spec s;
  s.n = 20;
  s.dof = 4;
  JointLog log = make_log("nan", s);
  log.samples[Channel::tau_ext](5, 2) = std::numeric_limits<double>::quiet_NaN();
  const fs::path f = file("nan.h5");
  write_one(f, log);  // the writer stores NaN: readers decide
  expect_has(input_error([&] { (void)read_log(ref_of(f, "nan")); }),
             {f.string(), "log 'nan'", "row 5", "column 'tau_ext3'", "NaN"});

  auto r = open_log(ref_of(f, "nan"), {.allow_nan = true});
  SampleBlock b;
  ASSERT_TRUE(r->next(b, 100));
  EXPECT_TRUE(std::isnan(b[Channel::tau_ext](5, 2)));
  EXPECT_EQ(r->non_finite_count(), 1);
  EXPECT_FALSE(r->next(b, 100));
}

// ------------------------------------------------------------------ outside writers

/// Writes a log the way h5py code following docs/formats.md would: no root attributes, no dof
/// or schema_version attribute, variable-length and fixed-length string attributes, float32
/// and big-endian q/tau_ext, int64 state, contiguous datasets, labels with members in another
/// order and other widths plus an extra member, and unknown datasets and groups.
TEST_F(Hdf5Test, FileFromAnOutsideWriterIsReadCorrectly) {
  constexpr hsize_t kN = 50;
  constexpr hsize_t kDof = 3;
  const fs::path f = file("h5py_style.h5");
  std::vector<double> t(kN), q(kN * kDof), dq(kN * kDof), tau(kN * kDof);
  std::vector<std::int64_t> state(kN);
  for (hsize_t i = 0; i < kN; ++i) {
    t[i] = 0.5 + 0.001 * static_cast<double>(i);
    state[i] = static_cast<std::int64_t>(i % 9);
    for (hsize_t j = 0; j < kDof; ++j) {
      // Values exactly representable in float32, so the widening is checkable with ==.
      q[i * kDof + j] = static_cast<double>(i) * 0.25 - static_cast<double>(j);
      dq[i * kDof + j] = 1.0 / (1.0 + static_cast<double>(i + j));
      tau[i * kDof + j] = -0.125 * static_cast<double>(j + 1) + static_cast<double>(i);
    }
  }
  struct OutsideLabel {  // member order t_end, joint, kind, t_start, confidence
    float t_end;
    std::int64_t joint;
    std::int64_t kind;
    double t_start;
    float confidence;
  };
  const std::vector<OutsideLabel> labels = {{0.5f, 2, 0, 0.5, 0.9f}, {0.53125f, 0, 7, 0.52, 0.1f}};
  {
    H fid(H5Fcreate(f.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
    H g(H5Gcreate2(fid, "h5py_run", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
    raw_vlen_attr(g, "robot", "fr3 \xc3\xbc");
    raw_fixed_attr(g, "source", "recorder v2", 16);
    raw_double_attr(g, "nominal_rate_hz", 1000.0);
    raw_vlen_attr(g, "operator", "Bo");
    raw_fixed_attr(g, "session", "s-17", 4);
    raw_int_attr(g, "gain", 3, H5T_STD_I64LE);  // unknown and not a string: ignored
    raw_doubles(g, "t", {kN}, t);
    raw_doubles(g, "q", {kN, kDof}, q, H5T_IEEE_F32LE);
    raw_doubles(g, "dq", {kN, kDof}, dq, H5T_IEEE_F64BE,
                7);  // chunked + gzip like h5py compression=
    raw_doubles(g, "tau_ext", {kN, kDof}, tau, H5T_IEEE_F32BE);
    raw_ints(g, "state", state, H5T_STD_I64LE);
    raw_doubles(g, "camera_t", {kN}, t);  // unknown dataset: ignored
    H sub(H5Gcreate2(g, "notes", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);

    H ftype(H5Tcreate(H5T_COMPOUND, 4 + 8 + 8 + 8 + 4), H5Tclose);  // numpy's packed layout
    H5Tinsert(ftype, "t_end", 0, H5T_IEEE_F32LE);
    H5Tinsert(ftype, "joint", 4, H5T_STD_I64LE);
    H5Tinsert(ftype, "kind", 12, H5T_STD_I64LE);
    H5Tinsert(ftype, "t_start", 20, H5T_IEEE_F64LE);
    H5Tinsert(ftype, "confidence", 28, H5T_IEEE_F32LE);
    H mtype(H5Tcreate(H5T_COMPOUND, sizeof(OutsideLabel)), H5Tclose);
    H5Tinsert(mtype, "t_end", offsetof(OutsideLabel, t_end), H5T_NATIVE_FLOAT);
    H5Tinsert(mtype, "joint", offsetof(OutsideLabel, joint), H5T_NATIVE_INT64);
    H5Tinsert(mtype, "kind", offsetof(OutsideLabel, kind), H5T_NATIVE_INT64);
    H5Tinsert(mtype, "t_start", offsetof(OutsideLabel, t_start), H5T_NATIVE_DOUBLE);
    H5Tinsert(mtype, "confidence", offsetof(OutsideLabel, confidence), H5T_NATIVE_FLOAT);
    const hsize_t nl = labels.size();
    H lspace(H5Screate_simple(1, &nl, nullptr), H5Sclose);
    H lds(H5Dcreate2(g, "labels", ftype, lspace, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
    ASSERT_GE(H5Dwrite(lds, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, labels.data()), 0);
  }

  const std::vector<fs::path> paths = {f};
  const auto refs = list_logs(paths);
  ASSERT_EQ(refs.size(), 1u);
  ASSERT_EQ(refs[0].log, "h5py_run");
  const JointLog log = read_log(refs[0]);
  EXPECT_EQ(log.meta.name, "h5py_run");
  EXPECT_EQ(log.meta.robot, "fr3 \xc3\xbc");
  EXPECT_EQ(log.meta.source, "recorder v2");
  EXPECT_EQ(log.meta.dof, 3);
  EXPECT_EQ(log.meta.nominal_rate_hz, 1000.0);
  EXPECT_EQ(log.meta.schema_version, 1);
  const std::map<std::string, std::string> extra = {{"operator", "Bo"}, {"session", "s-17"}};
  EXPECT_EQ(log.meta.extra, extra);
  Layout expected_layout;
  expected_layout.dof = 3;
  expected_layout.set_channel(Channel::tau_ext, true);
  expected_layout.has_state = true;
  EXPECT_EQ(log.layout, expected_layout);
  ASSERT_EQ(log.size(), static_cast<Index>(kN));
  EXPECT_EQ(std::vector<double>(log.t().data(), log.t().data() + kN), t);
  EXPECT_EQ(flat(log.q()), q);
  EXPECT_EQ(flat(log.dq()), dq);
  EXPECT_EQ(flat(log.tau_ext()), tau);
  for (hsize_t i = 0; i < kN; ++i) EXPECT_EQ(log.samples.state[static_cast<Index>(i)], state[i]);
  const std::vector<Label> expected_labels = {{LabelKind::double_tap, 0.5, 0.5, 2},
                                              {LabelKind::noise, 0.52, 0.53125, 0}};
  EXPECT_EQ(log.labels, expected_labels);
  // Contiguous datasets stream at any block size too.
  expect_same_log(log, read_streaming(refs[0], 7));
  expect_same_log(log, read_streaming(refs[0], 1));
}

}  // namespace
