// A fast 64-bit hash of plain values and byte ranges, for change detection inside one process
// (a frame's draw data, a scene's key). Not stable across versions: never store it in a file.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <type_traits>

namespace pd {

struct Hasher64 {
  uint64_t h = 0x9e3779b97f4a7c15ull;
  Hasher64& word(uint64_t v) {
    h ^= v + 0x9e3779b97f4a7c15ull + (h << 6) + (h >> 2);
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 32;
    return *this;
  }
  // Eight bytes at a time; the tail and the length go into one last word.
  Hasher64& bytes(const void* data, size_t n) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    uint64_t v = 0;
    for (; n >= 8; n -= 8, p += 8) {
      std::memcpy(&v, p, 8);
      word(v);
    }
    v = 0;
    if (n > 0) std::memcpy(&v, p, n);
    return word(v ^ (static_cast<uint64_t>(n) << 56));
  }
  template <class T>
  Hasher64& add(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>, "add() hashes the bytes of plain values");
    return bytes(&v, sizeof(T));
  }
};

// FNV-1a 64 of a byte range as 16 hex digits: stable across versions and machines, so a
// fingerprint stored in a file (a body model's, a draping model's codes') can be checked later.
inline std::string fnv1a64_hex(const void* data, size_t n) {
  const unsigned char* p = static_cast<const unsigned char*>(data);
  uint64_t h = 1469598103934665603ull;
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace pd
