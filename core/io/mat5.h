// MATLAB Level 5 .mat files (the format of CLOTH3D's info.mat), torch-free, our own reader.
//
// Reading takes either byte order, small and full data elements, and zlib-compressed elements
// (miCOMPRESSED, MATLAB's default since v7); numeric arrays of any class and any storage type
// (MATLAB stores doubles as smaller integer types where it can) are converted to double, character
// arrays (UTF-8, UTF-16, UINT16, INT8, UINT8) to UTF-8; cell and struct arrays nest. Sparse arrays,
// objects, function handles and v7.3 (HDF5) files are clear errors, as are v4 files. Every size a
// file declares is checked against the bytes that hold it before anything is allocated: an element
// against its container, an array's values against its data element, its cells and fields (at least
// an 8-byte tag each) against its bytes; compressed elements inflate up to kMat5MaxInflated. Errors
// name the file and the byte (and the compressed element) where the fault is.
//
// Writing produces an uncompressed little-endian file, written atomically: double arrays, UTF-8
// character arrays, cells and structs, as MATLAB, scipy.io.loadmat and libmatio read them.
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace pd {

// The MATLAB array classes (the array flags' low byte).
enum class MatClass : int {
  Cell = 1, Struct = 2, Object = 3, Char = 4, Sparse = 5, Double = 6, Single = 7,
  Int8 = 8, UInt8 = 9, Int16 = 10, UInt16 = 11, Int32 = 12, UInt32 = 13, Int64 = 14, UInt64 = 15,
};

struct MatArray {
  std::string name;                // "" for cells and struct fields (their names are the parent's)
  MatClass cls = MatClass::Double;
  std::vector<size_t> dims{0, 0};  // two or more
  bool complex = false;            // the imaginary part is checked and skipped, not kept
  bool logical = false;
  std::vector<double> values;      // numeric classes: the real part, column-major, as double
  std::string text;                // Char: the characters, column-major, UTF-8
  std::vector<std::string> fields;  // Struct: the field names
  // Cell: numel() arrays; Struct: numel() x fields.size(), element by element, field by field.
  std::vector<MatArray> members;

  size_t numel() const;
  bool is_numeric() const { return static_cast<int>(cls) >= 6; }
  std::string dims_string() const;  // "(72, 300)"
  // The field `name` of the struct's element `element`; nullptr when there is none (or this is not
  // a struct).
  const MatArray* field(const std::string& name, size_t element = 0) const;

  static MatArray from_doubles(std::vector<double> v, std::vector<size_t> dims);
  static MatArray from_text(const std::string& s);  // a 1 x N character array
  static MatArray make_struct(std::vector<std::string> field_names, std::vector<MatArray> values);  // 1 x 1
};

constexpr size_t kMat5MaxInflated = size_t(16) << 20;  // bytes one compressed element may inflate to
constexpr int kMat5MaxDepth = 32;                      // nested cells and structs

// Every top-level variable of a Level 5 file, in file order. `where` names it in errors.
std::vector<MatArray> parse_mat5(const std::string& bytes, const std::string& where);
std::vector<MatArray> read_mat5(const std::string& path);  // throws pd::Error naming the path
// Writes named top-level variables, uncompressed, atomically. Numeric arrays are written as
// double, whatever their class.
void write_mat5(const std::string& path, const std::vector<MatArray>& vars);

}  // namespace pd
