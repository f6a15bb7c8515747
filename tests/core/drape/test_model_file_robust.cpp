// Corrupt draping-model files: a bit flip, NaN weights, a truncated file, a missing record,
// a garbage body given for the fingerprint check. Each is a one-line pd::Error naming the file.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <limits>

#include "core/body/body.h"
#include "core/io/torch_archive.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "drape_test_data.h"
#include "tests/test_util.h"

using pd_test::error_of;
#include "tests/temp_dir.h"

namespace fs = std::filesystem;

namespace {

std::string saved_model(const std::string& dir, const std::string& name) {
  pd::DrapeModel m = pd::make_drape_model(tiny_config(), 3, 0.1, 7);
  const std::string path = dir + "/" + name;
  pd::save_drape_model(m, path);
  return path;
}

uint32_t le16(const std::string& b, size_t at) {
  return static_cast<uint8_t>(b[at]) | (static_cast<uint8_t>(b[at + 1]) << 8);
}

}  // namespace

TEST(ModelFileRobust, BitFlipInATensorRecordIsACrcError) {
  const std::string dir = process_temp_dir("pd_model_robust_flip");
  const std::string path = saved_model(dir, "m.pt");
  ASSERT_EQ(error_of([&] { pd::load_drape_model(path); }), "");
  std::string b = pd::read_file(path);
  // The local header of the first tensor storage record ("<archive>/data/0"): flip a bit
  // in its payload (after the name and the alignment padding of the extra field).
  const size_t name_at = b.find("/data/0");
  ASSERT_NE(name_at, std::string::npos);
  const size_t lh = b.rfind("PK\x03\x04", name_at);
  ASSERT_NE(lh, std::string::npos);
  const size_t data_at = lh + 30 + le16(b, lh + 26) + le16(b, lh + 28);
  b[data_at + 2] ^= 0x04;
  pd::write_file_atomic(dir + "/flip.pt", b);
  std::string e = error_of([&] { pd::load_drape_model(dir + "/flip.pt"); });
  EXPECT_NE(e.find("flip.pt"), std::string::npos) << e;
  EXPECT_NE(e.find("CRC mismatch"), std::string::npos) << e;
}

TEST(ModelFileRobust, NanWeightsOrCodesAreRefusedAtLoad) {
  const std::string dir = process_temp_dir("pd_model_robust_nan");
  pd::DrapeModel m = pd::make_drape_model(tiny_config(), 3, 0.1, 7);
  {
    torch::NoGradGuard ng;
    auto params = m.net->named_parameters();
    ASSERT_GT(params.size(), 0u);
    params[params.size() / 2].value().view(-1)[0] = std::numeric_limits<float>::quiet_NaN();
  }
  pd::save_drape_model(m, dir + "/nan.pt");
  std::string e = error_of([&] { pd::load_drape_model(dir + "/nan.pt"); });
  EXPECT_NE(e.find("nan.pt: parameter '"), std::string::npos) << e;
  EXPECT_NE(e.find("NaN or infinite"), std::string::npos) << e;
  pd::DrapeModel c = pd::make_drape_model(tiny_config(), 3, 0.1, 7);
  c.codes[1][2] = std::numeric_limits<float>::infinity();
  pd::save_drape_model(c, dir + "/inf.pt");
  e = error_of([&] { pd::load_drape_model(dir + "/inf.pt"); });
  EXPECT_NE(e.find("inf.pt: codes"), std::string::npos) << e;
}

TEST(ModelFileRobust, TruncatedEmptyGarbageAndIncompleteFilesAreOneLineErrors) {
  const std::string dir = process_temp_dir("pd_model_robust_cut");
  const std::string path = saved_model(dir, "m.pt");
  const std::string b = pd::read_file(path);
  for (size_t n : {size_t(0), size_t(100), b.size() / 3, b.size() / 2, b.size() - 30}) {
    pd::write_file_atomic(dir + "/cut.pt", b.substr(0, n));
    std::string e = error_of([&] { pd::load_drape_model(dir + "/cut.pt"); });
    EXPECT_NE(e.find("cut.pt"), std::string::npos) << n << ": " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << n << ": " << e;  // no libtorch backtrace
  }
  std::ofstream(dir + "/junk.pt", std::ios::binary) << std::string(4096, '\x5a');
  std::string e = error_of([&] { pd::load_drape_model(dir + "/junk.pt"); });
  EXPECT_NE(e.find("not a PointDrape draping model"), std::string::npos) << e;
  // A well-formed archive without the records of a model.
  torch::serialize::OutputArchive ar;
  ar.write("config", pd::string_tensor(tiny_config().json));
  pd::save_archive_atomic(ar, dir + "/partial.pt");
  e = error_of([&] { pd::load_drape_model(dir + "/partial.pt"); });
  EXPECT_NE(e.find("partial.pt: malformed draping model"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  fs::create_directories(dir + "/folder.pt");
  EXPECT_NE(error_of([&] { pd::load_drape_model(dir + "/folder.pt"); }).find("is a directory"), std::string::npos);
}

TEST(ModelFileRobust, TorchMessagesLoseTheirBacktrace) {
  try {
    TORCH_CHECK(false, "Storage size calculation overflowed");
  } catch (const std::exception& ex) {
    const std::string s = pd::torch_error_text(ex);
    EXPECT_NE(s.find("Storage size calculation overflowed"), std::string::npos) << s;
    EXPECT_EQ(s.find('\n'), std::string::npos) << s;
  }
}

TEST(ModelFileRobust, GarbageBodyFileIsNotCalledAnotherBody) {
  const std::string dir = process_temp_dir("pd_model_robust_body");
  const std::string path = saved_model(dir, "m.pt");
  std::ofstream(dir + "/garbage.npz", std::ios::binary) << std::string(300, 'g');
  std::string e = error_of([&] { pd::load_drape_model(path, dir + "/garbage.npz"); });
  EXPECT_NE(e.find("garbage.npz"), std::string::npos) << e;
  EXPECT_NE(e.find("not an .npz archive"), std::string::npos) << e;
  EXPECT_EQ(e.find("another body"), std::string::npos) << e;
  // A real body other than the model's still gets the "another body" message.
  e = error_of([&] { pd::load_drape_model(path, pd::default_body_path()); });
  EXPECT_NE(e.find("another body"), std::string::npos) << e;
}
