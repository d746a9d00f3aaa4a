// HDF5 format v1: round trips, streaming at every block/chunk alignment, refusal of bad input,
// writer atomicity, and a file written the way an outside (h5py) writer would.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <thread>

// The HDF5 C API writes the malformed and foreign files: dteach's writer refuses to produce them.
#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>
#endif
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach;
using namespace dteach::log;

// ------------------------------------------------------------------ fixtures and helpers

class Hdf5Test : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ =
        fs::temp_directory_path() / ("dteach-hdf5-" + std::string(info->name()) + "-" +
                                     std::to_string(::getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  [[nodiscard]] fs::path file(const std::string& name) const { return dir_ / name; }
  [[nodiscard]] std::vector<fs::path> dir_entries() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path());
    return out;
  }

  fs::path dir_;
};

struct Spec {
  Index n = 100;
  int dof = 7;
  bool tau_J = true;
  bool tau_ext = true;
  bool tau_ext_true = false;
  bool state = false;
  bool labels = false;
  std::uint64_t seed = 1;
};

/// A log whose values exercise bit-exactness: random doubles plus -0, the smallest denormal,
/// the largest double and non-terminating binary fractions.
JointLog make_log(const std::string& name, const Spec& s) {
  JointLog log;
  log.meta.name = name;
  log.meta.robot = "panda";
  log.meta.dof = s.dof;
  log.meta.nominal_rate_hz = 1000.0;
  log.meta.source = "sim seed " + std::to_string(s.seed) + " \xc3\xbc";  // UTF-8 u-umlaut
  log.meta.extra = {{"operator", "Ana"}, {"site", "lab 3, room: 2"}, {"empty", ""}};
  log.layout.dof = s.dof;
  log.layout.set_channel(Channel::tau_J, s.tau_J);
  log.layout.set_channel(Channel::tau_ext, s.tau_ext);
  log.layout.set_channel(Channel::tau_ext_true, s.tau_ext_true);
  log.layout.has_state = s.state;
  log.samples.resize(log.layout, s.n);

  std::mt19937_64 rng(s.seed);
  std::uniform_real_distribution<double> dist(-3.2, 3.2);
  double t = 12.0;
  for (Index i = 0; i < s.n; ++i) {
    log.samples.t[i] = t;
    t += 0.001 + 1e-9 * static_cast<double>(i % 3);
    if (s.state) log.samples.state[i] = static_cast<int>(i % kBehaviorStateCount);
  }
  const std::array<double, 5> specials = {-0.0, std::numeric_limits<double>::denorm_min(),
                                          std::numeric_limits<double>::max(), 1.0 / 3.0, -1e-300};
  for (Channel c : kAllChannels) {
    auto& m = log.samples[c];
    for (Index i = 0; i < m.rows(); ++i) {
      for (Index j = 0; j < m.cols(); ++j) m(i, j) = dist(rng);
    }
    for (size_t k = 0; k < specials.size() && static_cast<Index>(k) < m.rows(); ++k) {
      m(static_cast<Index>(k), static_cast<Index>(k) % m.cols()) = specials[k];
    }
  }
  if (s.labels) {
    const double t0 = log.samples.t[0];
    const double t1 = log.samples.t[s.n - 1];
    log.labels = {{LabelKind::double_tap, t0, t0 + (t1 - t0) / 4, 1},
                  {LabelKind::noise, t0 + (t1 - t0) / 3, t0 + (t1 - t0) / 2, 0},
                  {LabelKind::collision, t1, t1, s.dof},
                  {LabelKind::release, t0, t1, 2}};
  }
  return log;
}

void write_one(const fs::path& target, const JointLog& log, Hdf5WriteOptions o = {}) {
  write_hdf5(target, std::span<const JointLog>(&log, 1), o);
}

template <class A, class B>
void expect_bytes_equal(const A& a, const B& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  const auto bytes = static_cast<size_t>(a.size()) * sizeof(*a.data());
  if (bytes > 0) {
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), bytes)) << what << " differs bitwise";
  }
}

void expect_same_samples(const SampleBlock& a, const SampleBlock& b) {
  expect_bytes_equal(a.t, b.t, "t");
  for (Channel c : kAllChannels) expect_bytes_equal(a[c], b[c], std::string(channel_name(c)));
  EXPECT_EQ(a.state, b.state);
}

void expect_same_log(const JointLog& expected, const JointLog& actual) {
  EXPECT_EQ(expected.meta, actual.meta);
  EXPECT_EQ(expected.layout, actual.layout);
  EXPECT_EQ(expected.labels, actual.labels);
  expect_same_samples(expected.samples, actual.samples);
}

/// Reads a log through next() with blocks of `block` rows, checking the block contract, and
/// reassembles it.
JointLog read_streaming(const LogRef& ref, Index block, const ReadOptions& options = {}) {
  auto reader = open_log(ref, options);
  const LogHeader& h = reader->header();
  JointLog out;
  out.meta = h.meta;
  out.layout = h.layout;
  out.labels = h.labels;
  out.samples.resize(h.layout, h.samples);
  SampleBlock b;
  Index pos = 0;
  while (reader->next(b, block)) {
    EXPECT_EQ(b.first, pos);
    EXPECT_GE(b.rows(), 1);
    EXPECT_LE(b.rows(), block);
    if (b.rows() < 1 || pos + b.rows() > h.samples) {
      ADD_FAILURE() << "block of " << b.rows() << " rows at " << pos << " overruns " << h.samples;
      break;
    }
    out.samples.t.segment(pos, b.rows()) = b.t;
    for (Channel c : kAllChannels) {
      if (h.layout.has_channel(c))
        out.samples[c].middleRows(pos, b.rows()) = b[c];
      else
        EXPECT_EQ(b[c].rows(), 0);
    }
    if (h.layout.has_state) out.samples.state.segment(pos, b.rows()) = b.state;
    pos += b.rows();
  }
  EXPECT_EQ(b.rows(), 0);
  EXPECT_EQ(pos, h.samples);
  EXPECT_FALSE(reader->next(b, block)) << "next() after the end must stay false";
  return out;
}

/// The message of the InputError `f` throws (a test failure when it throws something else).
std::string input_error(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    std::string msg = e.what();
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "multi-line message: " << msg;
    return msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected InputError, nothing was thrown";
  return {};
}

void expect_has(const std::string& msg, std::initializer_list<std::string> parts) {
  for (const auto& p : parts)
    EXPECT_NE(msg.find(p), std::string::npos) << "'" << p << "' missing in: " << msg;
}

// ------------------------------------------------------------------ raw HDF5 helpers

/// Owns an hid_t in the tests (the library's wrapper is private).
struct H {
  hid_t id;
  herr_t (*closer)(hid_t);
  H(hid_t i, herr_t (*c)(hid_t)) : id(i), closer(c) {
    EXPECT_GE(i, 0) << "HDF5 call failed in a test helper";
  }
  H(const H&) = delete;
  H& operator=(const H&) = delete;
  ~H() {
    if (id >= 0) closer(id);
  }
  operator hid_t() const { return id; }  // NOLINT: terse raw-API calls are the point here
};

void with_group(const fs::path& file, const std::string& log, const std::function<void(hid_t)>& f) {
  H fid(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  H gid(H5Gopen2(fid, log.c_str(), H5P_DEFAULT), H5Gclose);
  f(gid);
}

void raw_delete(hid_t loc, const char* name) {
  ASSERT_GE(H5Ldelete(loc, name, H5P_DEFAULT), 0) << name;
}

/// A contiguous dataset (or chunked when chunk_rows > 0) of `file_type` written from doubles.
void raw_doubles(hid_t loc, const char* name, std::vector<hsize_t> dims,
                 const std::vector<double>& data, hid_t file_type = H5T_IEEE_F64LE,
                 hsize_t chunk_rows = 0) {
  H space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
  if (chunk_rows > 0) {
    std::vector<hsize_t> chunk = dims;
    chunk[0] = chunk_rows;
    ASSERT_GE(H5Pset_chunk(dcpl, static_cast<int>(chunk.size()), chunk.data()), 0);
    ASSERT_GE(H5Pset_deflate(dcpl, 6), 0);
  }
  H ds(H5Dcreate2(loc, name, file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
  ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
}

void raw_ints(hid_t loc, const char* name, const std::vector<std::int64_t>& data, hid_t file_type) {
  const hsize_t n = data.size();
  H space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  H ds(H5Dcreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
}

void raw_int_attr(hid_t loc, const char* name, std::int64_t value,
                  hid_t file_type = H5T_STD_I32LE) {
  if (H5Aexists(loc, name) > 0) {
    ASSERT_GE(H5Adelete(loc, name), 0);
  }
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(H5Acreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT64, &value), 0);
}

void raw_double_attr(hid_t loc, const char* name, double value) {
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(H5Acreate2(loc, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_DOUBLE, &value), 0);
}

/// Variable-length UTF-8 scalar string: what h5py writes for `attrs["k"] = "v"`.
void raw_vlen_attr(hid_t loc, const char* name, const std::string& value) {
  H type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* p = value.c_str();
  ASSERT_GE(H5Awrite(a, type, &p), 0);
}

/// Fixed-length null-padded ASCII string: what h5py writes for a numpy bytes (`S`) value.
void raw_fixed_attr(hid_t loc, const char* name, const std::string& value, size_t size) {
  H type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, size);
  H5Tset_strpad(type, H5T_STR_NULLPAD);
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  std::string buf = value;
  buf.resize(size, '\0');
  ASSERT_GE(H5Awrite(a, type, buf.data()), 0);
}

/// A labels dataset in dteach's own member order, int32 codes.
void raw_labels(hid_t loc, const std::vector<std::array<double, 4>>& rows /* kind, t0, t1, joint */,
                bool without_joint = false) {
  struct L {
    std::int32_t kind;
    double t_start;
    double t_end;
    std::int32_t joint;
  };
  std::vector<L> data;
  data.reserve(rows.size());
  for (const auto& r : rows) {
    data.push_back({static_cast<std::int32_t>(r[0]), r[1], r[2], static_cast<std::int32_t>(r[3])});
  }
  H type(H5Tcreate(H5T_COMPOUND, sizeof(L)), H5Tclose);
  H5Tinsert(type, "kind", offsetof(L, kind), H5T_NATIVE_INT32);
  H5Tinsert(type, "t_start", offsetof(L, t_start), H5T_NATIVE_DOUBLE);
  H5Tinsert(type, "t_end", offsetof(L, t_end), H5T_NATIVE_DOUBLE);
  if (!without_joint) H5Tinsert(type, "joint", offsetof(L, joint), H5T_NATIVE_INT32);
  const hsize_t n = data.size();
  H space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  H ds(H5Dcreate2(loc, "labels", type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  ASSERT_GE(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
}

void raw_set_t(hid_t group, hsize_t index, double value) {
  H ds(H5Dopen2(group, "t", H5P_DEFAULT), H5Dclose);
  H fspace(H5Dget_space(ds), H5Sclose);
  const hsize_t count = 1;
  ASSERT_GE(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &index, nullptr, &count, nullptr), 0);
  H mspace(H5Screate_simple(1, &count, nullptr), H5Sclose);
  ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, &value), 0);
}

std::vector<double> flat(const SampleMatrix& m) { return {m.data(), m.data() + m.size()}; }

LogRef ref_of(const fs::path& f, const std::string& log) { return {f, log, Format::hdf5}; }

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

class Hdf5BadLogTest : public Hdf5Test {
 protected:
  void SetUp() override {
    Hdf5Test::SetUp();
    spec_.n = 100;
    spec_.dof = 4;
    path_ = file("bad.h5");
    write_one(path_, make_log("run", spec_),
              {.chunk_rows = 16, .deflate_level = 4, .shuffle = true});
  }
  void mutate(const std::function<void(hid_t)>& f) { with_group(path_, "run", f); }
  std::string open_error() {
    return input_error([&] { (void)read_log(ref_of(path_, "run")); });
  }
  std::vector<double> zeros(size_t n) const { return std::vector<double>(n, 0.0); }

  Spec spec_;
  fs::path path_;
};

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
