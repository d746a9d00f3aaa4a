// HDF5 compression: the writer's own chunk filters against HDF5's, files of the old default
// (shuffle + deflate 4, 4096-row chunks) written with the HDF5 C API, chunks capped at a log's
// length, worker-encoded logs, and the `--compression` values.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "hdf5_fixture.hpp"

namespace {

namespace fs = std::filesystem;
using namespace dteach;
using namespace dteach::log;
using namespace hdf5_fixture;

std::string slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

/// Every stored chunk of dataset `name` of log `log`: its filter mask and raw (filtered) bytes.
struct RawChunk {
  std::uint32_t mask = 0;
  std::vector<unsigned char> bytes;
  bool operator==(const RawChunk&) const = default;
};
std::vector<RawChunk> raw_chunks(const fs::path& file, const std::string& log,
                                 const std::string& name, hsize_t* chunk_rows = nullptr) {
  H f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  H g(H5Gopen2(f, log.c_str(), H5P_DEFAULT), H5Gclose);
  H ds(H5Dopen2(g, name.c_str(), H5P_DEFAULT), H5Dclose);
  H dcpl(H5Dget_create_plist(ds), H5Pclose);
  H space(H5Dget_space(ds), H5Sclose);
  std::array<hsize_t, 2> chunk{}, dims{};
  H5Pget_chunk(dcpl, 2, chunk.data());
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  if (chunk_rows != nullptr) *chunk_rows = chunk[0];
  std::vector<RawChunk> out;
  for (hsize_t r = 0; r < dims[0]; r += chunk[0]) {
    const std::array<hsize_t, 2> offset = {r, 0};
    hsize_t size = 0;
    EXPECT_GE(H5Dget_chunk_storage_size(ds, offset.data(), &size), 0);
    RawChunk c;
    c.bytes.resize(size);
    EXPECT_GE(H5Dread_chunk(ds, H5P_DEFAULT, offset.data(), &c.mask, c.bytes.data()), 0);
    out.push_back(std::move(c));
  }
  return out;
}

/// A log written the way the HDF5 library filters it (H5Dwrite through the shuffle + deflate
/// pipeline, in uneven pieces), not through dteach's writer: the reference for the old default.
void write_with_hdf5_filters(const fs::path& file, const JointLog& log, int level,
                             hsize_t chunk_rows) {
  H f(H5Fcreate(file.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose);
  raw_vlen_attr(f, "dteach_format", "dteach-log");
  raw_int_attr(f, "schema_version", 1);
  H g(H5Gcreate2(f, log.meta.name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  raw_vlen_attr(g, "robot", log.meta.robot);
  raw_int_attr(g, "dof", log.layout.dof);
  raw_double_attr(g, "nominal_rate_hz", log.meta.nominal_rate_hz);
  raw_vlen_attr(g, "source", log.meta.source);
  raw_int_attr(g, "schema_version", 1);
  for (const auto& [k, v] : log.meta.extra) raw_vlen_attr(g, k.c_str(), v);
  const auto n = static_cast<hsize_t>(log.samples.rows());
  auto put = [&](const char* name, hid_t ftype, hid_t mtype, const void* data, hsize_t cols) {
    const int rank = cols > 0 ? 2 : 1;
    const std::array<hsize_t, 2> dims = {n, cols}, maxd = {H5S_UNLIMITED, cols},
                                 chunk = {chunk_rows, cols};
    H space(H5Screate_simple(rank, dims.data(), maxd.data()), H5Sclose);
    H dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    H5Pset_chunk(dcpl, rank, chunk.data());
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, static_cast<unsigned>(level));
    H ds(H5Dcreate2(g, name, ftype, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), H5Dclose);
    ASSERT_GE(H5Dwrite(ds, mtype, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0) << name;
  };
  put("t", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, log.samples.t.data(), 0);
  for (Channel c : kAllChannels) {
    if (!log.layout.has_channel(c)) continue;
    put(std::string(channel_name(c)).c_str(), H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
        log.samples[c].data(), static_cast<hsize_t>(log.layout.dof));
  }
  if (log.layout.has_state)
    put("state", H5T_STD_I32LE, H5T_NATIVE_INT, log.samples.state.data(), 0);
  std::vector<std::array<double, 4>> labels;
  for (const Label& l : log.labels)
    labels.push_back({static_cast<double>(l.kind), l.t_start, l.t_end, static_cast<double>(l.joint)});
  if (!labels.empty()) raw_labels(g, labels);
}

TEST_F(Hdf5Test, WriterChunksAreThoseOfHdf5sOwnFilters) {
  // The writer shuffles and deflates chunks itself (H5Dwrite_chunk); HDF5's own pipeline on the
  // same data must store the same bytes, chunk by chunk, the zero-padded edge chunk included.
  Spec s;
  s.n = 1000;  // 3 whole chunks of 300 and a partial one
  s.state = true;
  const JointLog log = make_log("run", s);
  for (const int level : {1, 4, 9}) {
    const fs::path ours = file("ours" + std::to_string(level) + ".h5");
    const fs::path ref = file("ref" + std::to_string(level) + ".h5");
    write_one(ours, log, {.chunk_rows = 300, .deflate_level = level, .shuffle = true});
    write_with_hdf5_filters(ref, log, level, 300);
    for (const char* name : {"t", "q", "dq", "tau_J", "tau_ext", "state"}) {
      hsize_t rows = 0;
      const auto a = raw_chunks(ours, "run", name, &rows);
      EXPECT_EQ(rows, 300U) << name;
      EXPECT_EQ(a.size(), 4U) << name;
      EXPECT_TRUE(a == raw_chunks(ref, "run", name))
          << name << " at deflate " << level << ": the chunks differ from HDF5's filters";
    }
  }
}

TEST_F(Hdf5Test, ReadsFilesOfTheOldDefaultWrittenByHdf5) {
  // Today's files (shuffle + deflate 4 in 4096-row chunks, written by another writer) read to
  // the same samples, labels and metadata as the log they were written from, and as the same
  // log written with the new default.
  Spec s;
  s.n = 9000;  // 2 whole 4096-row chunks and a partial one
  s.state = true;
  s.labels = true;
  const JointLog log = make_log("old", s);
  const fs::path old_file = file("old.h5");
  write_with_hdf5_filters(old_file, log, 4, 4096);
  const JointLog from_old = read_log(ref_of(old_file, "old"));
  expect_same_log(log, from_old);
  expect_same_log(log, read_streaming(ref_of(old_file, "old"), 1000));
  const fs::path new_file = file("new.h5");
  write_one(new_file, log);
  expect_same_log(from_old, read_log(ref_of(new_file, "old")));
}

TEST_F(Hdf5Test, ChunkRowsAreCappedAtTheLogsLength) {
  // A 2001-row log is stored in one 2001-row chunk, not padded to 4096 rows; a long log keeps
  // 4096-row chunks; streaming without a length hint keeps the option's chunk rows.
  Spec s;
  s.n = 2001;
  const JointLog short_log = make_log("short", s);
  s.n = 10000;
  const JointLog long_log = make_log("long", s);
  write_one(file("short.h5"), short_log);
  write_one(file("long.h5"), long_log);
  hsize_t rows = 0;
  EXPECT_EQ(raw_chunks(file("short.h5"), "short", "q", &rows).size(), 1U);
  EXPECT_EQ(rows, 2001U);
  EXPECT_EQ(raw_chunks(file("long.h5"), "long", "q", &rows).size(), 3U);
  EXPECT_EQ(rows, 4096U);
  {
    Hdf5Writer w(file("stream.h5"));
    w.begin_log(short_log.meta, short_log.layout);
    w.append(short_log.samples);
    w.end_log({});
    w.commit();
  }
  EXPECT_EQ(raw_chunks(file("stream.h5"), "short", "q", &rows).size(), 1U);
  EXPECT_EQ(rows, 4096U);
  // Both short files hold the same samples.
  expect_same_samples(read_log(ref_of(file("short.h5"), "short")).samples,
                      read_log(ref_of(file("stream.h5"), "short")).samples);
}

TEST_F(Hdf5Test, EncodedLogsGiveTheSameFileAsAppending) {
  // encode_hdf5_log (on worker threads in `synth dataset`) + write_encoded must be byte for byte
  // what begin_log + append + end_log write, for the default, other levels and none.
  Spec s;
  s.state = true;
  s.labels = true;
  std::vector<JointLog> logs;
  for (const Index n : {Index{1}, Index{4096}, Index{5000}}) {
    s.n = n;
    s.seed = static_cast<std::uint64_t>(n);
    logs.push_back(make_log("log" + std::to_string(n), s));
  }
  for (const std::string spec : {"deflate", "deflate:6", "none"}) {
    const Hdf5WriteOptions o = parse_hdf5_compression(spec);
    write_hdf5(file("appended.h5"), logs, o);
    {
      Hdf5Writer w(file("encoded.h5"), o);
      for (const JointLog& l : logs) w.write_encoded(encode_hdf5_log(l, o));
      w.commit();
    }
    EXPECT_TRUE(slurp(file("appended.h5")) == slurp(file("encoded.h5"))) << spec;
    for (const JointLog& l : logs)
      expect_same_log(l, read_log(ref_of(file("encoded.h5"), l.meta.name)));
  }
  // Encoded with other options than the writer's: refused, not silently mixed.
  Hdf5Writer w(file("mixed.h5"));
  EXPECT_THROW(w.write_encoded(encode_hdf5_log(logs[0], parse_hdf5_compression("deflate:6"))),
               Error);
}

TEST_F(Hdf5Test, CompressionValues) {
  EXPECT_EQ(hdf5_compression_name(Hdf5WriteOptions{}), "deflate:1");
  EXPECT_EQ(hdf5_compression_name(parse_hdf5_compression("none")), "none");
  EXPECT_EQ(hdf5_compression_name(parse_hdf5_compression("deflate")), "deflate:1");
  const Hdf5WriteOptions nine = parse_hdf5_compression("deflate:9");
  EXPECT_EQ(nine.deflate_level, 9);
  EXPECT_TRUE(nine.shuffle);
  EXPECT_FALSE(parse_hdf5_compression("none").shuffle);
  auto config_error = [](const std::string& spec) -> std::string {
    try {
      static_cast<void>(parse_hdf5_compression(spec, "--compression"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "(no error)";
  };
  expect_has(config_error("gzip"), {"--compression = gzip", "none", "deflate:LEVEL", "lz4"});
  expect_has(config_error("deflate:10"), {"--compression = deflate:10", "0..9"});
  // The plugin codecs: written and read back where the plugin is installed, else a one-line
  // error naming the option, the filter id and what to install.
  Spec s;
  s.n = 5000;
  const JointLog log = make_log("p", s);
  for (const auto& [spec, id] : {std::pair{std::string("lz4"), std::string("32004")},
                                 std::pair{std::string("zstd"), std::string("32015")}}) {
    const std::string msg = config_error(spec);
    if (msg == "(no error)") {
      const Hdf5WriteOptions o = parse_hdf5_compression(spec);
      write_one(file(spec + ".h5"), log, o);
      expect_same_log(log, read_log(ref_of(file(spec + ".h5"), "p")));
      EXPECT_EQ(hdf5_compression_name(o), spec);
    } else {
      expect_has(msg, {"--compression = " + spec, "filter id " + id, "install"});
    }
  }
}

}  // namespace
