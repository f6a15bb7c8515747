// Test-side zlib framing of MATLAB v5 files (core/io/mat5.h reads compressed elements; the product
// writes none): raw deflate of a byte run, and a written file's variables moved into one
// miCOMPRESSED element, as MATLAB writes by default. Shared by the mat5 tests, the fuzz-finding
// tests and the fuzz seed maker.
#pragma once

#include <zlib.h>

#include <cstdint>
#include <stdexcept>
#include <string>

namespace pd_test {

// zlib's compress() of `body` (a zlib stream, as miCOMPRESSED holds).
inline std::string zlib_compress(const std::string& body) {
  uLongf n = compressBound(static_cast<uLong>(body.size()));
  std::string z(n, '\0');
  if (compress(reinterpret_cast<Bytef*>(&z[0]), &n, reinterpret_cast<const Bytef*>(body.data()),
               static_cast<uLong>(body.size())) != Z_OK)
    throw std::runtime_error("zlib compress() failed");
  z.resize(n);
  return z;
}

// A v5 .mat file (128-byte header, then its elements) with every element after the header inside
// one miCOMPRESSED (type 15) element, little-endian.
inline std::string compress_mat5_body(const std::string& file) {
  if (file.size() < 128) throw std::runtime_error("compress_mat5_body: not a v5 file (under 128 bytes)");
  const std::string z = zlib_compress(file.substr(128));
  const uint32_t tag[2] = {15, static_cast<uint32_t>(z.size())};
  return file.substr(0, 128) + std::string(reinterpret_cast<const char*>(tag), sizeof tag) + z;
}

}  // namespace pd_test
