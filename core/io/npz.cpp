#include "core/io/npz.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cstring>
#include <functional>
#include <sstream>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

namespace {

uint16_t rd16(const std::string& b, size_t at) {
  return static_cast<uint16_t>(static_cast<uint8_t>(b[at]) | (static_cast<uint8_t>(b[at + 1]) << 8));
}
uint32_t rd32(const std::string& b, size_t at) {
  return static_cast<uint32_t>(rd16(b, at)) | (static_cast<uint32_t>(rd16(b, at + 2)) << 16);
}
uint64_t rd64(const std::string& b, size_t at) {
  return static_cast<uint64_t>(rd32(b, at)) | (static_cast<uint64_t>(rd32(b, at + 4)) << 32);
}
void wr16(std::string& b, uint32_t v) {
  b.push_back(static_cast<char>(v & 0xff));
  b.push_back(static_cast<char>((v >> 8) & 0xff));
}
void wr32(std::string& b, uint32_t v) {
  wr16(b, v & 0xffff);
  wr16(b, v >> 16);
}

char type_kind(const std::string& dtype) { return dtype.size() >= 2 ? dtype[1] : '?'; }

int dtype_itemsize(const std::string& dtype) {
  if (dtype.size() < 3 || dtype.size() > 8) return 0;  // at most 6 digits: sizes beyond 999999 bytes are not dtypes
  int n = 0;
  for (size_t i = 2; i < dtype.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(dtype[i]))) return 0;
    n = n * 10 + (dtype[i] - '0');
  }
  if (type_kind(dtype) == 'U') n *= 4;
  return n;
}

std::string shape_to_string(const std::vector<int64_t>& shape) {
  std::ostringstream s;
  s << "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i) s << ", ";
    s << shape[i];
  }
  if (shape.size() == 1) s << ",";
  s << ")";
  return s.str();
}

// Extracts the value text of 'key' from a Python dict literal header.
std::string header_value(const std::string& header, const std::string& key, const std::string& where) {
  size_t k = header.find("'" + key + "'");
  if (k == std::string::npos) k = header.find("\"" + key + "\"");
  if (k == std::string::npos) throw_error(where, "npy header has no '" + key + "' (header: " + header + ")");
  size_t colon = header.find(':', k);
  if (colon == std::string::npos) throw_error(where, "malformed npy header: " + header);
  size_t v = colon + 1;
  while (v < header.size() && header[v] == ' ') ++v;
  if (v >= header.size()) throw_error(where, "malformed npy header: " + header);
  char c = header[v];
  size_t end;
  if (c == '\'' || c == '"') {
    end = header.find(c, v + 1);
    if (end == std::string::npos) throw_error(where, "malformed npy header: " + header);
    return header.substr(v, end - v + 1);
  }
  if (c == '(' || c == '[') {
    int depth = 0;
    for (end = v; end < header.size(); ++end) {
      if (header[end] == '(' || header[end] == '[') ++depth;
      if (header[end] == ')' || header[end] == ']') {
        if (--depth == 0) break;
      }
    }
    if (end >= header.size()) throw_error(where, "malformed npy header: " + header);
    return header.substr(v, end - v + 1);
  }
  end = header.find_first_of(",}", v);
  if (end == std::string::npos) end = header.size();
  std::string s = header.substr(v, end - v);
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

constexpr size_t kMaxDims = 32;  // numpy's own limit is 32 (64 since 2.0)

// Product of the dims times `itemsize` in bytes; false when it does not fit in 63 bits.
bool checked_nbytes(const std::vector<int64_t>& shape, int64_t itemsize, int64_t& numel, int64_t& nbytes) {
  numel = 1;
  for (int64_t d : shape)
    if (d < 0 || __builtin_mul_overflow(numel, d, &numel)) return false;
  return !__builtin_mul_overflow(numel, itemsize, &nbytes);
}

// Reorders Fortran-order bytes to C order (data holds exactly prod(shape) * itemsize bytes).
std::string fortran_to_c(const std::string& data, const std::vector<int64_t>& shape, int itemsize) {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  std::string out(data.size(), '\0');
  const size_t nd = std::min<size_t>(shape.size(), kMaxDims);
  int64_t idx[kMaxDims] = {}, fstride[kMaxDims];
  fstride[0] = 1;
  for (size_t i = 1; i < nd; ++i) fstride[i] = fstride[i - 1] * shape[i - 1];
  for (int64_t c = 0; c < n; ++c) {
    int64_t f = 0;
    for (size_t i = 0; i < nd; ++i) f += idx[i] * fstride[i];
    std::memcpy(&out[static_cast<size_t>(c) * itemsize], &data[static_cast<size_t>(f) * itemsize], itemsize);
    for (size_t i = nd; i-- > 0;) {
      if (++idx[i] < shape[i]) break;
      idx[i] = 0;
    }
  }
  return out;
}

template <class T>
T load_le(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return v;
}

}  // namespace

int64_t NpyArray::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

int NpyArray::itemsize() const { return dtype_itemsize(dtype); }

std::string NpyArray::shape_string() const { return shape_to_string(shape); }

double NpyArray::as_double(int64_t i) const {
  const char* p = data.data() + static_cast<size_t>(i) * itemsize();
  if (dtype == "<f4") return load_le<float>(p);
  if (dtype == "<f8") return load_le<double>(p);
  return static_cast<double>(as_int(i));
}

int64_t NpyArray::as_int(int64_t i) const {
  const char* p = data.data() + static_cast<size_t>(i) * itemsize();
  if (dtype == "<i8") return load_le<int64_t>(p);
  if (dtype == "<i4") return load_le<int32_t>(p);
  if (dtype == "<u4") return load_le<uint32_t>(p);
  if (dtype == "<u8") return static_cast<int64_t>(load_le<uint64_t>(p));
  if (dtype == "<i2") return load_le<int16_t>(p);
  if (dtype == "<u2") return load_le<uint16_t>(p);
  if (dtype == "|i1") return load_le<int8_t>(p);
  if (dtype == "|u1" || dtype == "|b1") return load_le<uint8_t>(p);
  if (dtype == "<f4") return static_cast<int64_t>(load_le<float>(p));
  if (dtype == "<f8") return static_cast<int64_t>(load_le<double>(p));
  throw_error("npy array", "unsupported dtype '" + dtype + "' for a numeric value");
}

namespace {
// Arrays built in code (not parsed) may carry fewer bytes than their shape says.
// An array of objects (kept as raw bytes, itemsize 0) holds no numbers, whatever its shape.
void check_array_bytes(const NpyArray& a) {
  if (a.itemsize() <= 0)
    throw_error("npy array " + a.shape_string() + " '" + a.dtype + "'", "not a numeric array (unsupported dtype)");
  int64_t n = 0, nbytes = 0;
  if (!checked_nbytes(a.shape, a.itemsize(), n, nbytes) || static_cast<uint64_t>(nbytes) > a.data.size())
    throw_error("npy array " + a.shape_string() + " '" + a.dtype + "'",
                "holds " + std::to_string(a.data.size()) + " bytes, fewer than its shape needs");
}
}  // namespace

std::vector<float> NpyArray::to_floats() const {
  check_array_bytes(*this);
  int64_t n = numel();
  std::vector<float> out(static_cast<size_t>(n));
  if (dtype == "<f4") {
    if (!out.empty()) std::memcpy(out.data(), data.data(), out.size() * 4);  // (0,): no pointers to copy
  } else {
    for (int64_t i = 0; i < n; ++i) out[i] = static_cast<float>(as_double(i));
  }
  return out;
}

std::vector<int64_t> NpyArray::to_ints() const {
  check_array_bytes(*this);
  int64_t n = numel();
  std::vector<int64_t> out(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) out[i] = as_int(i);
  return out;
}

NpyArray NpyArray::from_floats(const std::vector<float>& v, std::vector<int64_t> shape) {
  NpyArray a;
  a.dtype = "<f4";
  a.shape = std::move(shape);
  a.data.assign(reinterpret_cast<const char*>(v.data()), v.size() * 4);
  return a;
}
NpyArray NpyArray::from_doubles(const std::vector<double>& v, std::vector<int64_t> shape) {
  NpyArray a;
  a.dtype = "<f8";
  a.shape = std::move(shape);
  a.data.assign(reinterpret_cast<const char*>(v.data()), v.size() * 8);
  return a;
}
NpyArray NpyArray::from_ints(const std::vector<int64_t>& v, std::vector<int64_t> shape) {
  NpyArray a;
  a.dtype = "<i8";
  a.shape = std::move(shape);
  a.data.assign(reinterpret_cast<const char*>(v.data()), v.size() * 8);
  return a;
}
NpyArray NpyArray::from_int32(const std::vector<int32_t>& v, std::vector<int64_t> shape) {
  NpyArray a;
  a.dtype = "<i4";
  a.shape = std::move(shape);
  a.data.assign(reinterpret_cast<const char*>(v.data()), v.size() * 4);
  return a;
}

NpyArray parse_npy(const std::string& b, const std::string& where) {
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0) throw_error(where, "not a .npy array (bad magic)");
  int major = static_cast<uint8_t>(b[6]);
  size_t hlen, hstart;
  if (major == 1) {
    hlen = rd16(b, 8);
    hstart = 10;
  } else if (major == 2 || major == 3) {
    if (b.size() < 12) throw_error(where, "truncated .npy header");
    hlen = rd32(b, 8);
    hstart = 12;
  } else {
    throw_error(where, "unsupported .npy format version " + std::to_string(major));
  }
  if (hstart + hlen > b.size()) throw_error(where, "truncated .npy header");
  std::string header = b.substr(hstart, hlen);
  NpyArray a;
  std::string descr = header_value(header, "descr", where);
  if (descr.size() < 2 || (descr[0] != '\'' && descr[0] != '"'))
    throw_error(where, "structured dtype " + descr + " not supported (expected a plain numeric array)");
  a.dtype = descr.substr(1, descr.size() - 2);
  std::string fortran = header_value(header, "fortran_order", where);
  bool fortran_order = fortran == "True";
  std::string shape = header_value(header, "shape", where);
  if (shape.size() < 2 || shape.front() != '(') throw_error(where, "malformed npy shape " + shape);
  {
    std::string inner = shape.substr(1, shape.size() - 2);
    std::stringstream ss(inner);
    std::string tok;
    while (std::getline(ss, tok, ',')) {
      tok.erase(std::remove(tok.begin(), tok.end(), ' '), tok.end());
      while (!tok.empty() && (tok.back() == 'L')) tok.pop_back();
      if (tok.empty()) continue;
      size_t used = 0;
      try {
        a.shape.push_back(std::stoll(tok, &used));
      } catch (...) {
        throw_error(where, "malformed npy shape " + shape);
      }
      if (used != tok.size()) throw_error(where, "malformed npy shape " + shape + " (expected integer dims)");
      if (a.shape.back() < 0) throw_error(where, "negative dimension in npy shape " + shape);
    }
  }
  if (a.shape.size() > kMaxDims) throw_error(where, "npy shape " + shape + " has more than 32 dims");
  const size_t have = b.size() - (hstart + hlen);
  char kind = type_kind(a.dtype);
  if (kind == 'O') {  // pickled objects: raw bytes kept, never interpreted
    a.data = b.substr(hstart + hlen);
    return a;
  }
  int isz = a.itemsize();
  if (isz <= 0) throw_error(where, "unsupported dtype '" + a.dtype + "'");
  // The declared size is checked (overflow included) against the bytes present before
  // anything is allocated or reordered.
  int64_t count = 0, nbytes = 0;
  if (!checked_nbytes(a.shape, isz, count, nbytes))
    throw_error(where, "npy shape " + a.shape_string() + " of '" + a.dtype +
                           "' declares more elements than any file can hold (size overflows 64 bits)");
  const size_t need = static_cast<size_t>(nbytes);
  if (have < need)
    throw_error(where, "truncated .npy data: shape " + a.shape_string() + " of '" + a.dtype + "' needs " +
                           std::to_string(need) + " bytes, found " + std::to_string(have));
  a.data = b.substr(hstart + hlen, need);
  char order = a.dtype[0];
  if (order == '=') order = '<';
  if (order == '>' && isz > 1 && kind != 'S' && kind != 'V') {
    int unit = kind == 'U' ? 4 : (kind == 'c' ? isz / 2 : isz);
    for (size_t i = 0; i + unit <= a.data.size(); i += unit) std::reverse(a.data.begin() + i, a.data.begin() + i + unit);
    order = '<';
  }
  a.dtype[0] = isz == 1 ? '|' : (order == '>' ? '<' : order);
  if (fortran_order && a.shape.size() > 1) a.data = fortran_to_c(a.data, a.shape, isz);
  return a;
}

std::string serialize_npy(const NpyArray& a) {
  std::string header = "{'descr': '" + a.dtype + "', 'fortran_order': False, 'shape': " + a.shape_string() + ", }";
  size_t total = 10 + header.size() + 1;
  size_t padded = (total + 63) / 64 * 64;
  header.append(padded - total, ' ');
  header.push_back('\n');
  std::string out = "\x93NUMPY";
  out.push_back('\x01');
  out.push_back('\x00');
  wr16(out, static_cast<uint32_t>(header.size()));
  out += header;
  out += a.data;
  return out;
}

namespace {

// Walks the entries of a zip archive held in `b`, checking every declared size and
// offset against the bytes present and every entry's CRC; calls fn(name, entry_where,
// data, size) with the entry's uncompressed bytes (stored entries point into `b`).
// `kind` names the expected file type in errors ("an .npz archive").
void walk_zip(const std::string& b, const std::string& where, const std::string& kind,
              const std::function<void(const std::string&, const std::string&, const char*, size_t)>& fn) {
  // End of central directory: the last 0x06054b50 signature (a comment may follow).
  if (b.size() < 22) throw_error(where, "not " + kind + " (file too short: " + std::to_string(b.size()) + " bytes, truncated?)");
  size_t eocd = std::string::npos;
  size_t lo = b.size() >= 22 + 65535 ? b.size() - 22 - 65535 : 0;
  for (size_t p = b.size() - 22 + 1; p-- > lo;) {
    if (rd32(b, p) == 0x06054b50) {
      eocd = p;
      break;
    }
  }
  if (eocd == std::string::npos)
    throw_error(where, "not " + kind + " (no zip end-of-directory record: truncated or not a zip file)");
  uint64_t entries = rd16(b, eocd + 10);
  uint64_t cd_size = rd32(b, eocd + 12);
  uint64_t cd_off = rd32(b, eocd + 16);
  if ((entries == 0xffff || cd_off == 0xffffffffu || cd_size == 0xffffffffu) && eocd >= 20 &&
      rd32(b, eocd - 20) == 0x07064b50) {
    uint64_t z64 = rd64(b, eocd - 20 + 8);
    if (z64 > b.size() || b.size() - z64 < 56 || rd32(b, z64) != 0x06064b50) throw_error(where, "corrupt zip64 directory");
    entries = rd64(b, z64 + 32);
    cd_size = rd64(b, z64 + 40);
    cd_off = rd64(b, z64 + 48);
  }
  if (cd_off > b.size() || cd_size > b.size() - cd_off)
    throw_error(where, "truncated " + kind.substr(kind.find(' ') + 1) + " (central directory out of range)");
  if (entries > cd_size / 46)
    throw_error(where, "corrupt zip central directory (" + std::to_string(entries) + " entries declared in " +
                           std::to_string(cd_size) + " bytes)");
  size_t p = cd_off;
  for (uint64_t e = 0; e < entries; ++e) {
    if (p + 46 > b.size() || rd32(b, p) != 0x02014b50) throw_error(where, "corrupt zip central directory");
    uint16_t method = rd16(b, p + 10);
    uint32_t crc = rd32(b, p + 16);
    uint64_t csize = rd32(b, p + 20);
    uint64_t usize = rd32(b, p + 24);
    uint16_t nlen = rd16(b, p + 28), xlen = rd16(b, p + 30), clen = rd16(b, p + 32);
    uint64_t loff = rd32(b, p + 42);
    if (p + 46 + nlen + xlen + clen > b.size()) throw_error(where, "corrupt zip central directory");
    std::string name = b.substr(p + 46, nlen);
    // zip64 extra: present fields are those saturated in the header, in order.
    size_t x = p + 46 + nlen, xend = x + xlen;
    while (x + 4 <= xend) {
      uint16_t id = rd16(b, x), sz = rd16(b, x + 2);
      if (x + 4 + sz > xend) break;
      if (id == 0x0001) {
        size_t q = x + 4;
        if (usize == 0xffffffffu && q + 8 <= x + 4 + sz) usize = rd64(b, q), q += 8;
        if (csize == 0xffffffffu && q + 8 <= x + 4 + sz) csize = rd64(b, q), q += 8;
        if (loff == 0xffffffffu && q + 8 <= x + 4 + sz) loff = rd64(b, q), q += 8;
      }
      x += 4 + sz;
    }
    p += 46 + nlen + xlen + clen;
    std::string entry_where = where + ": entry '" + name + "'";
    if (loff > b.size() || b.size() - loff < 30 || rd32(b, loff) != 0x04034b50)
      throw_error(entry_where, "corrupt local zip header");
    size_t data_at = loff + 30 + rd16(b, loff + 26) + rd16(b, loff + 28);
    if (data_at > b.size() || csize > b.size() - data_at)
      throw_error(entry_where, "truncated data (needs " + std::to_string(csize) + " bytes)");
    std::string inflated;
    const char* data = b.data() + data_at;
    if (method == 0) {
      if (usize != csize) throw_error(entry_where, "corrupt zip entry (stored sizes differ)");
    } else if (method == 8) {
      // Deflate expands at most ~1032:1: a larger declared size is corrupt, and is refused
      // before the buffer is allocated. zlib's counters are 32-bit.
      if (usize > csize * 1032 + 1024 || usize > 0xffffffffu || csize > 0xffffffffu)
        throw_error(entry_where, "corrupt zip entry (declares " + std::to_string(usize) + " bytes from " +
                                     std::to_string(csize) + " compressed)");
      inflated.resize(usize);
      z_stream zs{};
      if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) throw_error(entry_where, "zlib init failed");
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
      zs.avail_in = static_cast<uInt>(csize);
      zs.next_out = reinterpret_cast<Bytef*>(inflated.data());
      zs.avail_out = static_cast<uInt>(usize);
      int rc = inflate(&zs, Z_FINISH);
      inflateEnd(&zs);
      if (rc != Z_STREAM_END || zs.total_out != usize) throw_error(entry_where, "corrupt deflate data");
      data = inflated.data();
    } else {
      throw_error(entry_where, "unsupported zip compression method " + std::to_string(method));
    }
    uint32_t got = static_cast<uint32_t>(crc32_z(0L, reinterpret_cast<const Bytef*>(data), static_cast<size_t>(usize)));
    if (got != crc) throw_error(entry_where, "CRC mismatch (corrupt file)");
    fn(name, entry_where, data, static_cast<size_t>(usize));
  }
}

}  // namespace

NpzArchive parse_npz(const std::string& b, const std::string& where) {
  NpzArchive out;
  walk_zip(b, where, "an .npz archive", [&](const std::string& name, const std::string& entry_where, const char* data, size_t n) {
    std::string key = name;
    if (key.size() > 4 && key.compare(key.size() - 4, 4, ".npy") == 0) key.resize(key.size() - 4);
    out[key] = parse_npy(std::string(data, n), entry_where);
  });
  return out;
}

void check_zip(const std::string& bytes, const std::string& where, const std::string& kind) {
  walk_zip(bytes, where, kind, [](const std::string&, const std::string&, const char*, size_t) {});
}

std::string serialize_npz(const NpzArchive& arrays) {
  std::map<std::string, std::string> entries;
  for (const auto& [key, arr] : arrays) entries[key + ".npy"] = serialize_npy(arr);
  return serialize_zip(entries);
}

std::string serialize_zip(const std::map<std::string, std::string>& entries) {
  const uint16_t kTime = 0, kDate = (0 << 9) | (1 << 5) | 1;  // 1980-01-01 00:00:00
  std::string out, cd;
  uint16_t count = 0;
  for (const auto& [name, bytes] : entries) {
    if (bytes.size() >= 0xffffffffu || out.size() >= 0xffffffffu) throw_error(name, "entry too large for the zip writer (4 GiB)");
    uint32_t crc = static_cast<uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
    uint32_t offset = static_cast<uint32_t>(out.size());
    wr32(out, 0x04034b50);
    wr16(out, 20);
    wr16(out, 0);
    wr16(out, 0);
    wr16(out, kTime);
    wr16(out, kDate);
    wr32(out, crc);
    wr32(out, static_cast<uint32_t>(bytes.size()));
    wr32(out, static_cast<uint32_t>(bytes.size()));
    wr16(out, static_cast<uint32_t>(name.size()));
    wr16(out, 0);
    out += name;
    out += bytes;
    wr32(cd, 0x02014b50);
    wr16(cd, 20);
    wr16(cd, 20);
    wr16(cd, 0);
    wr16(cd, 0);
    wr16(cd, kTime);
    wr16(cd, kDate);
    wr32(cd, crc);
    wr32(cd, static_cast<uint32_t>(bytes.size()));
    wr32(cd, static_cast<uint32_t>(bytes.size()));
    wr16(cd, static_cast<uint32_t>(name.size()));
    wr16(cd, 0);
    wr16(cd, 0);
    wr16(cd, 0);
    wr16(cd, 0);
    wr32(cd, 0);
    wr32(cd, offset);
    cd += name;
    ++count;
  }
  uint32_t cd_off = static_cast<uint32_t>(out.size());
  out += cd;
  wr32(out, 0x06054b50);
  wr16(out, 0);
  wr16(out, 0);
  wr16(out, count);
  wr16(out, count);
  wr32(out, static_cast<uint32_t>(cd.size()));
  wr32(out, cd_off);
  wr16(out, 0);
  return out;
}

NpzArchive read_npz(const std::string& path) { return parse_npz(read_file(path), path); }
void write_npz(const std::string& path, const NpzArchive& arrays) { write_file_atomic(path, serialize_npz(arrays)); }
NpyArray read_npy(const std::string& path) { return parse_npy(read_file(path), path); }
void write_npy(const std::string& path, const NpyArray& array) { write_file_atomic(path, serialize_npy(array)); }

}  // namespace pd
