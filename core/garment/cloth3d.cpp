#include "core/garment/cloth3d.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#ifdef POINTDRAPE_HAVE_MATIO
#include <matio.h>
#include <zlib.h>
#endif

#include "core/garment/dataset_io.h"
#include "core/garment/garment_mesh.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/log.h"

namespace pd {
namespace fs = std::filesystem;

namespace {

float half_to_float(uint16_t h) {
  const uint32_t sign = (h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1f, mant = h & 0x3ff;
  uint32_t bits;
  if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal
      exp = 127 - 15 + 1;
      while (!(mant & 0x400)) {
        mant <<= 1;
        --exp;
      }
      mant &= 0x3ff;
      bits = sign | (exp << 23) | (mant << 13);
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | (mant << 13);
  } else {
    bits = sign | ((exp - 15 + 127) << 23) | (mant << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t float_to_half(float f) {
  uint32_t x;
  std::memcpy(&x, &f, 4);
  const uint16_t sign = static_cast<uint16_t>((x >> 16) & 0x8000u);
  int exp = static_cast<int>((x >> 23) & 0xff) - 127 + 15;
  uint32_t mant = x & 0x7fffff;
  if (((x >> 23) & 0xff) == 0xff) return sign | 0x7c00 | (mant ? 0x200 : 0);
  if (exp >= 31) return sign | 0x7c00;
  if (exp <= 0) {
    if (exp < -10) return sign;
    mant |= 0x800000;
    int shift = 14 - exp;
    uint32_t h = mant >> shift;
    if ((mant >> (shift - 1)) & 1) ++h;
    return sign | static_cast<uint16_t>(h);
  }
  uint32_t h = (static_cast<uint32_t>(exp) << 10) | (mant >> 13);
  if (mant & 0x1000) ++h;  // round half up
  return sign | static_cast<uint16_t>(h);
}

bool ends_with(const std::string& s, const std::string& e) {
  return s.size() >= e.size() && std::equal(e.rbegin(), e.rend(), s.rbegin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
         });
}

}  // namespace

PointCache read_point_cache(const std::string& path) {
  const bool half = ends_with(path, ".pc16");
  if (!half && !ends_with(path, ".pc2")) throw_error(path, "expected a .pc16 or .pc2 file");
  std::string bytes = read_file(path);
  if (bytes.size() < 32) throw_error(path, "truncated header (" + std::to_string(bytes.size()) + " bytes, expected 32)");
  if (std::memcmp(bytes.data(), "POINTCACHE2\0", 12) != 0) throw_error(path, "bad signature (expected \"POINTCACHE2\")");
  PointCache pc;
  int32_t version, np, ns;
  std::memcpy(&version, bytes.data() + 12, 4);
  std::memcpy(&np, bytes.data() + 16, 4);
  std::memcpy(&pc.start, bytes.data() + 20, 4);
  std::memcpy(&pc.rate, bytes.data() + 24, 4);
  std::memcpy(&ns, bytes.data() + 28, 4);
  if (np <= 0 || ns < 0 || np > 50000000 || ns > 10000000)
    throw_error(path, "implausible header: points " + std::to_string(np) + ", samples " + std::to_string(ns));
  const size_t width = half ? 2 : 4;
  const size_t need = 32 + static_cast<size_t>(np) * ns * 3 * width;
  if (bytes.size() < need)
    throw_error(path, "truncated: " + std::to_string(bytes.size()) + " bytes, header says " + std::to_string(ns) +
                          " frames x " + std::to_string(np) + " points = " + std::to_string(need) + " bytes");
  pc.num_points = np;
  pc.num_frames = ns;
  const size_t n = static_cast<size_t>(np) * ns * 3;
  pc.xyz.resize(n);
  const char* d = bytes.data() + 32;
  if (half) {
    for (size_t i = 0; i < n; ++i) {
      uint16_t h;
      std::memcpy(&h, d + 2 * i, 2);
      pc.xyz[i] = half_to_float(h);
    }
  } else {
    if (n > 0) std::memcpy(pc.xyz.data(), d, n * 4);  // a cache of 0 frames has no pointers to copy
  }
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(pc.xyz[i]))
      throw_error(path, "frame " + std::to_string(i / (3 * static_cast<size_t>(np))) + ", point " +
                            std::to_string(i / 3 % static_cast<size_t>(np)) + ": NaN or infinite coordinate");
  return pc;
}

void write_point_cache(const std::string& path, const PointCache& pc) {
  const bool half = ends_with(path, ".pc16");
  if (pc.xyz.size() != static_cast<size_t>(pc.num_points) * pc.num_frames * 3)
    throw_error("write_point_cache " + path, "xyz size does not match points x frames x 3");
  std::string b("POINTCACHE2\0", 12);
  int32_t version = 1, np = pc.num_points, ns = pc.num_frames;
  b.append(reinterpret_cast<const char*>(&version), 4);
  b.append(reinterpret_cast<const char*>(&np), 4);
  b.append(reinterpret_cast<const char*>(&pc.start), 4);
  b.append(reinterpret_cast<const char*>(&pc.rate), 4);
  b.append(reinterpret_cast<const char*>(&ns), 4);
  for (float v : pc.xyz) {
    if (half) {
      uint16_t h = float_to_half(v);
      b.append(reinterpret_cast<const char*>(&h), 2);
    } else {
      b.append(reinterpret_cast<const char*>(&v), 4);
    }
  }
  write_file_atomic(path, b);
}

#ifdef POINTDRAPE_HAVE_MATIO
bool have_matio() { return true; }

namespace {
struct MatFile {
  mat_t* m = nullptr;
  MatFile() = default;
  MatFile(const MatFile&) = delete;
  MatFile& operator=(const MatFile&) = delete;
  ~MatFile() {
    if (m) Mat_Close(m);
  }
};
// Owns one variable. Movable, not copyable: the top-level fields are kept in a vector, whose growth
// copied the raw pointer and freed it with the old element (a use after free, then a double free,
// for a file whose fields are top-level variables: found under ASan).
struct MatVar {
  matvar_t* v = nullptr;
  MatVar() = default;
  MatVar(const MatVar&) = delete;
  MatVar& operator=(const MatVar&) = delete;
  MatVar(MatVar&& o) noexcept : v(o.v) { o.v = nullptr; }
  ~MatVar() {
    if (v) Mat_VarFree(v);
  }
};

std::vector<double> numeric(const matvar_t* v, const std::string& where) {
  if (!v) throw_error(where, "missing");
  if (v->isComplex) throw_error(where, "complex arrays are not supported");
  size_t n = 1;
  for (int k = 0; k < v->rank; ++k)
    if (__builtin_mul_overflow(n, v->dims[k], &n)) throw_error(where, "array size overflows");
  if (n == 0) return {};
  // The class first, then the data's size against the dims, and only then the copy's allocation
  // (a sparse array, whose dims the file walk does not bound, declaring 1e9 elements took over a
  // second to allocate before the class was refused).
  const bool is_numeric = v->class_type >= MAT_C_DOUBLE && v->class_type <= MAT_C_UINT64;
  if (!is_numeric)
    throw_error(where, "expected a numeric array (class " + std::to_string(static_cast<int>(v->class_type)) + ")");
  // matio allocated and read the data: its size must hold the declared dims.
  if (v->data_size <= 0 || v->nbytes / static_cast<size_t>(v->data_size) < n)
    throw_error(where, "truncated array (dims " + std::to_string(n) + " elements, data " + std::to_string(v->nbytes) +
                           " bytes)");
  std::vector<double> out(n);
  if (!v->data) throw_error(where, "no data");
  switch (v->class_type) {
#define PD_CASE(C, T) \
  case C:             \
    for (size_t i = 0; i < n; ++i) out[i] = static_cast<double>(static_cast<const T*>(v->data)[i]); \
    break;
    PD_CASE(MAT_C_DOUBLE, double)
    PD_CASE(MAT_C_SINGLE, float)
    PD_CASE(MAT_C_INT8, int8_t)
    PD_CASE(MAT_C_UINT8, uint8_t)
    PD_CASE(MAT_C_INT16, int16_t)
    PD_CASE(MAT_C_UINT16, uint16_t)
    PD_CASE(MAT_C_INT32, int32_t)
    PD_CASE(MAT_C_UINT32, uint32_t)
    PD_CASE(MAT_C_INT64, int64_t)
    PD_CASE(MAT_C_UINT64, uint64_t)
#undef PD_CASE
    default:
      throw_error(where, "expected a numeric array (class " + std::to_string(static_cast<int>(v->class_type)) + ")");
  }
  for (size_t i = 0; i < n; ++i)
    if (!std::isfinite(out[i])) throw_error(where, "value " + std::to_string(i) + " is NaN or infinite");
  return out;
}

std::string dims_string(const matvar_t* v) {
  std::string s = "(";
  for (int k = 0; k < v->rank; ++k) s += (k ? ", " : "") + std::to_string(v->dims[k]);
  return s + ")";
}
}  // namespace

namespace {
// The MATLAB v5 elements, walked before matio reads any (matio allocates what a header declares
// before it reads the data: a 2 KB file declaring 3 GB of dims took seconds to fail, and a field
// nested in a struct declaring dims of 1.5 TB of doubles went to malloc). Every element, at the top
// level and inside struct and cell arrays, must fit in its parent; an array's flags, dims and name
// subelements must fit in the array; the product of its dims (times the number of fields of a struct)
// must not exceed the array's byte count, as each element takes at least one byte (a struct field or
// a cell at least an 8-byte tag). A compressed element (miCOMPRESSED) is inflated, up to a limit, and
// its content walked the same way. Sparse and object arrays: their size is not the dims' product,
// matio's own checks apply. "" when all fits, else what does not.
class Mat5Walker {
 public:
  explicit Mat5Walker(bool swap) : swap_(swap) {}  // swap: a big-endian file ("MI")
  std::string problem;

  // The elements in b[p, end), `where` says where b came from (the file, or an inflated element).
  void elements(const std::string& b, size_t p, size_t end, const std::string& where, int depth) {
    while (problem.empty() && p + 8 <= end) {
      const uint32_t type = u32(b, p), n = u32(b, p + 4);
      if (type >> 16) {  // a small data element (its data in the tag): nothing to bound
        p += 8;
        continue;
      }
      if (n > end - p - 8)
        return fail("element" + at(where, p) + " declares " + std::to_string(n) + " bytes, more than the " +
                    std::to_string(end - p - 8) + " its container holds");
      if (type == 14) matrix(b, p + 8, p + 8 + n, "array" + at(where, p), depth);
      if (type == 15) compressed(b, p + 8, n, where, p, depth);
      p += 8 + n;
      if (type != 15) p = std::min(end, p + (8 - p % 8) % 8);  // uncompressed elements are padded to 8 bytes
    }
  }

 private:
  static constexpr int kMaxDepth = 32;
  static constexpr size_t kMaxInflated = size_t(256) << 20;

  bool swap_;
  uint32_t u32(const std::string& b, size_t at) const {
    uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return swap_ ? __builtin_bswap32(v) : v;
  }
  // " at byte P", and " (in <container>)" inside one.
  static std::string at(const std::string& where, size_t p) {
    return " at byte " + std::to_string(p) + (where.empty() ? "" : " (in " + where + ")");
  }
  void fail(const std::string& what) {
    if (problem.empty()) problem = what;
  }

  // One subelement of an array's content [q, e): its type, its data, and the next one's offset.
  struct Sub {
    uint32_t type = 0;
    size_t data = 0, bytes = 0, next = 0;
  };
  bool sub(const std::string& b, size_t q, size_t e, const std::string& what, const std::string& where, Sub& s) {
    if (q + 8 > e) {
      fail(where + ": no room for its " + what);
      return false;
    }
    const uint32_t t = u32(b, q), m = u32(b, q + 4);
    if (t >> 16) {  // small format: type in the low 16 bits, size in the high 16, data in the next 4 bytes
      s = {t & 0xffffu, q + 4, t >> 16, q + 8};
      if (s.bytes > 4) {
        fail(where + ": its " + what + " declares " + std::to_string(s.bytes) + " bytes in a small element");
        return false;
      }
      return true;
    }
    if (m > e - q - 8) {
      fail(where + " declares a " + std::to_string(m) + "-byte subelement (its " + what + ") in " +
           std::to_string(e - q - 8) + " bytes");
      return false;
    }
    s = {t, q + 8, m, std::min(e, q + 8 + (static_cast<size_t>(m) + 7) / 8 * 8)};
    return true;
  }

  // The content [c, e) of a miMATRIX element.
  void matrix(const std::string& b, size_t c, size_t e, const std::string& where, int depth) {
    if (depth > kMaxDepth) return fail(where + ": arrays nested more than " + std::to_string(kMaxDepth) + " deep");
    Sub flags, dims, name;
    if (!sub(b, c, e, "array flags", where, flags) || !sub(b, flags.next, e, "dims", where, dims) ||
        !sub(b, dims.next, e, "name", where, name))
      return;
    // matio reads the flags as a fixed 16 bytes (the tag, then 8 bytes) and the dims tag right
    // behind them, whatever the flags' tag declares: a file whose flags declared 136 bytes was
    // walked here with other dims than matio read (1.5e13 struct fields went to calloc). So the
    // flags must be what every writer writes: 8 bytes of miUINT32 in a full tag; the dims a full
    // miINT32 element.
    if (flags.type != 6 || flags.bytes != 8)  // (a small element holds at most 4 bytes)
      return fail(where + ": its array flags are " + std::to_string(flags.bytes) + " bytes of type " +
                  std::to_string(flags.type) + " (expected 8 bytes of miUINT32)");
    // matio takes bytes / 4 dims and skips 4 bytes of padding after an odd number of them, so a
    // byte count that is no multiple of 4 (9: 2 dims read, the name looked for 8 bytes early) would
    // again have it read other elements than the walk.
    if (dims.type != 5 || dims.data != flags.next + 8 || dims.bytes % 4 != 0 || dims.bytes < 8)
      return fail(where + ": its dims are " + std::to_string(dims.bytes) + " bytes of type " + std::to_string(dims.type) +
                  " (expected two or more miINT32 in a full element)");
    const uint32_t cls = u32(b, flags.data) & 0xffu;
    if (cls == 3) return;  // object: not sized by the dims; matio's own checks apply
    if (cls == 5) {
      // Sparse: not sized by the dims, but matio allocates what the row indices', column indices'
      // and values' tags declare (a 1.5 KB file declaring 2.4 GB of them went to malloc), so each
      // must fit in the array, as a real or imaginary part does below.
      Sub ir, jc, pr;
      if (sub(b, name.next, e, "row indices", where, ir) && sub(b, ir.next, e, "column indices", where, jc) &&
          sub(b, jc.next, e, "values", where, pr) && (u32(b, flags.data) & 0x800u) && pr.next + 8 <= e)
        sub(b, pr.next, e, "imaginary values", where, pr);
      return;
    }
    const size_t room = e - c;
    size_t count = 1;
    std::string shape = "(";
    for (size_t k = 0; k + 4 <= dims.bytes; k += 4) {
      const uint32_t d = u32(b, dims.data + k);  // matio reads the dims as unsigned
      shape += (k ? ", " : "") + std::to_string(d);
      if (__builtin_mul_overflow(count, static_cast<size_t>(d), &count)) count = SIZE_MAX;
    }
    shape += ")";
    size_t q = name.next;
    size_t fields = 1;
    if (cls == 2) {  // struct: the field name length, the field names, then count x fields arrays
      // As matio reads them: the name length a small miINT32 element (matio takes the tag's second
      // word as the length), the names one miINT8 element of whole names.
      Sub len, names;
      if (!sub(b, q, e, "field name length", where, len) || !sub(b, len.next, e, "field names", where, names)) return;
      if (len.type != 5 || len.bytes != 4 || len.data != q + 4)
        return fail(where + ": its field name length is " + std::to_string(len.bytes) + " bytes of type " +
                    std::to_string(len.type) + " (expected a small miINT32 element)");
      const uint32_t l = u32(b, len.data);
      if (l == 0 || names.type != 1 || names.bytes % l != 0)
        return fail(where + ": its field names are " + std::to_string(names.bytes) + " bytes of type " +
                    std::to_string(names.type) + " for names of " + std::to_string(l) +
                    " bytes (expected miINT8, a whole number of names)");
      fields = names.bytes / l;
      q = names.next;
    }
    size_t total = count;
    if (__builtin_mul_overflow(count, fields, &total)) total = SIZE_MAX;
    const size_t per = cls == 1 || cls == 2 ? 8 : 1;  // cells and fields are elements (8-byte tags), else >= 1 byte
    if (total > room / per)
      return fail(where + " declares dims " + shape + (cls == 2 ? " x " + std::to_string(fields) + " fields" : "") +
                  " in " + std::to_string(room) + " bytes");
    if (cls == 1 || cls == 2) return members(b, q, e, total, cls == 2 ? "field" : "cell", where, depth + 1);
    // Numeric and character arrays: the real part's data, and the imaginary part's when the flags
    // say complex, must fit in the array too (matio allocates what the data's tag declares: a 1 x 6
    // char array declaring 822083590 bytes of UTF-8 in a 56-byte array took 11 s under ASan).
    Sub data;
    if (q + 8 <= e && sub(b, q, e, "real part", where, data) && (u32(b, flags.data) & 0x800u) && data.next + 8 <= e)
      sub(b, data.next, e, "imaginary part", where, data);
  }

  // The `count` cells or struct fields of an array, from b[q] on: matio reads that many miMATRIX
  // elements one after another whatever the array's own byte count says (a struct declaring 98
  // bytes, its 5 fields behind it, had matio read a field declaring 2.4 GB of int16 that the walk
  // of the 98 bytes never saw), so all of them must lie in [q, e).
  void members(const std::string& b, size_t q, size_t e, size_t count, const char* what, const std::string& where,
               int depth) {
    for (size_t k = 0; k < count && problem.empty(); ++k) {
      if (q + 8 > e)
        return fail(where + " declares " + std::to_string(count) + " " + what + "s and holds " + std::to_string(k));
      const uint32_t type = u32(b, q), n = u32(b, q + 4);
      if (type != 14)
        return fail(where + ": its " + what + " " + std::to_string(k) + " is an element of type " +
                    std::to_string(type) + " (expected an array, miMATRIX)");
      if (n > e - q - 8)
        return fail(where + ": its " + what + " " + std::to_string(k) + " declares " + std::to_string(n) +
                    " bytes, more than the " + std::to_string(e - q - 8) + " left in it");
      if (n > 0) matrix(b, q + 8, q + 8 + n, what + std::string(" ") + std::to_string(k) + at(where, q), depth);
      q = std::min(e, q + 8 + (static_cast<size_t>(n) + 7) / 8 * 8);
    }
  }

  // A miCOMPRESSED element of n bytes at b[c]: zlib data of one or more elements.
  void compressed(const std::string& b, size_t c, size_t n, const std::string& where, size_t p, int depth) {
    if (depth > kMaxDepth) return fail(where + ": compressed elements nested more than " + std::to_string(kMaxDepth) + " deep");
    std::string out;
    z_stream z{};
    if (inflateInit(&z) != Z_OK) return fail("zlib: cannot start inflating");
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(b.data() + c));
    z.avail_in = static_cast<uInt>(n);
    int rc = Z_OK;
    char buf[16384];
    while (rc == Z_OK) {
      z.next_out = reinterpret_cast<Bytef*>(buf);
      z.avail_out = sizeof buf;
      rc = inflate(&z, Z_NO_FLUSH);
      out.append(buf, sizeof buf - z.avail_out);
      if (out.size() > kMaxInflated) {
        inflateEnd(&z);
        return fail("compressed element" + at(where, p) + " inflates to over " + std::to_string(kMaxInflated >> 20) +
                    " MiB");
      }
      if (rc == Z_BUF_ERROR && z.avail_in == 0) break;  // truncated: walk what inflated (matio fails on the rest)
      if (rc == Z_BUF_ERROR) rc = Z_OK;
    }
    inflateEnd(&z);
    elements(out, 0, out.size(), "compressed element" + at(where, p), depth + 1);
  }
};

// A file without a v5 header is read by matio as MATLAB v4: records of a 20-byte header (type,
// rows, columns, imaginary flag, name length: int32), the name, then the data. matio allocates the
// name's length before reading it (a 174-byte file declaring a 775 MB name took over a second under
// ASan): the name and the data must fit in the file. The header is read as matio reads it: the
// type word is byte-swapped when it is negative or above 4052, but the byte order of the rest is
// the one its M digit names (0 little-endian, 1 big-endian), not the one the type needed (a
// 133-byte file whose big-endian type says "little-endian" had its name length, 89 read as
// 1493172224, allocated: 15 s under ASan). A record matio refuses ends the walk (matio stops there).
std::string mat4_problem(const std::string& b) {
  constexpr bool host_little = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
  for (size_t p = 0; p + 20 <= b.size();) {
    uint32_t h[5];
    std::memcpy(h, b.data() + p, sizeof h);
    int32_t type = static_cast<int32_t>(h[0]);
    if (type < 0 || type > 4052) {
      type = static_cast<int32_t>(__builtin_bswap32(h[0]));
      if (type > 4052) return "";
    }
    if (type < 0) return "";
    const int M = type / 1000, O = (type / 100) % 10, P = (type / 10) % 10, T = type % 10;
    if (M > 1 || O != 0 || P > 5 || T > 2) return "";
    const bool swap = (M == 0) != host_little;
    auto word = [&](int k) { return swap ? __builtin_bswap32(h[k]) : h[k]; };
    const uint32_t rows = word(1), cols = word(2), name_len = word(4);
    const bool complex = h[3] != 0;  // matio reads the flag in the host's order: any non-zero word
    if (static_cast<int32_t>(name_len) < 1) return "";
    const size_t left = b.size() - p - 20;
    if (name_len > left)
      return "MATLAB v4 record at byte " + std::to_string(p) + " declares a " + std::to_string(name_len) +
             "-byte name in " + std::to_string(left) + " bytes";
    static const size_t kElementBytes[6] = {8, 4, 4, 2, 2, 1};  // the P digit: double, single, int32, int16, uint16, uint8
    size_t bytes = kElementBytes[P];
    if (__builtin_mul_overflow(bytes, static_cast<size_t>(rows), &bytes) ||
        __builtin_mul_overflow(bytes, static_cast<size_t>(cols), &bytes) ||
        __builtin_mul_overflow(bytes, static_cast<size_t>(complex ? 2 : 1), &bytes) || bytes > left - name_len)
      return "MATLAB v4 record at byte " + std::to_string(p) + " declares " + std::to_string(rows) + " x " +
             std::to_string(cols) + (complex ? " complex" : "") + " values in " + std::to_string(left - name_len) +
             " bytes";
    p += 20 + name_len + bytes;
  }
  return "";
}

// What matio would be asked to allocate beyond the file, walked before matio opens it: v5 files
// (either byte order) element by element; v7.3 files (HDF5) are left to HDF5 and matio; anything
// else as matio reads it, v4 records.
std::string mat_problem(const std::string& b) {
  if (b.size() >= 128 && ((b[126] == 'I' && b[127] == 'M') || (b[126] == 'M' && b[127] == 'I'))) {
    const bool swap = b[126] == 'M';
    const unsigned version = swap ? (static_cast<unsigned char>(b[124]) << 8) | static_cast<unsigned char>(b[125])
                                  : (static_cast<unsigned char>(b[125]) << 8) | static_cast<unsigned char>(b[124]);
    if (version == 0x0200) return "";
    if (version == 0x0100) {
      Mat5Walker w(swap);
      w.elements(b, 128, b.size(), "", 0);
      return w.problem;
    }
  }
  return mat4_problem(b);
}
}  // namespace

Cloth3dInfo read_cloth3d_info(const std::string& path) {
  if (!fs::exists(path)) throw_error(path, "file not found");
  if (fs::is_directory(path)) throw_error(path, "is a directory (expected a MATLAB .mat file)");
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw_error(path, "cannot read the file size: " + ec.message());
  if (size == 0) throw_error(path, "the file is empty (0 bytes; expected a MATLAB .mat file with poses, shape, trans, outfit)");
  // A MATLAB v5 file starts with a 128-byte header (v7.3 files are HDF5 with the same header).
  if (size < 128) throw_error(path, "not a readable MATLAB .mat file (" + std::to_string(size) + " bytes, shorter than the 128-byte header)");
  if (const std::string bad = mat_problem(read_file(path)); !bad.empty())
    throw_error(path, "corrupt MATLAB .mat file (" + bad + ")");
  MatFile f;
  f.m = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (!f.m) throw_error(path, "not a readable MATLAB .mat file");
  {
    // A file matio opens but in which it finds no variable at all is not a CLOTH3D info.mat.
    MatVar first;
    first.v = Mat_VarReadNextInfo(f.m);
    if (!first.v) throw_error(path, "not a readable MATLAB .mat file (no variables found: corrupt or truncated)");
    Mat_Rewind(f.m);
  }
  MatVar info;
  info.v = Mat_VarRead(f.m, "info");
  // Fields either inside a struct "info" or as top-level variables.
  std::vector<MatVar> top;
  auto field = [&](const char* name) -> matvar_t* {
    if (info.v && info.v->class_type == MAT_C_STRUCT) return Mat_VarGetStructFieldByName(info.v, name, 0);
    top.emplace_back();
    Mat_Rewind(f.m);
    top.back().v = Mat_VarRead(f.m, name);
    return top.back().v;
  };
  Cloth3dInfo out;
  matvar_t* poses = field("poses");
  if (!poses) throw_error(path, "field 'poses' missing (expected a 72 x F array)");
  std::vector<double> p = numeric(poses, path + ": field 'poses'");
  if (poses->rank != 2 || (poses->dims[0] != 72 && poses->dims[1] != 72))
    throw_error(path + ": field 'poses'", "expected shape (72, F), got " + dims_string(poses));
  const bool rows72 = poses->dims[0] == 72;
  out.num_frames = static_cast<int>(rows72 ? poses->dims[1] : poses->dims[0]);
  out.poses.resize(static_cast<size_t>(out.num_frames) * 72);
  for (int fr = 0; fr < out.num_frames; ++fr)
    for (int k = 0; k < 72; ++k)  // column-major storage
      out.poses[fr * 72 + k] = static_cast<float>(rows72 ? p[k + 72 * fr] : p[fr + out.num_frames * k]);
  matvar_t* shape = field("shape");
  if (!shape) throw_error(path, "field 'shape' missing (expected 10 betas)");
  std::vector<double> s = numeric(shape, path + ": field 'shape'");
  if (s.size() < 10) throw_error(path + ": field 'shape'", "expected 10 values, got " + std::to_string(s.size()));
  for (int k = 0; k < 10; ++k) out.shape.push_back(static_cast<float>(s[k]));
  matvar_t* trans = field("trans");
  if (!trans) throw_error(path, "field 'trans' missing (expected a 3 x F array)");
  std::vector<double> t = numeric(trans, path + ": field 'trans'");
  if (t.size() != static_cast<size_t>(3) * out.num_frames)
    throw_error(path + ": field 'trans'", "expected shape (3, " + std::to_string(out.num_frames) + "), got " + dims_string(trans));
  const bool rows3 = trans->dims[0] == 3;
  out.trans.resize(t.size());
  for (int fr = 0; fr < out.num_frames; ++fr)
    for (int k = 0; k < 3; ++k) out.trans[fr * 3 + k] = static_cast<float>(rows3 ? t[k + 3 * fr] : t[fr + out.num_frames * k]);
  if (matvar_t* g = field("gender")) {
    std::vector<double> gv = numeric(g, path + ": field 'gender'");
    // CLOTH3D writes 0 (female) or 1 (male); anything else (a NaN, 1e300: converting those to int
    // is undefined behaviour, as the fuzzer found) is a corrupt file.
    if (!gv.empty()) {
      if (gv[0] != 0.0 && gv[0] != 1.0) {
        char got[32];
        std::snprintf(got, sizeof got, "%.6g", gv[0]);
        throw_error(path + ": field 'gender'", std::string("expected 0 (female) or 1 (male), got ") + got);
      }
      out.gender = static_cast<int>(gv[0]);
    }
  }
  matvar_t* outfit = field("outfit");
  if (!outfit || outfit->class_type != MAT_C_STRUCT) throw_error(path, "field 'outfit' missing or not a struct of garments");
  const unsigned nf = Mat_VarGetNumberOfFields(outfit);
  char* const* names = Mat_VarGetStructFieldnames(outfit);
  for (unsigned k = 0; k < nf; ++k) out.garments.push_back(names[k]);
  if (out.garments.empty()) throw_error(path + ": field 'outfit'", "no garments");
  return out;
}

void write_cloth3d_info(const std::string& path, const Cloth3dInfo& in) {
  fs::create_directories(fs::path(path).parent_path().empty() ? "." : fs::path(path).parent_path());
  const std::string tmp = path + ".tmp";
  mat_t* m = Mat_CreateVer(tmp.c_str(), nullptr, MAT_FT_MAT5);
  if (!m) throw_error(tmp, "cannot create .mat file");
  std::vector<double> poses(in.poses.size()), trans(in.trans.size()), shape(in.shape.begin(), in.shape.end());
  for (int fr = 0; fr < in.num_frames; ++fr) {
    for (int k = 0; k < 72; ++k) poses[k + 72 * fr] = in.poses[fr * 72 + k];
    for (int k = 0; k < 3; ++k) trans[k + 3 * fr] = in.trans[fr * 3 + k];
  }
  double gender = in.gender;
  size_t d_pose[2] = {72, static_cast<size_t>(in.num_frames)}, d_trans[2] = {3, static_cast<size_t>(in.num_frames)},
         d_shape[2] = {shape.size(), 1}, d_one[2] = {1, 1};
  const char* fields[] = {"poses", "shape", "trans", "gender", "outfit"};
  matvar_t* st = Mat_VarCreateStruct("info", 2, d_one, fields, 5);
  Mat_VarSetStructFieldByName(st, "poses", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d_pose, poses.data(), 0));
  Mat_VarSetStructFieldByName(st, "shape", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d_shape, shape.data(), 0));
  Mat_VarSetStructFieldByName(st, "trans", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d_trans, trans.data(), 0));
  Mat_VarSetStructFieldByName(st, "gender", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d_one, &gender, 0));
  std::vector<const char*> gn;
  for (const auto& g : in.garments) gn.push_back(g.c_str());
  matvar_t* outfit = Mat_VarCreateStruct(nullptr, 2, d_one, gn.data(), static_cast<unsigned>(gn.size()));
  const char* gf[] = {"fabric"};
  for (const auto& g : in.garments) {
    matvar_t* gs = Mat_VarCreateStruct(nullptr, 2, d_one, gf, 1);
    const char* fabric = "cotton";
    size_t d_str[2] = {1, std::strlen(fabric)};
    Mat_VarSetStructFieldByName(gs, "fabric", 0,
                                Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, d_str, const_cast<char*>(fabric), 0));
    Mat_VarSetStructFieldByName(outfit, g.c_str(), 0, gs);
  }
  Mat_VarSetStructFieldByName(st, "outfit", 0, outfit);
  int rc = Mat_VarWrite(m, st, MAT_COMPRESSION_NONE);
  Mat_VarFree(st);
  Mat_Close(m);
  if (rc != 0) throw_error(tmp, "writing the 'info' struct failed");
  fs::rename(tmp, path);
}
#else
bool have_matio() { return false; }
Cloth3dInfo read_cloth3d_info(const std::string& path) {
  throw_error(path, "this build has no libmatio (install libmatio-dev and rebuild) to read CLOTH3D info.mat");
}
void write_cloth3d_info(const std::string& path, const Cloth3dInfo&) {
  throw_error(path, "this build has no libmatio: cannot write .mat files");
}
#endif

void import_cloth3d(const ImportCloth3dOptions& opt, JobContext* ctx) {
  if (opt.every < 1) throw_error("import-cloth3d --every", "expected >= 1");
  if (!fs::is_directory(opt.src)) throw_error(opt.src, "not a folder");
  std::vector<fs::path> seqs;
  if (fs::exists(fs::path(opt.src) / "info.mat")) {
    seqs.push_back(opt.src);
  } else {
    for (const auto& e : fs::directory_iterator(opt.src))
      if (e.is_directory() && fs::exists(e.path() / "info.mat")) seqs.push_back(e.path());
    std::sort(seqs.begin(), seqs.end());
  }
  if (seqs.empty()) throw_error(opt.src, "no CLOTH3D sequence folders (with info.mat) found");
  if (opt.max_sequences > 0 && static_cast<int>(seqs.size()) > opt.max_sequences) seqs.resize(opt.max_sequences);
  fs::create_directories(opt.out);
  DatasetInfo di;
  di.split = "cloth3d";
  di.seed = opt.seed;
  di.generator = "import-cloth3d";
  di.config_json = nlohmann::json{{"src", opt.src}, {"every", opt.every}}.dump();
  long done = 0;
  for (const auto& seq : seqs) {
    if (ctx) ctx->check_cancelled();
    const std::string info_path = (seq / "info.mat").string();
    Cloth3dInfo info = read_cloth3d_info(info_path);
    OutfitData o;
    o.id = seq.filename().string();
    o.body_path = "smpl";
    std::string cls;
    std::vector<PointCache> caches;
    nlohmann::json params;
    params["source"] = "cloth3d";
    params["gender"] = info.gender;
    params["garments"] = info.garments;
    for (const auto& g : info.garments) {
      TriMesh m = read_obj((seq / (g + ".obj")).string());
      std::string cache_path = (seq / (g + ".pc16")).string();
      if (!fs::exists(cache_path)) cache_path = (seq / (g + ".pc2")).string();
      if (!fs::exists(cache_path))
        throw_error((seq / g).string(), "no vertex cache (" + g + ".pc16 or " + g + ".pc2)");
      PointCache pc = read_point_cache(cache_path);
      if (pc.num_points != m.num_vertices())
        throw_error(cache_path, std::to_string(pc.num_points) + " points, but " + g + ".obj has " +
                                    std::to_string(m.num_vertices()) + " vertices");
      const int first = o.rest.num_vertices();
      for (int32_t f : m.faces) o.rest.faces.push_back(f + first);
      o.rest.vertices.insert(o.rest.vertices.end(), m.vertices.begin(), m.vertices.end());
      o.pieces.push_back({g, first, m.num_vertices()});
      std::string lower = g;
      for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      cls += (cls.empty() ? "" : "+") + lower;
      caches.push_back(std::move(pc));
    }
    o.garment_class = cls;
    o.params_json = params.dump();
    int frames = info.num_frames;
    for (const auto& c : caches) frames = std::min(frames, c.num_frames);
    if (frames < info.num_frames)
      log_warning(seq.string(), ": vertex caches have ", frames, " frames, info.mat ", info.num_frames, "; using ", frames);
    for (int fr = 0; fr < frames; fr += opt.every) {
      PoseSampleData s;
      std::copy(info.poses.begin() + 72 * fr, info.poses.begin() + 72 * fr + 72, s.pose.begin());
      std::copy(info.shape.begin(), info.shape.begin() + 10, s.betas.begin());
      std::copy(info.trans.begin() + 3 * fr, info.trans.begin() + 3 * fr + 3, s.trans.begin());
      for (const auto& c : caches) {
        const float* p = &c.xyz[static_cast<size_t>(fr) * c.num_points * 3];
        for (int v = 0; v < c.num_points; ++v)
          for (int k = 0; k < 3; ++k) s.vertices.push_back(p[3 * v + k] + s.trans[k]);
      }
      s.points = sample_surface(s.vertices, o.rest.faces, kDatasetPoints, opt.seed * 1000003ull + done * 7919ull + fr);
      s.sequence = "cloth3d";
      o.samples.push_back(std::move(s));
    }
    if (o.samples.empty()) throw_error(seq.string(), "no frames");
    write_outfit(opt.out, o);
    di.outfit_ids.push_back(o.id);
    ++done;
    if (ctx) ctx->report(done, static_cast<long>(seqs.size()), 0.0, o.id);
  }
  write_dataset_info(opt.out, di);
}

}  // namespace pd
