// The full-resolution windows of a page, packed: quantized, delta-coded, deflated, base64
// (docs/report.md, "Encoding"), so a long log's page stays small and its first draw needs none
// of them.
#include <zlib.h>

#include <cmath>
#include <cstdint>

#include "dteach/core/error.hpp"
#include "internal.hpp"

namespace dteach::report::detail {

namespace {

/// Appends `v` as an unsigned LEB128 varint: 7 bits a byte, low bits first, high bit = more.
void put_varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out += static_cast<char>((v & 0x7f) | 0x80);
    v >>= 7;
  }
  out += static_cast<char>(v);
}

/// Appends one column: per value the difference from the previous finite one, zigzag-coded
/// (0, -1, 1, -2 .. -> 0, 1, 2, 3 ..) plus 1, as a varint; 0 marks a NaN.
void put_column(std::string& out, const std::vector<double>& v, std::size_t begin,
                std::size_t end, double scale) {
  long long prev = 0;
  for (std::size_t i = begin; i < end; ++i) {
    if (!std::isfinite(v[i])) {
      out += '\0';
      continue;
    }
    const long long q = std::llround(v[i] * scale);
    const long long d = q - prev;
    prev = q;
    const std::uint64_t z = (static_cast<std::uint64_t>(d) << 1) ^ static_cast<std::uint64_t>(d >> 63);
    put_varint(out, z + 1);
  }
}

std::string base64(const std::string& in) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const std::uint32_t v = (static_cast<unsigned char>(in[i]) << 16) |
                            (static_cast<unsigned char>(in[i + 1]) << 8) |
                            static_cast<unsigned char>(in[i + 2]);
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i < in.size()) {
    std::uint32_t v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += kAlphabet[v >> 18];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < in.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

}  // namespace

std::string pack_window(const Series& s, std::size_t begin, std::size_t end, double t0,
                        int t_decimals, const std::vector<int>& y_decimals) {
  std::string raw;
  raw.reserve((end - begin) * (1 + s.y.size()) * 2);
  // Time as ticks of 10^-t_decimals s from t0, like the envelope's.
  std::vector<double> ticks(end - begin);
  const double tick = std::pow(10.0, -t_decimals);
  for (std::size_t i = begin; i < end; ++i) ticks[i - begin] = std::round((s.t[i] - t0) / tick);
  put_column(raw, ticks, 0, ticks.size(), 1.0);
  for (std::size_t k = 0; k < s.y.size(); ++k) {
    put_column(raw, s.y[k], begin, end, std::pow(10.0, y_decimals[k]));
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string z(size, '\0');
  const int rc = compress2(reinterpret_cast<Bytef*>(z.data()), &size,
                           reinterpret_cast<const Bytef*>(raw.data()),
                           static_cast<uLong>(raw.size()), Z_BEST_COMPRESSION);
  if (rc != Z_OK) throw IoError("report: zlib compress2 failed (" + std::to_string(rc) + ")");
  z.resize(size);
  return base64(z);
}

}  // namespace dteach::report::detail
