// Writes the crafted HDF5 logs of the reliability findings into DIR, with the HDF5 C API and
// zlib directly (not our writer, which cannot make them):
//   big-chunk.h5      a 10-sample 7-dof log whose q and dq lie in one deflate chunk of 2^24 x 7
//                     doubles: ~0.9 GB to decode from a ~2 MB file (the finding had 2^26 rows:
//                     3.7 GB from 3.6 MB)
//   labels-extent.h5  a 10-sample log whose labels dataset declares 2^36 entries and stores none
//   labels-unstored.h5  the same with 2^21 entries: within the count bound, refused by its storage
// A reader must refuse both or read them in bounded memory; tests/fuzz/CMakeLists.txt replays
// them with a peak-RSS limit and runs `dteach inspect` on them.
#include <hdf5.h>
#include <zlib.h>

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

namespace {

void need(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "craft_hdf5: %s failed\n", what);
    std::exit(1);
  }
}

void string_attr(hid_t obj, const char* name, const char* value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(obj, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  need(attr >= 0 && H5Awrite(attr, type, &value) >= 0, name);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

void int_attr(hid_t obj, const char* name, std::int32_t value) {
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(obj, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT);
  need(attr >= 0 && H5Awrite(attr, H5T_NATIVE_INT32, &value) >= 0, name);
  H5Aclose(attr);
  H5Sclose(space);
}

/// A file with the format attributes and one log group; returns {file, group}.
std::array<hid_t, 2> new_log_file(const std::filesystem::path& path) {
  const hid_t f = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  need(f >= 0, "H5Fcreate");
  string_attr(f, "dteach_format", "dteach-log");
  int_attr(f, "schema_version", 1);
  const hid_t g = H5Gcreate2(f, "log", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  need(g >= 0, "H5Gcreate2");
  return {f, g};
}

/// A contiguous rows x cols dataset of doubles (cols 0 = 1-D) filled by `value(row, col)`.
template <class F>
void dataset(hid_t g, const char* name, hsize_t rows, hsize_t cols, F value) {
  const std::array<hsize_t, 2> dims = {rows, cols};
  const hid_t space = H5Screate_simple(cols > 0 ? 2 : 1, dims.data(), nullptr);
  const hid_t ds = H5Dcreate2(g, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT,
                              H5P_DEFAULT);
  std::vector<double> v(rows * (cols > 0 ? cols : 1));
  for (hsize_t r = 0; r < rows; ++r)
    for (hsize_t c = 0; c < (cols > 0 ? cols : 1); ++c) v[r * (cols > 0 ? cols : 1) + c] = value(r, c);
  need(ds >= 0 && H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0,
       name);
  H5Dclose(ds);
  H5Sclose(space);
}

/// zlib stream of `bytes` zero bytes, compressed piece by piece (never held decoded).
std::vector<unsigned char> deflated_zeros(std::uint64_t bytes) {
  z_stream z{};
  need(deflateInit(&z, 9) == Z_OK, "deflateInit");
  std::vector<unsigned char> in(1 << 20, 0);
  std::vector<unsigned char> out;
  std::vector<unsigned char> buf(1 << 16);
  std::uint64_t left = bytes;
  int flush = Z_NO_FLUSH;
  do {
    const auto n = static_cast<uInt>(left < in.size() ? left : in.size());
    left -= n;
    flush = left == 0 ? Z_FINISH : Z_NO_FLUSH;
    z.next_in = in.data();
    z.avail_in = n;
    do {
      z.next_out = buf.data();
      z.avail_out = static_cast<uInt>(buf.size());
      deflate(&z, flush);
      out.insert(out.end(), buf.data(), buf.data() + (buf.size() - z.avail_out));
    } while (z.avail_out == 0);
  } while (flush != Z_FINISH);
  deflateEnd(&z);
  return out;
}

void big_chunk(const std::filesystem::path& path) {
  constexpr hsize_t kRows = hsize_t{1} << 24;
  auto [f, g] = new_log_file(path);
  // t and tau_ext are small and valid; q (and dq) is the one huge chunk.
  const hsize_t n = 10;
  dataset(g, "t", n, 0, [](hsize_t r, hsize_t) { return 0.001 * static_cast<double>(r); });
  dataset(g, "tau_ext", n, 7, [](hsize_t, hsize_t) { return 0.0; });
  // 10 rows like t, extendible, in one chunk of 2^24 rows: reading row 0 decodes all of it.
  const std::array<hsize_t, 2> dims = {n, 7};
  const std::array<hsize_t, 2> maxdims = {H5S_UNLIMITED, 7};
  const std::array<hsize_t, 2> chunk = {kRows, 7};
  const hid_t space = H5Screate_simple(2, dims.data(), maxdims.data());
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  need(H5Pset_chunk(dcpl, 2, chunk.data()) >= 0 && H5Pset_deflate(dcpl, 9) >= 0, "chunk props");
  for (const char* name : {"q", "dq"}) {
    const hid_t ds = H5Dcreate2(g, name, H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    static const std::vector<unsigned char> z = deflated_zeros(kRows * 7 * sizeof(double));
    const std::array<hsize_t, 2> offset = {0, 0};
    need(ds >= 0 && H5Dwrite_chunk(ds, H5P_DEFAULT, 0, offset.data(), z.size(), z.data()) >= 0,
         "H5Dwrite_chunk");
    H5Dclose(ds);
  }
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Gclose(g);
  H5Fclose(f);
}

void labels_extent(const std::filesystem::path& path, hsize_t count) {
  auto [f, g] = new_log_file(path);
  const hsize_t n = 10;
  dataset(g, "t", n, 0, [](hsize_t r, hsize_t) { return 0.001 * static_cast<double>(r); });
  dataset(g, "q", n, 7, [](hsize_t, hsize_t) { return 0.0; });
  dataset(g, "dq", n, 7, [](hsize_t, hsize_t) { return 0.0; });
  dataset(g, "tau_ext", n, 7, [](hsize_t, hsize_t) { return 0.0; });
  // The labels compound of docs/formats.md, chunked and extended without writing a chunk.
  const hid_t type = H5Tcreate(H5T_COMPOUND, 32);
  H5Tinsert(type, "kind", 0, H5T_STD_I64LE);
  H5Tinsert(type, "t_start", 8, H5T_IEEE_F64LE);
  H5Tinsert(type, "t_end", 16, H5T_IEEE_F64LE);
  H5Tinsert(type, "joint", 24, H5T_STD_I64LE);
  const hsize_t zero = 0;
  const hsize_t unlimited = H5S_UNLIMITED;
  const hsize_t chunk = 1024;
  const hid_t space = H5Screate_simple(1, &zero, &unlimited);
  const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(dcpl, 1, &chunk);
  const hid_t ds = H5Dcreate2(g, "labels", type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  need(ds >= 0 && H5Dset_extent(ds, &count) >= 0, "labels extent");
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Tclose(type);
  H5Gclose(g);
  H5Fclose(f);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: craft_hdf5 DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  big_chunk(dir / "big-chunk.h5");
  labels_extent(dir / "labels-extent.h5", hsize_t{1} << 36);
  labels_extent(dir / "labels-unstored.h5", hsize_t{1} << 21);
  return 0;
}
