// Shared by the libFuzzer targets (tests/fuzz/fuzz_*.cpp): a per-process scratch folder in
// /dev/shm for loaders that take a path, multi-file inputs for loaders that read a folder, and
// the one rule every target follows: a loader either returns or throws a std::exception (a
// clear error); anything else (a signal, a sanitizer report, a leak, a hang) is a finding.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <zlib.h>

#include <map>

#include "core/util/log.h"

namespace pd_fuzz {

// /dev/shm/pd_fuzz_<target>_<pid> (the system temp folder when /dev/shm is missing), created once
// per process and removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path base = std::filesystem::exists("/dev/shm") ? std::filesystem::path("/dev/shm")
                                                                     : std::filesystem::temp_directory_path();
    std::filesystem::path d = base / ("pd_fuzz_" + std::to_string(::getpid()));
    std::filesystem::remove_all(d);
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return d;
  }();
  return dir;
}

// Writes `bytes` to scratch_dir()/name (creating parent folders) and returns the path.
inline std::string write_input(const std::string& name, const std::string& bytes) {
  std::filesystem::path p = scratch_dir() / name;
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary | std::ios::trunc).write(bytes.data(), std::streamsize(bytes.size()));
  return p.string();
}

// An empty folder scratch_dir()/name (emptied on each call).
inline std::string fresh_dir(const std::string& name) {
  std::filesystem::path p = scratch_dir() / name;
  std::error_code ec;
  std::filesystem::remove_all(p, ec);
  std::filesystem::create_directories(p);
  return p.string();
}

// Multi-file inputs (a folder's files in one fuzz input): the parts joined by kSeparator, in a
// fixed order per target (tests/fuzz/make_seeds.py writes the seeds the same way).
constexpr const char* kSeparator = "\n--pd-fuzz-file--\n";
inline std::vector<std::string> split_parts(const std::string& bytes, size_t max_parts) {
  std::vector<std::string> parts;
  const std::string sep = kSeparator;
  size_t start = 0;
  while (parts.size() + 1 < max_parts) {
    size_t at = bytes.find(sep, start);
    if (at == std::string::npos) break;
    parts.push_back(bytes.substr(start, at - start));
    start = at + sep.size();
  }
  parts.push_back(bytes.substr(start));
  return parts;
}

// Rewrites the CRC-32 of every zip entry (local header and central directory) to match its
// data, so mutations of a zip's contents (npz, libtorch archives) reach the parsers behind the
// loaders' CRC check instead of stopping at it. Leaves what it cannot follow as it is (the
// loaders then refuse it). Harness-only: never used by the loaders.
inline uint32_t rd_le(const std::string& b, size_t at, int n) {
  uint32_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | uint8_t(b[at + size_t(i)]);
  return v;
}
inline void wr_le32(std::string& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + size_t(i)] = char((v >> (8 * i)) & 0xff);
}
inline std::string fix_zip_crcs(std::string b) {
  std::map<std::string, uint32_t> crcs;
  size_t p = 0;
  while (p + 30 <= b.size() && rd_le(b, p, 4) == 0x04034b50u) {
    uint32_t method = rd_le(b, p + 8, 2), nlen = rd_le(b, p + 26, 2), xlen = rd_le(b, p + 28, 2);
    uint64_t csize = rd_le(b, p + 18, 4), usize = rd_le(b, p + 22, 4);
    size_t data = p + 30 + nlen + xlen;
    if (data > b.size()) break;
    if (csize == 0xffffffffu || usize == 0xffffffffu) {  // zip64: sizes in the extra field 0x0001
      bool found = false;
      for (size_t x = p + 30 + nlen; x + 4 <= p + 30 + nlen + xlen;) {
        uint32_t id = rd_le(b, x, 2), len = rd_le(b, x + 2, 2);
        if (id == 1 && len >= 16 && x + 20 <= b.size()) {
          usize = uint64_t(rd_le(b, x + 4, 4)) | (uint64_t(rd_le(b, x + 8, 4)) << 32);
          csize = uint64_t(rd_le(b, x + 12, 4)) | (uint64_t(rd_le(b, x + 16, 4)) << 32);
          found = true;
          break;
        }
        x += 4 + len;
      }
      if (!found) break;
    }
    if (csize > b.size() - data) break;
    uint32_t crc = 0;
    if (method == 0) {
      crc = uint32_t(crc32_z(0, reinterpret_cast<const Bytef*>(b.data() + data), size_t(csize)));
    } else if (method == 8 && usize <= 1032 * csize + 1024) {  // deflate's largest ratio: no huge buffers
      std::string out(size_t(usize), '\0');
      z_stream z{};
      if (inflateInit2(&z, -15) != Z_OK) break;
      z.next_in = reinterpret_cast<Bytef*>(&b[data]);
      z.avail_in = uInt(csize);
      z.next_out = reinterpret_cast<Bytef*>(out.data());
      z.avail_out = uInt(out.size());
      int rc = inflate(&z, Z_FINISH);
      inflateEnd(&z);
      if (rc != Z_STREAM_END) break;
      crc = uint32_t(crc32_z(0, reinterpret_cast<const Bytef*>(out.data()), out.size()));
    } else {
      break;
    }
    wr_le32(b, p + 14, crc);
    crcs[b.substr(p + 30, nlen)] = crc;
    p = data + size_t(csize);
  }
  for (size_t c = b.find("PK\x01\x02", p); c != std::string::npos && c + 46 <= b.size(); c = b.find("PK\x01\x02", c + 4)) {
    uint32_t nlen = rd_le(b, c + 28, 2);
    if (c + 46 + nlen > b.size()) break;
    auto it = crcs.find(b.substr(c + 46, nlen));
    if (it != crcs.end()) wr_le32(b, c + 16, it->second);
  }
  return b;
}

// Quiet logs (warnings about odd inputs are expected and would slow the run).
inline void quiet() { pd::set_log_level(pd::LogLevel::Error); pd::set_log_sink([](pd::LogLevel, const std::string&) {}); }

}  // namespace pd_fuzz

// Every target's LLVMFuzzerInitialize: quiet logs, then `extra` (e.g. torch::set_num_threads(1)).
#define PD_FUZZ_INITIALIZE(extra)                            \
  extern "C" int LLVMFuzzerInitialize(int*, char***) { \
    pd_fuzz::quiet();                                        \
    extra;                                                   \
    return 0;                                                \
  }

// Runs `body`; a std::exception is the loader refusing the input (the expected outcome for
// malformed input), so it is swallowed. Everything else propagates to libFuzzer.
#define PD_FUZZ_TRY(body)              \
  do {                                 \
    try {                              \
      body;                            \
    } catch (const std::exception&) { \
    }                                  \
  } while (0)
