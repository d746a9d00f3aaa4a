// The reader's direct chunk path (libs/log/src/hdf5_direct.hpp): files of every codec read bit
// for bit the same through it and through H5Dread (DTEACH_HDF5_DIRECT_CHUNKS=0), and the storage
// it does not decode (contiguous, other filters, other file types, unallocated chunks, a chunk
// that does not inflate) falls back to H5Dread with HDF5's values and messages; readers on
// several threads at once share one set of decoding workers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <iterator>
#include <latch>
#include <string>
#include <thread>
#include <vector>

#include "hdf5_direct.hpp"
#include "hdf5_fixture.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach;
using namespace dteach::log;
using namespace hdf5_fixture;
using dteach::log::detail::hdf5::direct_chunks_decoded;

/// Runs `f` with the direct path on or off, restoring the environment after.
template <class F>
auto with_direct(bool on, F&& f) {
  if (on) {
    ::unsetenv("DTEACH_HDF5_DIRECT_CHUNKS");
  } else {
    ::setenv("DTEACH_HDF5_DIRECT_CHUNKS", "0", 1);
  }
  struct Restore {
    ~Restore() { ::unsetenv("DTEACH_HDF5_DIRECT_CHUNKS"); }
  } restore;
  return f();
}

/// The log read whole and in blocks that start and end inside chunks, through one path; the
/// number of chunks the direct path decoded meanwhile goes to `decoded`.
std::vector<JointLog> read_all_ways(const LogRef& ref, bool direct, long long& decoded) {
  const long long before = direct_chunks_decoded();
  std::vector<JointLog> out = with_direct(direct, [&] {
    std::vector<JointLog> logs;
    logs.push_back(read_log(ref));
    for (const Index block : {Index{65536}, Index{4096}, Index{777}, Index{1}})
      logs.push_back(read_streaming(ref, block));
    return logs;
  });
  decoded = direct_chunks_decoded() - before;
  return out;
}

/// HDF5's shuffle of `n` elements of `elem` bytes: byte j of element i goes to j * n + i.
std::vector<unsigned char> shuffled(const void* data, std::size_t n, std::size_t elem) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::vector<unsigned char> out(n * elem);
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < elem; ++j) out[j * n + i] = p[i * elem + j];
  return out;
}

TEST_F(Hdf5Test, DirectAndHdf5PathsReadEveryCodecBitForBit) {
  Spec s;
  s.n = 10007;  // not a multiple of any chunk below: the last chunk is partial
  s.state = true;
  s.labels = true;
  const JointLog log = make_log("run", s);
  struct Case {
    std::string name;
    Hdf5WriteOptions options;
    bool direct;  ///< whether the direct path decodes its chunks
  };
  const std::vector<Case> cases = {
      {"old default", {.chunk_rows = 4096, .deflate_level = 4, .shuffle = true}, true},
      {"new default", {}, true},
      {"small chunks", {.chunk_rows = 1000, .deflate_level = 1, .shuffle = true}, true},
      {"deflate without shuffle", {.chunk_rows = 3000, .deflate_level = 6, .shuffle = false},
       true},
      {"none", parse_hdf5_compression("none"), true},
      // The plugin filter (scripts/setup installs it) is HDF5's to decode.
      {"lz4", parse_hdf5_compression("lz4"), false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path f = file("case.h5");
    write_one(f, log, c.options);
    long long decoded_direct = 0, decoded_hdf5 = 0;
    const auto direct = read_all_ways(ref_of(f, "run"), true, decoded_direct);
    const auto hdf5 = read_all_ways(ref_of(f, "run"), false, decoded_hdf5);
    for (std::size_t k = 0; k < direct.size(); ++k) {
      expect_same_log(log, direct[k]);
      expect_same_log(hdf5[k], direct[k]);
    }
    EXPECT_EQ(decoded_hdf5, 0);
    if (c.direct) {
      EXPECT_GT(decoded_direct, 0);
    } else {
      EXPECT_EQ(decoded_direct, 0);
    }
  }
}

TEST_F(Hdf5Test, DirectPathFallsBackForStorageItDoesNotDecode) {
  Spec s;
  s.n = 5003;
  const JointLog log = make_log("run", s);
  const int dof = log.layout.dof;
  const hsize_t n = static_cast<hsize_t>(s.n);
  const std::vector<double> tau_J = flat(log.samples[Channel::tau_J]);
  const hsize_t cols = static_cast<hsize_t>(dof);
  // The largest double would be inf as float32: 1 instead.
  std::vector<double> in_float_range = tau_J;
  for (double& v : in_float_range)
    if (std::abs(v) > 1e30) v = 1.0;

  // Each variant replaces tau_J; `expected` is what HDF5 itself reads from it.
  struct Variant {
    std::string name;
    std::function<void(hid_t)> write;
    std::function<void(JointLog&)> expected;
  };
  auto keep = [](JointLog&) {};
  const std::vector<Variant> variants = {
      {"contiguous", [&](hid_t g) { raw_doubles(g, "tau_J", {n, cols}, tau_J); }, keep},
      {"float32 in 1000-row deflate chunks",
       [&](hid_t g) { raw_doubles(g, "tau_J", {n, cols}, in_float_range, H5T_IEEE_F32LE, 1000); },
       [&](JointLog& l) {
         auto& m = l.samples[Channel::tau_J];
         for (Index i = 0; i < m.size(); ++i)
           m.data()[i] = static_cast<double>(static_cast<float>(in_float_range[static_cast<std::size_t>(i)]));
       }},
      {"fletcher32 checksums",
       [&](hid_t g) {
         const std::array<hsize_t, 2> dims = {n, cols}, chunk = {1024, cols};
         H space(H5Screate_simple(2, dims.data(), nullptr), H5Sclose);
         H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
         ASSERT_GE(H5Pset_chunk(dcpl, 2, chunk.data()), 0);
         ASSERT_GE(H5Pset_fletcher32(dcpl), 0);
         H ds(H5Dcreate2(g, "tau_J", H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
              H5Dclose);
         ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, tau_J.data()),
                   0);
       },
       keep},
      {"unallocated chunks read as the fill value",
       [&](hid_t g) {
         // Only rows 0..2047 are written; the chunks after them hold no data.
         const std::array<hsize_t, 2> dims = {n, cols}, chunk = {1024, cols};
         H space(H5Screate_simple(2, dims.data(), nullptr), H5Sclose);
         H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
         ASSERT_GE(H5Pset_chunk(dcpl, 2, chunk.data()), 0);
         ASSERT_GE(H5Pset_shuffle(dcpl), 0);
         ASSERT_GE(H5Pset_deflate(dcpl, 1), 0);
         const double fill = 0.25;
         ASSERT_GE(H5Pset_fill_value(dcpl, H5T_NATIVE_DOUBLE, &fill), 0);
         H ds(H5Dcreate2(g, "tau_J", H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
              H5Dclose);
         const std::array<hsize_t, 2> start = {0, 0}, count = {2048, cols};
         H fspace(H5Dget_space(ds), H5Sclose);
         ASSERT_GE(H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start.data(), nullptr,
                                       count.data(), nullptr),
                   0);
         H mspace(H5Screate_simple(2, count.data(), nullptr), H5Sclose);
         ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, tau_J.data()), 0);
       },
       [](JointLog& l) { l.samples[Channel::tau_J].bottomRows(l.samples.rows() - 2048).array() = 0.25; }},
      {"a chunk stored with deflate skipped (filter mask)",
       [&](hid_t g) {
         // Shuffle + deflate in 1024-row chunks, but chunk 1 stored shuffled only (mask bit 1),
         // as HDF5 stores a chunk an optional filter declined.
         const std::array<hsize_t, 2> dims = {n, cols}, chunk = {1024, cols};
         H space(H5Screate_simple(2, dims.data(), nullptr), H5Sclose);
         H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
         ASSERT_GE(H5Pset_chunk(dcpl, 2, chunk.data()), 0);
         ASSERT_GE(H5Pset_shuffle(dcpl), 0);
         ASSERT_GE(H5Pset_deflate(dcpl, 1), 0);
         H ds(H5Dcreate2(g, "tau_J", H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT),
              H5Dclose);
         ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, tau_J.data()),
                   0);
         const auto raw = shuffled(tau_J.data() + 1024 * cols, 1024 * cols, sizeof(double));
         const std::array<hsize_t, 2> offset = {1024, 0};
         ASSERT_GE(H5Dwrite_chunk(ds, H5P_DEFAULT, 0x2, offset.data(), raw.size(), raw.data()), 0);
       },
       keep},
  };
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.name);
    const fs::path f = file("variant.h5");
    write_one(f, log, {.chunk_rows = 1024});
    with_group(f, "run", [&](hid_t g) {
      raw_delete(g, "tau_J");
      v.write(g);
    });
    JointLog expected = log;
    v.expected(expected);
    long long decoded_direct = 0, decoded_hdf5 = 0;
    const auto direct = read_all_ways(ref_of(f, "run"), true, decoded_direct);
    const auto hdf5 = read_all_ways(ref_of(f, "run"), false, decoded_hdf5);
    for (std::size_t k = 0; k < direct.size(); ++k) {
      expect_same_log(expected, hdf5[k]);
      expect_same_log(expected, direct[k]);
    }
    // t, q, dq, tau_ext are still the writer's chunks, decoded directly.
    EXPECT_GT(decoded_direct, 0);
    EXPECT_EQ(decoded_hdf5, 0);
  }
}

TEST_F(Hdf5Test, DirectPathReportsACorruptChunkAsHdf5Does) {
  // A chunk whose bytes are not a deflate stream: the direct decoder refuses it, the read falls
  // back to H5Dread, and the message is the one HDF5's path gives.
  Spec s;
  s.n = 3000;
  const JointLog log = make_log("run", s);
  const fs::path f = file("corrupt.h5");
  write_one(f, log, {.chunk_rows = 1000});
  with_group(f, "run", [&](hid_t g) {
    H ds(H5Dopen2(g, "dq", H5P_DEFAULT), H5Dclose);
    const std::vector<unsigned char> junk(4000, 0xA5);
    const std::array<hsize_t, 2> offset = {1000, 0};
    ASSERT_GE(H5Dwrite_chunk(ds, H5P_DEFAULT, 0, offset.data(), junk.size(), junk.data()), 0);
  });
  auto message = [&](bool direct) {
    return with_direct(direct, [&] { return input_error([&] { read_streaming(ref_of(f, "run"), 700); }); });
  };
  const std::string hdf5 = message(false);
  expect_has(hdf5, {"dataset 'dq'", "rows 700..1399", "cannot read"});
  EXPECT_EQ(message(true), hdf5);
}

/// Threads of this process now.
long threads_now() {
  return static_cast<long>(std::distance(fs::directory_iterator("/proc/self/task"), {}));
}

TEST_F(Hdf5Test, ReadersOnSeveralThreadsShareOneSetOfDecodingWorkers) {
  // Each reader's batches are MBs of 4096-row deflate chunks: well above the size at which the
  // direct path decodes on workers. The readers stay alive (a latch) while the threads are
  // counted, so a pool per reader thread would still be there: that gave readers x (cores - 1)
  // workers, here at most one pool of min(cores, 8) - 1 beside the readers.
  Spec s;
  s.n = 40000;
  const JointLog log = make_log("run", s);
  const fs::path f = file("big.h5");
  write_one(f, log);
  constexpr int kReaders = 4;
  const long before = threads_now();
  const long long decoded_before = direct_chunks_decoded();
  std::vector<JointLog> got(kReaders);
  std::latch read(kReaders), counted(1);
  long during = 0;
  {
    std::vector<std::jthread> readers;
    for (int r = 0; r < kReaders; ++r) {
      readers.emplace_back([&, r] {
        got[static_cast<std::size_t>(r)] = read_log(ref_of(f, "run"));
        read.count_down();
        counted.wait();
      });
    }
    read.wait();
    during = threads_now();
    counted.count_down();
  }
  const long cores = static_cast<long>(std::thread::hardware_concurrency());
  const long workers = std::clamp(cores, 1L, 8L) - 1;
  EXPECT_LE(during, before + kReaders + workers)
      << before << " threads before, " << kReaders << " readers";
  EXPECT_GE(during, before + kReaders);
  // q, dq, tau_J and tau_ext alone are 10 chunks each, for every reader.
  EXPECT_GE(direct_chunks_decoded() - decoded_before, kReaders * 40);
  for (const JointLog& l : got) expect_same_log(log, l);
}

}  // namespace
