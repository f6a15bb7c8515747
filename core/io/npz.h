// NumPy .npy arrays and .npz archives (a zip of .npy files), torch-free.
//
// Reading accepts stored and deflated zip entries (zip64 extras included), .npy
// format versions 1-3, C or Fortran order, little/big endian (converted to
// little-endian C order on read). Writing produces a deterministic archive:
// entries in key order, STORED, fixed timestamps (1980-01-01 00:00), .npy v1.0
// headers padded to 64 bytes, so the same arrays give byte-identical files.
#pragma once
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace pd {

struct NpyArray {
  // NumPy type string, normalised to little endian or '|': "<f4", "<f8", "<i4",
  // "<i8", "<u4", "|u1", "|b1", ... Unsupported types (e.g. "|O" object arrays,
  // "<U8" strings) are kept as read, with their raw bytes.
  std::string dtype;
  std::vector<int64_t> shape;  // () for a scalar
  std::string data;            // raw bytes, C order, little endian

  int64_t numel() const;
  int itemsize() const;  // bytes per element, from dtype (0 if unknown)
  std::string shape_string() const;  // "(6890, 3)"

  // Element i converted to double / int64 (numeric dtypes only; throws pd::Error).
  double as_double(int64_t i) const;
  int64_t as_int(int64_t i) const;
  std::vector<float> to_floats() const;    // all elements, converted
  std::vector<int64_t> to_ints() const;    // all elements, converted (integer or bool dtypes)

  static NpyArray from_floats(const std::vector<float>& v, std::vector<int64_t> shape);
  static NpyArray from_doubles(const std::vector<double>& v, std::vector<int64_t> shape);
  static NpyArray from_ints(const std::vector<int64_t>& v, std::vector<int64_t> shape);    // int64
  static NpyArray from_int32(const std::vector<int32_t>& v, std::vector<int64_t> shape);
};

using NpzArchive = std::map<std::string, NpyArray>;  // key (file name without ".npy") -> array

// .npy bytes <-> array. `where` names the source in error messages.
NpyArray parse_npy(const std::string& bytes, const std::string& where);
std::string serialize_npy(const NpyArray& array);

// .npz archive bytes <-> arrays. Throws pd::Error naming `where` (and the entry)
// on truncated or corrupt data.
NpzArchive parse_npz(const std::string& bytes, const std::string& where);
std::string serialize_npz(const NpzArchive& arrays);
// The archive writer underneath: entry name -> raw bytes (serialize_npz stores
// "<key>.npy" -> serialize_npy). Same deterministic layout.
std::string serialize_zip(const std::map<std::string, std::string>& entries);

// Checks a zip archive (e.g. a libtorch archive) without keeping its entries: every
// declared size and offset against the bytes present, every entry's CRC. pd::Error
// naming `where` (and the entry); `kind` names the file type expected ("a model file").
void check_zip(const std::string& bytes, const std::string& where, const std::string& kind);

NpzArchive read_npz(const std::string& path);
void write_npz(const std::string& path, const NpzArchive& arrays);  // atomic
NpyArray read_npy(const std::string& path);
void write_npy(const std::string& path, const NpyArray& array);     // atomic

}  // namespace pd
