// core/io/mat5.h: MATLAB Level 5 .mat files, read and written by our own code; checked against
// hand-built files (either byte order, small elements, integer storage, compression), against
// corrupt ones, and, where libmatio is installed, against an independent writer and reader.
#include "core/io/mat5.h"

#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#ifdef PD_TEST_HAVE_MATIO
#include <matio.h>
#endif

#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/mat5_compress.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

using pd::MatArray;
using pd::MatClass;
using pd_test::error_of;
using pd_test::zlib_compress;

namespace {

// Builds the bytes of a file in one byte order.
struct MatBuilder {
  bool big = false;
  std::string u32(uint32_t v) const {
    if (big) v = __builtin_bswap32(v);
    return std::string(reinterpret_cast<const char*>(&v), 4);
  }
  std::string u16(uint16_t v) const {
    if (big) v = static_cast<uint16_t>((v >> 8) | (v << 8));
    return std::string(reinterpret_cast<const char*>(&v), 2);
  }
  std::string header(unsigned version = 0x0100) const {
    std::string h = "MATLAB 5.0 MAT-file, built by a test";
    h.resize(116, ' ');
    h.append(8, '\0');
    h += u16(static_cast<uint16_t>(version));
    h += big ? "MI" : "IM";
    return h;
  }
  // A full element, padded to 8 bytes.
  std::string element(uint32_t type, const std::string& data) const {
    std::string s = u32(type) + u32(static_cast<uint32_t>(data.size())) + data;
    return s + std::string((8 - data.size() % 8) % 8, '\0');
  }
  // A small element (at most 4 bytes of data in the tag).
  std::string small(uint16_t type, const std::string& data) const {
    return u32((static_cast<uint32_t>(data.size()) << 16) | type) + data + std::string(4 - data.size(), '\0');
  }
  std::string flags(uint32_t cls, uint32_t bits = 0) const { return element(6, u32(cls | bits) + u32(0)); }
  std::string dims(std::vector<int32_t> d) const {
    std::string s;
    for (int32_t x : d) s += u32(static_cast<uint32_t>(x));
    return element(5, s);
  }
  std::string matrix(const std::string& content) const { return element(14, content); }
};

// The arrays of the round-trip test: a struct of numbers, text, a cell and a nested struct array.
MatArray sample_struct() {
  MatArray cell;
  cell.cls = MatClass::Cell;
  cell.dims = {1, 3};
  cell.members = {MatArray::from_doubles({1.5, -2.0}, {2, 1}), MatArray{}, MatArray::from_text("abc")};
  MatArray people;
  people.cls = MatClass::Struct;
  people.dims = {1, 2};
  people.fields = {"age", "name"};
  people.members = {MatArray::from_doubles({31}, {1, 1}), MatArray::from_text("Ann"),
                    MatArray::from_doubles({47}, {1, 1}), MatArray::from_text("Bo")};
  MatArray s = MatArray::make_struct({"grid", "label", "things", "people"},
                                     {MatArray::from_doubles({1, 2, 3, 4, 5, 6}, {2, 3}), MatArray::from_text("cotton"),
                                      cell, people});
  s.name = "info";
  return s;
}

void expect_sample(const MatArray& s) {
  EXPECT_EQ(s.name, "info");
  ASSERT_EQ(s.cls, MatClass::Struct);
  EXPECT_EQ(s.fields, (std::vector<std::string>{"grid", "label", "things", "people"}));
  const MatArray* grid = s.field("grid");
  ASSERT_NE(grid, nullptr);
  EXPECT_EQ(grid->dims, (std::vector<size_t>{2, 3}));
  EXPECT_EQ(grid->values, (std::vector<double>{1, 2, 3, 4, 5, 6}));
  ASSERT_NE(s.field("label"), nullptr);
  EXPECT_EQ(s.field("label")->cls, MatClass::Char);
  EXPECT_EQ(s.field("label")->text, "cotton");
  const MatArray* things = s.field("things");
  ASSERT_NE(things, nullptr);
  ASSERT_EQ(things->cls, MatClass::Cell);
  ASSERT_EQ(things->members.size(), 3u);
  EXPECT_EQ(things->members[0].values, (std::vector<double>{1.5, -2.0}));
  EXPECT_EQ(things->members[1].numel(), 0u);
  EXPECT_EQ(things->members[2].text, "abc");
  const MatArray* people = s.field("people");
  ASSERT_NE(people, nullptr);
  EXPECT_EQ(people->numel(), 2u);
  ASSERT_NE(people->field("name", 1), nullptr);
  EXPECT_EQ(people->field("name", 1)->text, "Bo");
  EXPECT_EQ(people->field("age", 1)->values, (std::vector<double>{47}));
  EXPECT_EQ(people->field("age", 2), nullptr);  // past the struct array's elements
  EXPECT_EQ(s.field("missing"), nullptr);
}

}  // namespace

TEST(Mat5, WritesAndReadsBackNestedArrays) {
  const TempDir tmp("pd_mat5_roundtrip");
  const std::string path = (tmp.dir / "a.mat").string();
  pd::write_mat5(path, {sample_struct(), [] {
                          MatArray v = MatArray::from_doubles({7}, {1, 1});
                          v.name = "second";
                          return v;
                        }()});
  const std::vector<MatArray> vars = pd::read_mat5(path);
  ASSERT_EQ(vars.size(), 2u);
  expect_sample(vars[0]);
  EXPECT_EQ(vars[1].name, "second");
  EXPECT_EQ(vars[1].values, (std::vector<double>{7}));
  // Inconsistent arrays are refused when written, naming the variable.
  MatArray bad = MatArray::from_doubles({1, 2, 3}, {2, 2});
  bad.name = "bad";
  EXPECT_NE(error_of([&] { pd::write_mat5(path, {bad}); }).find("variable 'bad': 3 values for dims (2, 2)"), std::string::npos);
  EXPECT_EQ(pd::read_mat5(path).size(), 2u);  // the old file is whole
}

// The same arrays in either byte order, in small elements, and with a double array stored as
// int16 (as MATLAB stores doubles whose values fit) and text as UTF-16.
TEST(Mat5, ReadsEitherByteOrderSmallElementsAndIntegerStorage) {
  for (bool big : {false, true}) {
    MatBuilder m{big};
    std::string i16;
    for (int16_t v : {int16_t(-3), int16_t(7), int16_t(300)}) i16 += m.u16(static_cast<uint16_t>(v));
    std::string utf16;
    for (uint16_t c : {uint16_t('h'), uint16_t(0xe9), uint16_t('!')}) utf16 += m.u16(c);
    const std::string b = m.header() +
                          m.matrix(m.flags(6) + m.dims({1, 3}) + m.small(1, "x") + m.element(3, i16)) +
                          m.matrix(m.flags(4) + m.dims({1, 3}) + m.small(1, "t") + m.element(17, utf16)) +
                          m.matrix(m.flags(9, 0x200) + m.dims({1, 2}) + m.small(1, "ok") + m.small(2, std::string("\x01\x00", 2)));
    const std::vector<MatArray> v = pd::parse_mat5(b, "hand.mat");
    ASSERT_EQ(v.size(), 3u) << big;
    EXPECT_EQ(v[0].name, "x");
    EXPECT_EQ(v[0].cls, MatClass::Double);
    EXPECT_EQ(v[0].values, (std::vector<double>{-3, 7, 300})) << big;
    EXPECT_EQ(v[1].text, "h\xc3\xa9!") << big;
    EXPECT_TRUE(v[2].logical);
    EXPECT_EQ(v[2].values, (std::vector<double>{1, 0}));
  }
}

TEST(Mat5, ReadsCompressedElementsAndRefusesBrokenOnes) {
  const TempDir tmp("pd_mat5_z");
  const std::string path = (tmp.dir / "a.mat").string();
  pd::write_mat5(path, {sample_struct()});
  const std::string plain = pd::read_file(path);
  MatBuilder m;
  const std::string z = zlib_compress(plain.substr(128));
  std::vector<MatArray> v = pd::parse_mat5(m.header() + m.u32(15) + m.u32(static_cast<uint32_t>(z.size())) + z, "z.mat");
  ASSERT_EQ(v.size(), 1u);
  expect_sample(v[0]);
  // Truncated: the stream ends early (its element says so too).
  const std::string cut = z.substr(0, z.size() / 2);
  std::string e = error_of([&] { pd::parse_mat5(m.header() + m.u32(15) + m.u32(static_cast<uint32_t>(cut.size())) + cut, "z.mat"); });
  EXPECT_NE(e.find("z.mat: corrupt MATLAB .mat file (element at byte 128: its zlib stream is truncated)"), std::string::npos) << e;
  // Not zlib at all.
  e = error_of([&] { pd::parse_mat5(m.header() + m.u32(15) + m.u32(8) + std::string(8, 'x'), "z.mat"); });
  EXPECT_NE(e.find("element at byte 128: its zlib stream is corrupt"), std::string::npos) << e;
  // A bomb: 20 MiB of zeros in a few KB.
  const std::string bomb = zlib_compress(std::string(size_t(20) << 20, '\0'));
  ASSERT_LT(bomb.size(), 100000u);
  e = error_of([&] { pd::parse_mat5(m.header() + m.u32(15) + m.u32(static_cast<uint32_t>(bomb.size())) + bomb, "z.mat"); });
  EXPECT_NE(e.find("a compressed element inflating to over 16 MiB"), std::string::npos) << e;
  // A compressed element inside a compressed one is not MATLAB's.
  const std::string inner = m.u32(15) + m.u32(static_cast<uint32_t>(z.size())) + z;
  const std::string outer = zlib_compress(inner);
  e = error_of([&] { pd::parse_mat5(m.header() + m.u32(15) + m.u32(static_cast<uint32_t>(outer.size())) + outer, "z.mat"); });
  EXPECT_NE(e.find("element at byte 0 (in the compressed element at byte 128): is of type 15 (expected an array, miMATRIX)"),
            std::string::npos)
      << e;
}

// Every size a file declares is held against the bytes that hold it, before any allocation; the
// error names the array and its byte.
TEST(Mat5, DeclaredSizesAreBoundedByTheBytesThatHoldThem) {
  MatBuilder m;
  auto error = [&](const std::string& body) { return error_of([&] { pd::parse_mat5(m.header() + body, "f.mat"); }); };
  const std::string x = m.small(1, "x");
  // An element declaring more than the file holds.
  std::string e = error(m.u32(14) + m.u32(1000) + std::string(16, '\0'));
  EXPECT_NE(e.find("f.mat: corrupt MATLAB .mat file (element at byte 128: declares 1000 bytes, the file holds 16 after its tag)"),
            std::string::npos)
      << e;
  // Dims whose product overflows, and dims of 1.9e6 doubles with 8 bytes of data.
  e = error(m.matrix(m.flags(6) + m.dims({2000000000, 2000000000, 2000000000}) + x + m.element(9, std::string(8, '\0'))));
  EXPECT_NE(e.find("array at byte 128: its dims (2000000000, 2000000000, 2000000000) overflow"), std::string::npos) << e;
  e = error(m.matrix(m.flags(6) + m.dims({30000, 63}) + x + m.element(9, std::string(8, '\0'))));
  EXPECT_NE(e.find("array at byte 128: its real part holds 8 bytes of type 9 for dims of 1890000 values"), std::string::npos) << e;
  // A negative dim (a signed int32: a sign-extended size is how another reader asked calloc for 16 EB).
  e = error(m.matrix(m.flags(6) + m.dims({-1610612736, 1}) + x + m.element(9, std::string(8, '\0'))));
  EXPECT_NE(e.find("array at byte 128: its dimension 0 is -1610612736"), std::string::npos) << e;
  // A struct of 1e10 elements x 2 fields, and a cell array of 1000 cells, in a few bytes.
  const std::string fields = m.small(5, m.u32(8)) + m.element(1, std::string("a\0\0\0\0\0\0\0b\0\0\0\0\0\0\0", 16));
  e = error(m.matrix(m.flags(2) + m.dims({100000, 100000}) + x + fields));
  EXPECT_NE(e.find("array at byte 128: declares dims (100000, 100000) x 2 fields in "), std::string::npos) << e;
  e = error(m.matrix(m.flags(1) + m.dims({1, 1000}) + x + m.matrix("")));
  EXPECT_NE(e.find("array at byte 128: declares dims (1, 1000) in 8 bytes"), std::string::npos) << e;
  // A field that is not an array, and a field declaring more than its struct holds.
  e = error(m.matrix(m.flags(2) + m.dims({1, 1}) + x + fields + m.element(9, std::string(8, '\0')) + m.matrix("")));
  EXPECT_NE(e.find("its field 0 is an element of type 9 (expected an array, miMATRIX)"), std::string::npos) << e;
  e = error(m.matrix(m.flags(2) + m.dims({1, 1}) + x + fields + m.u32(14) + m.u32(4000) + m.matrix("")));
  EXPECT_NE(e.find("its field 0 declares 4000 bytes, more than the 8 left in it"), std::string::npos) << e;
  // Subelements: a small element of 6 bytes, flags of another size, dims of 9 bytes, text longer
  // than its dims, a data element past its array.
  e = error(m.matrix(m.flags(6) + m.dims({1, 1}) + m.u32((6u << 16) | 1u) + "abcd" + m.element(9, std::string(8, '\0'))));
  EXPECT_NE(e.find("its name declares 6 bytes in a small element (at most 4)"), std::string::npos) << e;
  e = error(m.matrix(m.element(6, std::string(16, '\0')) + m.dims({1, 1}) + x));
  EXPECT_NE(e.find("its array flags are 16 bytes of type 6 (expected 8 bytes of miUINT32)"), std::string::npos) << e;
  e = error(m.matrix(m.flags(6) + m.element(5, std::string(9, '\0')) + x));
  EXPECT_NE(e.find("its dims are 9 bytes of type 5 (expected two or more miINT32)"), std::string::npos) << e;
  e = error(m.matrix(m.flags(4) + m.dims({1, 2}) + x + m.element(2, "abc")));
  EXPECT_NE(e.find("its characters are 3 bytes of type 2 for dims of 2 characters"), std::string::npos) << e;
  e = error(m.matrix(m.flags(6) + m.dims({1, 1}) + x + m.u32(9) + m.u32(822083590)));
  EXPECT_NE(e.find("its real part declares 822083590 bytes, the array holds 0 after its tag"), std::string::npos) << e;
  // Arrays nested 40 deep.
  std::string deep = m.matrix(m.flags(6) + m.dims({0, 0}) + x);
  for (int k = 0; k < 40; ++k) deep = m.matrix(m.flags(1) + m.dims({1, 1}) + (k == 39 ? x : m.small(1, "")) + deep);
  e = error(deep);
  EXPECT_NE(e.find("arrays nested more than 32 deep"), std::string::npos) << e;
}

// A cell array of 200000 empty cells (8-byte tags, 1.6 MB that compress to a few KB): over the
// limit of 100000 arrays a file may hold, refused before its cells are reserved.
TEST(Mat5, ArraysPerFileAreBounded) {
  MatBuilder m;
  std::string cells;
  for (int k = 0; k < 200000; ++k) cells += m.u32(14) + m.u32(0);
  const std::string body = m.matrix(m.flags(1) + m.dims({1, 200000}) + m.small(1, "c") + cells);
  const std::string z = zlib_compress(body);
  ASSERT_LT(z.size(), 20000u);
  const std::string e =
      error_of([&] { pd::parse_mat5(m.header() + m.u32(15) + m.u32(static_cast<uint32_t>(z.size())) + z, "f.mat"); });
  EXPECT_NE(e.find("array at byte 0 (in the compressed element at byte 128): more than 100000 arrays in the file"),
            std::string::npos)
      << e;
  // Empty cells count: two arrays of 60000 each are over the limit together.
  std::string half;
  for (int k = 0; k < 60000; ++k) half += m.u32(14) + m.u32(0);
  const std::string two = m.matrix(m.flags(1) + m.dims({1, 60000}) + m.small(1, "a") + half) +
                          m.matrix(m.flags(1) + m.dims({1, 60000}) + m.small(1, "b") + half);
  EXPECT_NE(error_of([&] { pd::parse_mat5(m.header() + two, "f.mat"); }).find("more than 100000 arrays in the file"),
            std::string::npos);
  // 1000 cells read.
  std::string few;
  for (int k = 0; k < 1000; ++k) few += m.u32(14) + m.u32(0);
  const auto v = pd::parse_mat5(m.header() + m.matrix(m.flags(1) + m.dims({1, 1000}) + m.small(1, "c") + few), "f.mat");
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].members.size(), 1000u);
}

TEST(Mat5, RefusesWhatItDoesNotRead) {
  MatBuilder m;
  const std::string x = m.small(1, "x");
  auto error = [&](const std::string& b) { return error_of([&] { pd::parse_mat5(b, "f.mat"); }); };
  EXPECT_NE(error(m.header(0x0200)).find("f.mat: a MATLAB v7.3 (HDF5) .mat file, which is not read"), std::string::npos);
  EXPECT_NE(error(m.header(0x0300)).find("not a MATLAB v5 .mat file (version 768 at byte 124, expected 256)"), std::string::npos);
  // A MATLAB v4 file: records without the v5 header.
  EXPECT_NE(error(std::string(200, '\0')).find("not a MATLAB v5 .mat file (no 'IM' or 'MI' byte-order mark at byte 126"),
            std::string::npos);
  EXPECT_NE(error("short").find("5 bytes, shorter than the 128-byte header"), std::string::npos);
  EXPECT_NE(error(m.header() + m.matrix(m.flags(5) + m.dims({2, 2}) + x)).find("it is a sparse array (class 5), which is not read"),
            std::string::npos);
  EXPECT_NE(error(m.header() + m.matrix(m.flags(3) + m.dims({1, 1}) + x)).find("it is a MATLAB object (class 3)"), std::string::npos);
  EXPECT_NE(error(m.header() + m.matrix(m.flags(17) + m.dims({1, 1}) + x)).find("its class is 17"), std::string::npos);
  EXPECT_NE(error(m.header() + m.element(9, std::string(8, '\0'))).find("element at byte 128: is of type 9"), std::string::npos);
  // A file with its header only has no variables.
  EXPECT_TRUE(pd::parse_mat5(m.header(), "f.mat").empty());
}

#ifdef PD_TEST_HAVE_MATIO
// libmatio as the independent party: what it writes (compressed or not, integer and single
// classes, text, cells) reads here as it wrote it, and what write_mat5 writes reads in libmatio.
TEST(Mat5, AgreesWithLibmatio) {
  const TempDir tmp("pd_mat5_matio");
  for (matio_compression z : {MAT_COMPRESSION_NONE, MAT_COMPRESSION_ZLIB}) {
    const std::string path = (tmp.dir / ("m" + std::to_string(static_cast<int>(z)) + ".mat")).string();
    mat_t* f = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
    ASSERT_NE(f, nullptr);
    double d[6] = {0.5, 1, 2, 3, 4, -5};
    int32_t i[3] = {-7, 0, 2147483647};
    float s[2] = {0.25f, -1e30f};
    char text[] = "cotton";
    size_t d23[2] = {2, 3}, d13[2] = {1, 3}, d12[2] = {1, 2}, d16[2] = {1, 6}, d11[2] = {1, 1};
    const char* names[] = {"poses", "ids", "text"};
    matvar_t* st = Mat_VarCreateStruct("info", 2, d11, names, 3);
    Mat_VarSetStructFieldByName(st, "poses", 0, Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d23, d, 0));
    Mat_VarSetStructFieldByName(st, "ids", 0, Mat_VarCreate(nullptr, MAT_C_INT32, MAT_T_INT32, 2, d13, i, 0));
    Mat_VarSetStructFieldByName(st, "text", 0, Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UTF8, 2, d16, text, 0));
    ASSERT_EQ(Mat_VarWrite(f, st, z), 0);
    Mat_VarFree(st);
    matvar_t* cells[2] = {Mat_VarCreate(nullptr, MAT_C_SINGLE, MAT_T_SINGLE, 2, d12, s, 0),
                          Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, d11, d, 0)};
    matvar_t* cell = Mat_VarCreate("c", MAT_C_CELL, MAT_T_CELL, 2, d12, cells, 0);
    ASSERT_EQ(Mat_VarWrite(f, cell, z), 0);
    Mat_VarFree(cell);
    Mat_Close(f);
    const std::vector<MatArray> v = pd::read_mat5(path);
    ASSERT_EQ(v.size(), 2u) << z;
    EXPECT_EQ(v[0].name, "info");
    EXPECT_EQ(v[0].field("poses")->dims, (std::vector<size_t>{2, 3}));
    EXPECT_EQ(v[0].field("poses")->values, std::vector<double>(d, d + 6));
    EXPECT_EQ(v[0].field("ids")->cls, MatClass::Int32);
    EXPECT_EQ(v[0].field("ids")->values, (std::vector<double>{-7, 0, 2147483647}));
    EXPECT_EQ(v[0].field("text")->text, "cotton");
    EXPECT_EQ(v[1].name, "c");
    ASSERT_EQ(v[1].members.size(), 2u);
    EXPECT_EQ(v[1].members[0].cls, MatClass::Single);
    EXPECT_EQ(v[1].members[0].values, (std::vector<double>{0.25, static_cast<double>(-1e30f)}));
    EXPECT_EQ(v[1].members[1].values, (std::vector<double>{0.5}));
  }
  // Ours, read by libmatio.
  const std::string path = (tmp.dir / "ours.mat").string();
  pd::write_mat5(path, {sample_struct()});
  mat_t* f = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  ASSERT_NE(f, nullptr);
  matvar_t* info = Mat_VarRead(f, "info");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->class_type, MAT_C_STRUCT);
  matvar_t* grid = Mat_VarGetStructFieldByName(info, "grid", 0);
  ASSERT_NE(grid, nullptr);
  ASSERT_EQ(grid->rank, 2);
  EXPECT_EQ(grid->dims[0], 2u);
  EXPECT_EQ(grid->dims[1], 3u);
  EXPECT_EQ(static_cast<const double*>(grid->data)[5], 6.0);
  matvar_t* label = Mat_VarGetStructFieldByName(info, "label", 0);
  ASSERT_NE(label, nullptr);
  EXPECT_EQ(std::string(static_cast<const char*>(label->data), label->nbytes), "cotton");
  matvar_t* people = Mat_VarGetStructFieldByName(info, "people", 0);
  ASSERT_NE(people, nullptr);
  matvar_t* bo = Mat_VarGetStructFieldByName(people, "name", 1);
  ASSERT_NE(bo, nullptr);
  EXPECT_EQ(std::string(static_cast<const char*>(bo->data), bo->nbytes), "Bo");
  Mat_VarFree(info);
  Mat_Close(f);
}
#endif
