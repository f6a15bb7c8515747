#include <gtest/gtest.h>

#include <filesystem>

#include "core/io/npy_tensor.h"
#include "core/io/npz.h"
#include "core/util/error.h"
#include "core/util/files.h"

namespace fs = std::filesystem;

namespace {

pd::NpzArchive sample_archive() {
  pd::NpzArchive a;
  a["floats"] = pd::NpyArray::from_floats({1.5f, -2.0f, 3.25f, 0.0f, 1e-8f, 7.0f}, {2, 3});
  a["doubles"] = pd::NpyArray::from_doubles({3.141592653589793, -1e300}, {2});
  a["ints"] = pd::NpyArray::from_ints({-5, 0, 1LL << 40}, {3, 1});
  a["int32"] = pd::NpyArray::from_int32({7}, {});
  a["empty"] = pd::NpyArray::from_floats({}, {0, 3});
  return a;
}

}  // namespace

TEST(Npz, RoundTripKeepsDtypeShapeAndBytes) {
  pd::NpzArchive a = sample_archive();
  std::string bytes = pd::serialize_npz(a);
  pd::NpzArchive b = pd::parse_npz(bytes, "mem.npz");
  ASSERT_EQ(b.size(), a.size());
  for (const auto& [k, v] : a) {
    ASSERT_TRUE(b.count(k)) << k;
    EXPECT_EQ(b[k].dtype, v.dtype) << k;
    EXPECT_EQ(b[k].shape, v.shape) << k;
    EXPECT_EQ(b[k].data, v.data) << k;
  }
  EXPECT_EQ(b["int32"].as_int(0), 7);
  EXPECT_EQ(b["ints"].to_ints()[2], 1LL << 40);
  EXPECT_DOUBLE_EQ(b["doubles"].as_double(0), 3.141592653589793);
  // Deterministic bytes: the same arrays serialise identically, and a re-save of
  // what was read is byte-identical.
  EXPECT_EQ(pd::serialize_npz(b), bytes);
}

TEST(Npz, NpyHeaderIsAlignedAndParsable) {
  pd::NpyArray a = pd::NpyArray::from_floats({1, 2, 3}, {3});
  std::string s = pd::serialize_npy(a);
  ASSERT_GT(s.size(), 10u);
  size_t hlen = static_cast<unsigned char>(s[8]) | (static_cast<unsigned char>(s[9]) << 8);
  EXPECT_EQ((10 + hlen) % 64, 0u);
  EXPECT_EQ(s[10 + hlen - 1], '\n');
  EXPECT_NE(s.find("'shape': (3,)"), std::string::npos);
  pd::NpyArray b = pd::parse_npy(s, "x.npy");
  EXPECT_EQ(b.to_floats(), (std::vector<float>{1, 2, 3}));
}

TEST(Npz, ReadsDeflatedZip64FortranAndBigEndianEntries) {
  // Written by Python's zipfile like numpy.savez_compressed (tests/core/io/data/make_fixture.py).
  pd::NpzArchive a = pd::read_npz(std::string(PD_SOURCE_DIR) + "/tests/core/io/data/numpy_style.npz");
  ASSERT_EQ(a.size(), 4u);
  const pd::NpyArray& f = a.at("f64_fortran");
  EXPECT_EQ(f.dtype, "<f8");
  ASSERT_EQ(f.shape, (std::vector<int64_t>{2, 3}));
  std::vector<float> fv = f.to_floats();
  EXPECT_EQ(fv, (std::vector<float>{0, 1, 2, 10, 11, 12}));
  EXPECT_EQ(a.at("i32").to_ints(), (std::vector<int64_t>{-1, 0, 7, 2147483647}));
  const pd::NpyArray& u = a.at("u32_big");
  EXPECT_EQ(u.dtype, "<u4");
  EXPECT_EQ(u.to_ints(), (std::vector<int64_t>{1, 2, 3, 4294967295LL}));
  EXPECT_TRUE(a.at("scalar").shape.empty());
  EXPECT_EQ(a.at("scalar").as_int(0), 42);
}

TEST(Npz, TruncatedOrCorruptDataIsAClearError) {
  std::string bytes = pd::serialize_npz(sample_archive());
  for (size_t cut : {bytes.size() / 2, bytes.size() - 5, size_t(10)}) {
    try {
      pd::parse_npz(bytes.substr(0, cut), "cut.npz");
      FAIL() << "expected pd::Error for a file cut at " << cut;
    } catch (const pd::Error& e) {
      std::string msg = e.what();
      EXPECT_NE(msg.find("cut.npz"), std::string::npos) << msg;
    }
  }
  // One flipped payload byte: CRC mismatch names the entry.
  std::string bad = bytes;
  size_t at = bad.find("floats.npy") + 10 + 80;
  bad[at] ^= 0x5a;
  try {
    pd::parse_npz(bad, "bad.npz");
    FAIL() << "expected a CRC error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("floats.npy"), std::string::npos) << e.what();
  }
  EXPECT_THROW(pd::parse_npy("\x93NUMPY\x01", "x.npy"), pd::Error);
  EXPECT_THROW(pd::parse_npz("PK not a zip at all, just text that is long enough", "t.npz"), pd::Error);
}

TEST(Npz, TensorConversionRoundTrip) {
  torch::Tensor t = torch::arange(12, torch::kFloat64).reshape({3, 4}).t();  // non-contiguous
  pd::NpyArray a = pd::tensor_to_npy(t);
  EXPECT_EQ(a.dtype, "<f8");
  EXPECT_EQ(a.shape, (std::vector<int64_t>{4, 3}));
  torch::Tensor back = pd::npy_to_tensor(a, "t");
  EXPECT_TRUE(torch::equal(back, t.contiguous()));
  torch::Tensor i = torch::tensor({1, -2, 3}, torch::kInt32);
  EXPECT_TRUE(torch::equal(pd::npy_to_tensor(pd::tensor_to_npy(i), "i"), i));
  pd::NpyArray s;
  s.dtype = "<U4";
  s.shape = {1};
  s.data = std::string(16, '\0');
  EXPECT_THROW(pd::npy_to_tensor(s, "strings"), pd::Error);
}

TEST(Npz, FileWriteIsAtomicAndReadable) {
  fs::path dir = fs::temp_directory_path() / "pd_test_npz";
  fs::remove_all(dir);
  std::string path = (dir / "a.npz").string();
  pd::write_npz(path, sample_archive());
  pd::NpzArchive b = pd::read_npz(path);
  EXPECT_EQ(b.at("floats").to_floats()[2], 3.25f);
  EXPECT_THROW(pd::read_npz((dir / "missing.npz").string()), pd::Error);
  fs::remove_all(dir);
}
