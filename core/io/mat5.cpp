#include "core/io/mat5.h"

#include <zlib.h>

#include <algorithm>
#include <cstring>
#include <limits>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

namespace {

// Data types of the elements (the MAT-file format's miXXX numbers).
enum : uint32_t {
  miINT8 = 1, miUINT8 = 2, miINT16 = 3, miUINT16 = 4, miINT32 = 5, miUINT32 = 6, miSINGLE = 7, miDOUBLE = 9,
  miINT64 = 12, miUINT64 = 13, miMATRIX = 14, miCOMPRESSED = 15, miUTF8 = 16, miUTF16 = 17, miUTF32 = 18,
};

// Bytes per value of a numeric or character storage type; 0 for any other type.
size_t storage_bytes(uint32_t type) {
  switch (type) {
    case miINT8: case miUINT8: case miUTF8: return 1;
    case miINT16: case miUINT16: case miUTF16: return 2;
    case miINT32: case miUINT32: case miSINGLE: case miUTF32: return 4;
    case miDOUBLE: case miINT64: case miUINT64: return 8;
    default: return 0;
  }
}

size_t pad8(size_t n) { return (n + 7) / 8 * 8; }

constexpr size_t kMaxArrays = 100000;  // arrays in one file (a CLOTH3D info.mat has about 15)

void append_utf8(std::string& s, uint32_t c) {
  if (c > 0x10ffff || (c >= 0xd800 && c < 0xe000)) c = 0xfffd;
  if (c < 0x80) {
    s += static_cast<char>(c);
  } else if (c < 0x800) {
    s += static_cast<char>(0xc0 | (c >> 6));
    s += static_cast<char>(0x80 | (c & 0x3f));
  } else if (c < 0x10000) {
    s += static_cast<char>(0xe0 | (c >> 12));
    s += static_cast<char>(0x80 | ((c >> 6) & 0x3f));
    s += static_cast<char>(0x80 | (c & 0x3f));
  } else {
    s += static_cast<char>(0xf0 | (c >> 18));
    s += static_cast<char>(0x80 | ((c >> 12) & 0x3f));
    s += static_cast<char>(0x80 | ((c >> 6) & 0x3f));
    s += static_cast<char>(0x80 | (c & 0x3f));
  }
}

// One buffer's elements: the file's, or a compressed element's inflated content (`in` then says
// which, for the errors).
class Mat5Parser {
 public:
  Mat5Parser(bool swap, std::string where) : swap_(swap), where_(std::move(where)) {}

  // The top-level elements of b[p, end).
  void elements(const std::string& b, size_t p, size_t end, const std::string& in, bool inflated,
                std::vector<MatArray>& out) {
    while (p < end) {
      if (end - p < 8) fail("element at byte " + std::to_string(p) + in, "truncated: " + std::to_string(end - p) + " bytes left for an 8-byte tag");
      const uint32_t type = u32(b, p), n = u32(b, p + 4);
      const std::string here = "element at byte " + std::to_string(p) + in;
      if (n > end - p - 8)
        fail(here, "declares " + std::to_string(n) + " bytes, " + (in.empty() ? "the file holds " : "it holds ") +
                       std::to_string(end - p - 8) + " after its tag");
      if (type == miMATRIX) {
        if (n > 0) {
          out.push_back(matrix(b, p + 8, p + 8 + n, "array at byte " + std::to_string(p) + in, 0));
          if (out.back().name.empty()) fail("array at byte " + std::to_string(p) + in, "a variable without a name");
        }
        p = std::min(end, p + 8 + pad8(n));
      } else if (type == miCOMPRESSED && !inflated) {
        const std::string z = inflate_element(b, p + 8, n, here);
        elements(z, 0, z.size(), " (in the compressed element at byte " + std::to_string(p) + ")", true, out);
        p += 8 + n;  // compressed elements are not padded
      } else {
        fail(here, "is of type " + std::to_string(type) +
                       (inflated ? " (expected an array, miMATRIX)" : " (expected an array, miMATRIX, or miCOMPRESSED)"));
      }
    }
  }

 private:
  bool swap_;
  std::string where_;
  size_t arrays_ = 0;

  [[noreturn]] void fail(const std::string& at, const std::string& what) const {
    throw_error(where_, "corrupt MATLAB .mat file (" + at + ": " + what + ")");
  }
  uint32_t u32(const std::string& b, size_t at) const {
    uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return swap_ ? __builtin_bswap32(v) : v;
  }
  // Value i of `type` stored at b[at], as double.
  double value(const std::string& b, size_t at, uint32_t type) const {
    unsigned char r[8];
    const size_t s = storage_bytes(type);
    std::memcpy(r, b.data() + at, s);
    if (swap_) std::reverse(r, r + s);
    auto as = [&](auto t) {
      std::memcpy(&t, r, sizeof t);
      return static_cast<double>(t);
    };
    switch (type) {
      case miINT8: return as(int8_t{});
      case miUINT8: return as(uint8_t{});
      case miINT16: return as(int16_t{});
      case miUINT16: return as(uint16_t{});
      case miINT32: return as(int32_t{});
      case miUINT32: return as(uint32_t{});
      case miSINGLE: return as(float{});
      case miDOUBLE: return as(double{});
      case miINT64: return as(int64_t{});
      case miUINT64: return as(uint64_t{});
      default: return 0.0;
    }
  }

  // One subelement of an array's content [q, e).
  struct Sub {
    uint32_t type = 0;
    size_t data = 0, bytes = 0, next = 0;
  };
  Sub sub(const std::string& b, size_t q, size_t e, const char* what, const std::string& at) const {
    if (q + 8 > e) fail(at, std::string("no room for its ") + what);
    const uint32_t t = u32(b, q), m = u32(b, q + 4);
    if (t >> 16) {  // small format: bytes in the high 16 bits, type in the low 16, the data in the next 4 bytes
      if ((t >> 16) > 4)
        fail(at, std::string("its ") + what + " declares " + std::to_string(t >> 16) + " bytes in a small element (at most 4)");
      return {t & 0xffffu, q + 4, t >> 16, q + 8};
    }
    if (m > e - q - 8)
      fail(at, std::string("its ") + what + " declares " + std::to_string(m) + " bytes, the array holds " +
                   std::to_string(e - q - 8) + " after its tag");
    return {t, q + 8, m, std::min(e, q + 8 + pad8(m))};
  }

  // The content [c, e) of a miMATRIX element.
  MatArray matrix(const std::string& b, size_t c, size_t e, const std::string& at, int depth) {
    if (depth > kMat5MaxDepth) fail(at, "arrays nested more than " + std::to_string(kMat5MaxDepth) + " deep");
    if (++arrays_ > kMaxArrays) fail(at, "more than " + std::to_string(kMaxArrays) + " arrays in the file");
    MatArray a;
    const Sub flags = sub(b, c, e, "array flags", at);
    if (flags.type != miUINT32 || flags.bytes != 8)
      fail(at, "its array flags are " + std::to_string(flags.bytes) + " bytes of type " + std::to_string(flags.type) +
                   " (expected 8 bytes of miUINT32)");
    const uint32_t fw = u32(b, flags.data);
    const uint32_t cls = fw & 0xffu;
    a.complex = fw & 0x800u;
    a.logical = fw & 0x200u;
    const Sub dims = sub(b, flags.next, e, "dims", at);
    if (dims.type != miINT32 || dims.bytes % 4 != 0 || dims.bytes < 8)
      fail(at, "its dims are " + std::to_string(dims.bytes) + " bytes of type " + std::to_string(dims.type) +
                   " (expected two or more miINT32)");
    a.dims.clear();
    size_t numel = 1;
    bool overflow = false;
    for (size_t k = 0; k < dims.bytes; k += 4) {
      const int32_t d = static_cast<int32_t>(u32(b, dims.data + k));
      if (d < 0) fail(at, "its dimension " + std::to_string(k / 4) + " is " + std::to_string(d));
      a.dims.push_back(static_cast<size_t>(d));
      overflow = overflow || __builtin_mul_overflow(numel, static_cast<size_t>(d), &numel);
    }
    if (overflow) fail(at, "its dims " + a.dims_string() + " overflow");
    const Sub name = sub(b, dims.next, e, "name", at);
    if (name.type != miINT8 && name.type != miUINT8 && name.type != miUTF8)
      fail(at, "its name is of type " + std::to_string(name.type) + " (expected miINT8)");
    a.name.assign(b, name.data, name.bytes);
    a.name.resize(std::strlen(a.name.c_str()));  // up to a NUL, if any
    switch (cls) {
      case 1: case 2:
        a.cls = static_cast<MatClass>(cls);
        members(a, b, name.next, e, numel, at, depth);
        return a;
      case 3: fail(at, "it is a MATLAB object (class 3), which is not read");
      case 5: fail(at, "it is a sparse array (class 5), which is not read");
      case 4: case 6: case 7: case 8: case 9: case 10: case 11: case 12: case 13: case 14: case 15:
        a.cls = static_cast<MatClass>(cls);
        break;
      default: fail(at, "its class is " + std::to_string(cls) + " (expected 1-15 but 3 and 5: a numeric, char, cell or struct array)");
    }
    // Numeric and character arrays: the real part, then the imaginary one when the flags say complex.
    if (numel == 0 && name.next + 8 > e) return a;  // an empty array may come without its data element
    const Sub re = sub(b, name.next, e, "real part", at);
    if (cls == 4) {
      a.text = text(b, re, numel, at);
    } else {
      a.values = numbers(b, re, numel, "real part", at);
      if (a.complex) (void)numbers(b, sub(b, re.next, e, "imaginary part", at), numel, "imaginary part", at);
    }
    return a;
  }

  // A cell's cells or a struct's field names and fields, from byte c of the content [.., e) of the
  // array `a` (of numel elements, at `at`).
  void members(MatArray& a, const std::string& b, size_t c, size_t e, size_t numel, const std::string& at, int depth) {
    size_t q = c, nf = 1;
    if (a.cls == MatClass::Struct) {
      const Sub len = sub(b, q, e, "field name length", at);
      if (len.type != miINT32 || len.bytes != 4)
        fail(at, "its field name length is " + std::to_string(len.bytes) + " bytes of type " + std::to_string(len.type) +
                     " (expected one miINT32)");
      const uint32_t l = u32(b, len.data);
      const Sub names = sub(b, len.next, e, "field names", at);
      if ((names.type != miINT8 && names.type != miUINT8 && names.type != miUTF8) || (l == 0 && names.bytes != 0) ||
          (l != 0 && names.bytes % l != 0))
        fail(at, "its field names are " + std::to_string(names.bytes) + " bytes of type " + std::to_string(names.type) +
                     " for names of " + std::to_string(l) + " bytes (expected miINT8, a whole number of names)");
      nf = l ? names.bytes / l : 0;
      for (size_t k = 0; k < nf; ++k) {
        std::string f(b, names.data + k * l, l);
        f.resize(std::strlen(f.c_str()));
        if (f.empty()) fail(at, "its field " + std::to_string(k) + " has no name");
        a.fields.push_back(std::move(f));
      }
      q = names.next;
    }
    size_t count = numel;
    // Every cell and field is an element of at least its 8-byte tag.
    if (__builtin_mul_overflow(numel, nf, &count) || count > (e - q) / 8)
      fail(at, "declares dims " + a.dims_string() + (a.cls == MatClass::Struct ? " x " + std::to_string(nf) + " fields" : "") +
                   " in " + std::to_string(e - c) + " bytes");
    // Bounded by the arrays a file may hold before anything is reserved (a 16 MiB inflated
    // element has room for 2 million empty cells' tags).
    if (count > kMaxArrays - arrays_) fail(at, "more than " + std::to_string(kMaxArrays) + " arrays in the file");
    a.members.reserve(count);
    const char* what = a.cls == MatClass::Struct ? "field" : "cell";
    for (size_t k = 0; k < count; ++k) {
      if (q + 8 > e) fail(at, "declares " + std::to_string(count) + " " + what + "s and holds " + std::to_string(k));
      const uint32_t type = u32(b, q), n = u32(b, q + 4);
      if (type != miMATRIX)
        fail(at, std::string("its ") + what + " " + std::to_string(k) + " is an element of type " +
                     std::to_string(type) + " (expected an array, miMATRIX)");
      if (n > e - q - 8)
        fail(at, std::string("its ") + what + " " + std::to_string(k) + " declares " + std::to_string(n) +
                     " bytes, more than the " + std::to_string(e - q - 8) + " left in it");
      if (n == 0) {
        ++arrays_;                 // counted as matrix() counts the others (the check above bounds it)
        a.members.emplace_back();  // an empty array: [] (0 x 0 double)
      } else {
        a.members.push_back(
            matrix(b, q + 8, q + 8 + n, what + std::string(" ") + std::to_string(k) + " at byte " + std::to_string(q) + " (in " + at + ")",
                   depth + 1));
        a.members.back().name.clear();
      }
      q = std::min(e, q + 8 + pad8(n));
    }
  }

  std::vector<double> numbers(const std::string& b, const Sub& d, size_t numel, const char* what, const std::string& at) const {
    const size_t s = storage_bytes(d.type);
    if (s == 0 || d.type == miUTF8 || d.type == miUTF16 || d.type == miUTF32)
      fail(at, std::string("its ") + what + " is of type " + std::to_string(d.type) + " (expected a numeric type)");
    if (d.bytes / s != numel || d.bytes % s != 0)
      fail(at, std::string("its ") + what + " holds " + std::to_string(d.bytes) + " bytes of type " + std::to_string(d.type) +
                   " for dims of " + std::to_string(numel) + " values");
    std::vector<double> v(numel);
    for (size_t i = 0; i < numel; ++i) v[i] = value(b, d.data + i * s, d.type);
    return v;
  }

  std::string text(const std::string& b, const Sub& d, size_t numel, const std::string& at) const {
    const size_t s = storage_bytes(d.type);
    const bool utf = d.type == miUTF8 || d.type == miUTF16 || d.type == miUTF32;
    // UTF-8 and UTF-16 may take more code units than characters; never fewer.
    const bool sized = s != 0 && d.bytes % s == 0 && (utf ? d.bytes / s >= numel : d.bytes / s == numel);
    if (!sized || d.type == miSINGLE || d.type == miDOUBLE || d.type == miINT64 || d.type == miUINT64)
      fail(at, "its characters are " + std::to_string(d.bytes) + " bytes of type " + std::to_string(d.type) + " for dims of " +
                   std::to_string(numel) + " characters (expected UTF-8, UTF-16 or 8- or 16-bit integers)");
    std::string out;
    if (s == 1) return std::string(b, d.data, d.bytes);
    const size_t n = d.bytes / s;
    for (size_t i = 0; i < n; ++i) {
      uint32_t c = static_cast<uint32_t>(value(b, d.data + i * s, s == 2 ? miUINT16 : miUINT32));
      if (d.type == miUTF16 && c >= 0xd800 && c < 0xdc00 && i + 1 < n) {
        const uint32_t lo = static_cast<uint32_t>(value(b, d.data + (i + 1) * s, miUINT16));
        if (lo >= 0xdc00 && lo < 0xe000) {
          c = 0x10000 + ((c - 0xd800) << 10) + (lo - 0xdc00);
          ++i;
        }
      }
      append_utf8(out, c);
    }
    return out;
  }

  // The zlib stream of a miCOMPRESSED element, inflated (up to kMat5MaxInflated).
  std::string inflate_element(const std::string& b, size_t c, size_t n, const std::string& at) const {
    std::string out;
    z_stream z{};
    if (inflateInit(&z) != Z_OK) fail(at, "zlib cannot start inflating");
    z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(b.data() + c));
    z.avail_in = static_cast<uInt>(n);
    char buf[16384];
    int rc = Z_OK;
    while (rc == Z_OK) {
      z.next_out = reinterpret_cast<Bytef*>(buf);
      z.avail_out = sizeof buf;
      rc = inflate(&z, Z_NO_FLUSH);
      out.append(buf, sizeof buf - z.avail_out);
      if (out.size() > kMat5MaxInflated) {
        inflateEnd(&z);
        fail(at, "a compressed element inflating to over " + std::to_string(kMat5MaxInflated >> 20) + " MiB");
      }
    }
    const std::string msg = z.msg ? z.msg : "";
    inflateEnd(&z);
    if (rc != Z_STREAM_END)
      fail(at, "its zlib stream is " +
                   (rc == Z_BUF_ERROR ? std::string("truncated") : "corrupt" + (msg.empty() ? "" : " (" + msg + ")")));
    return out;
  }
};

// Writing.
void put32(std::string& s, uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }

std::string element(uint32_t type, const std::string& data) {
  std::string s;
  put32(s, type);
  put32(s, static_cast<uint32_t>(data.size()));
  s += data;
  s.append(pad8(data.size()) - data.size(), '\0');
  return s;
}

// 1-4 bytes in the small element format (in the tag), as MATLAB and libmatio write short names.
std::string small_or_full(uint32_t type, const std::string& data) {
  if (data.empty() || data.size() > 4) return element(type, data);
  std::string s;
  put32(s, (static_cast<uint32_t>(data.size()) << 16) | type);
  return s + data + std::string(4 - data.size(), '\0');
}

std::string matrix_bytes(const MatArray& a, const std::string& name, const std::string& path) {
  const std::string where = path + ": variable '" + name + "'";
  const bool numeric = a.is_numeric();
  if (!numeric && a.cls != MatClass::Char && a.cls != MatClass::Cell && a.cls != MatClass::Struct)
    throw_error(where, "only numeric, char, cell and struct arrays are written");
  const uint32_t cls = numeric ? static_cast<uint32_t>(MatClass::Double) : static_cast<uint32_t>(a.cls);
  std::string body, w;
  put32(w, cls);
  put32(w, 0);
  body += element(miUINT32, w);
  if (a.dims.size() < 2) throw_error(where, "needs two or more dims");
  std::string d;
  for (size_t x : a.dims) {
    if (x > static_cast<size_t>(std::numeric_limits<int32_t>::max())) throw_error(where, "a dimension over 2^31 - 1");
    put32(d, static_cast<uint32_t>(x));
  }
  body += element(miINT32, d);
  body += small_or_full(miINT8, name);
  const size_t n = a.numel();
  if (numeric) {
    if (a.values.size() != n) throw_error(where, std::to_string(a.values.size()) + " values for dims " + a.dims_string());
    body += element(miDOUBLE, std::string(reinterpret_cast<const char*>(a.values.data()), a.values.size() * sizeof(double)));
  } else if (a.cls == MatClass::Char) {
    if (a.text.size() != n) throw_error(where, std::to_string(a.text.size()) + " bytes of text for dims " + a.dims_string());
    body += element(miUTF8, a.text);
  } else {
    size_t l = 1;
    if (a.cls == MatClass::Struct) {
      for (const auto& f : a.fields) l = std::max(l, f.size() + 1);
      l = (l + 7) / 8 * 8;  // names padded to 8 bytes, as libmatio writes them
      put32(body, (4u << 16) | miINT32);  // the field name length: a small element
      put32(body, static_cast<uint32_t>(l));
      std::string names;
      for (const auto& f : a.fields) names += f + std::string(l - f.size(), '\0');
      body += element(miINT8, names);
    }
    const size_t count = a.cls == MatClass::Struct ? n * a.fields.size() : n;
    if (a.members.size() != count)
      throw_error(where, std::to_string(a.members.size()) + " members for dims " + a.dims_string() +
                             (a.cls == MatClass::Struct ? " x " + std::to_string(a.fields.size()) + " fields" : ""));
    for (const auto& m : a.members) body += matrix_bytes(m, "", path);
  }
  std::string s;
  put32(s, miMATRIX);
  put32(s, static_cast<uint32_t>(body.size()));
  return s + body;
}

}  // namespace

size_t MatArray::numel() const {
  size_t n = 1;
  for (size_t d : dims) n *= d;
  return n;
}

std::string MatArray::dims_string() const {
  std::string s = "(";
  for (size_t k = 0; k < dims.size(); ++k) s += (k ? ", " : "") + std::to_string(dims[k]);
  return s + ")";
}

const MatArray* MatArray::field(const std::string& f, size_t element) const {
  if (cls != MatClass::Struct || element >= numel()) return nullptr;
  for (size_t k = 0; k < fields.size(); ++k)
    if (fields[k] == f) return &members[element * fields.size() + k];
  return nullptr;
}

MatArray MatArray::from_doubles(std::vector<double> v, std::vector<size_t> d) {
  MatArray a;
  a.cls = MatClass::Double;
  a.dims = std::move(d);
  a.values = std::move(v);
  return a;
}

MatArray MatArray::from_text(const std::string& s) {
  MatArray a;
  a.cls = MatClass::Char;
  a.dims = {1, s.size()};
  a.text = s;
  return a;
}

MatArray MatArray::make_struct(std::vector<std::string> names, std::vector<MatArray> values) {
  MatArray a;
  a.cls = MatClass::Struct;
  a.dims = {1, 1};
  a.fields = std::move(names);
  a.members = std::move(values);
  return a;
}

std::vector<MatArray> parse_mat5(const std::string& b, const std::string& where) {
  if (b.size() < 128)
    throw_error(where, "not a MATLAB .mat file (" + std::to_string(b.size()) + " bytes, shorter than the 128-byte header)");
  const bool little = b[126] == 'I' && b[127] == 'M', big = b[126] == 'M' && b[127] == 'I';
  if (!little && !big)
    throw_error(where, "not a MATLAB v5 .mat file (no 'IM' or 'MI' byte-order mark at byte 126; MATLAB v4 files are not read)");
  const unsigned version = big ? (static_cast<unsigned char>(b[124]) << 8) | static_cast<unsigned char>(b[125])
                               : (static_cast<unsigned char>(b[125]) << 8) | static_cast<unsigned char>(b[124]);
  if (version == 0x0200)
    throw_error(where, "a MATLAB v7.3 (HDF5) .mat file, which is not read (save it with -v7, or scipy.io.savemat)");
  if (version != 0x0100)
    throw_error(where, "not a MATLAB v5 .mat file (version " + std::to_string(version) + " at byte 124, expected 256)");
  constexpr bool host_little = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
  Mat5Parser p(little != host_little, where);
  std::vector<MatArray> out;
  p.elements(b, 128, b.size(), "", false, out);
  return out;
}

std::vector<MatArray> read_mat5(const std::string& path) { return parse_mat5(read_file(path), path); }

void write_mat5(const std::string& path, const std::vector<MatArray>& vars) {
  std::string header = "MATLAB 5.0 MAT-file, written by PointDrape";
  header.resize(116, ' ');
  header.append(8, '\0');  // no subsystem data
  header += std::string("\x00\x01", 2) + "IM";
  std::string b = header;
  for (const auto& v : vars) {
    if (v.name.empty()) throw_error(path, "a variable without a name");
    b += matrix_bytes(v, v.name, path);
  }
  write_file_atomic(path, b);
}

}  // namespace pd
