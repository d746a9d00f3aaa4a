// Shared fixtures of the HDF5 tests (hdf5_reader_test, hdf5_writer_test, hdf5_labels_test):
// a temporary directory per test, logs whose values exercise bit-exactness, comparison and
// streaming helpers, and raw HDF5 C API helpers that write the malformed and foreign files
// dteach's writer refuses to produce. Test-only; inline so each test uses what it needs.
#pragma once

#include <gtest/gtest.h>

#if __has_include(<hdf5.h>)
#include <hdf5.h>
#else
#include <hdf5/serial/hdf5.h>
#endif
#include <unistd.h>

#include <array>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "dteach/log/io.hpp"

namespace hdf5_fixture {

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
inline JointLog make_log(const std::string& name, const Spec& s) {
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

inline void write_one(const fs::path& target, const JointLog& log, Hdf5WriteOptions o = {}) {
  write_hdf5(target, std::span<const JointLog>(&log, 1), o);
}

template <class A, class B>
inline void expect_bytes_equal(const A& a, const B& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  const auto bytes = static_cast<size_t>(a.size()) * sizeof(*a.data());
  if (bytes > 0) {
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), bytes)) << what << " differs bitwise";
  }
}

inline void expect_same_samples(const SampleBlock& a, const SampleBlock& b) {
  expect_bytes_equal(a.t, b.t, "t");
  for (Channel c : kAllChannels) expect_bytes_equal(a[c], b[c], std::string(channel_name(c)));
  EXPECT_EQ(a.state, b.state);
}

inline void expect_same_log(const JointLog& expected, const JointLog& actual) {
  EXPECT_EQ(expected.meta, actual.meta);
  EXPECT_EQ(expected.layout, actual.layout);
  EXPECT_EQ(expected.labels, actual.labels);
  expect_same_samples(expected.samples, actual.samples);
}

/// Reads a log through next() with blocks of `block` rows, checking the block contract, and
/// reassembles it.
inline JointLog read_streaming(const LogRef& ref, Index block, const ReadOptions& options = {}) {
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
inline std::string input_error(const std::function<void()>& f) {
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

inline void expect_has(const std::string& msg, std::initializer_list<std::string> parts) {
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

inline void with_group(const fs::path& file, const std::string& log,
                       const std::function<void(hid_t)>& f) {
  H fid(H5Fopen(file.c_str(), H5F_ACC_RDWR, H5P_DEFAULT), H5Fclose);
  H gid(H5Gopen2(fid, log.c_str(), H5P_DEFAULT), H5Gclose);
  f(gid);
}

inline void raw_delete(hid_t loc, const char* name) {
  ASSERT_GE(H5Ldelete(loc, name, H5P_DEFAULT), 0) << name;
}

/// A contiguous dataset (or chunked when chunk_rows > 0) of `file_type` written from doubles.
inline void raw_doubles(hid_t loc, const char* name, std::vector<hsize_t> dims,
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

inline void raw_ints(hid_t loc, const char* name, const std::vector<std::int64_t>& data,
                     hid_t file_type) {
  const hsize_t n = data.size();
  H space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  H ds(H5Dcreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose);
  ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data()), 0);
}

inline void raw_int_attr(hid_t loc, const char* name, std::int64_t value,
                         hid_t file_type = H5T_STD_I32LE) {
  if (H5Aexists(loc, name) > 0) {
    ASSERT_GE(H5Adelete(loc, name), 0);
  }
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(H5Acreate2(loc, name, file_type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_INT64, &value), 0);
}

inline void raw_double_attr(hid_t loc, const char* name, double value) {
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(H5Acreate2(loc, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  ASSERT_GE(H5Awrite(a, H5T_NATIVE_DOUBLE, &value), 0);
}

/// Variable-length UTF-8 scalar string: what h5py writes for `attrs["k"] = "v"`.
inline void raw_vlen_attr(hid_t loc, const char* name, const std::string& value) {
  H type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  H space(H5Screate(H5S_SCALAR), H5Sclose);
  H a(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  const char* p = value.c_str();
  ASSERT_GE(H5Awrite(a, type, &p), 0);
}

/// Fixed-length null-padded ASCII string: what h5py writes for a numpy bytes (`S`) value.
inline void raw_fixed_attr(hid_t loc, const char* name, const std::string& value, size_t size) {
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
inline void raw_labels(hid_t loc,
                       const std::vector<std::array<double, 4>>& rows /* kind, t0, t1, joint */,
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

inline void raw_set_t(hid_t group, hsize_t index, double value) {
  H ds(H5Dopen2(group, "t", H5P_DEFAULT), H5Dclose);
  H fspace(H5Dget_space(ds), H5Sclose);
  const hsize_t count = 1;
  ASSERT_GE(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, &index, nullptr, &count, nullptr), 0);
  H mspace(H5Screate_simple(1, &count, nullptr), H5Sclose);
  ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, &value), 0);
}

inline std::vector<double> flat(const SampleMatrix& m) { return {m.data(), m.data() + m.size()}; }

inline LogRef ref_of(const fs::path& f, const std::string& log) { return {f, log, Format::hdf5}; }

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

}  // namespace hdf5_fixture
