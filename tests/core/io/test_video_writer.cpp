// The one video writer (core/io/image.h VideoWriter): what it writes OpenCV reads back with the
// frame count, size and colours written; an unfinished writer leaves no file and the old one
// as it was; bad sizes, extensions and frames are errors naming the file.
// Built into test_core_io when the image library (OpenCV) is (PD_TEST_HAVE_IMAGE).
#ifdef PD_TEST_HAVE_IMAGE
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/io/image.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using pd_test::error_of;
using pd_test::has;

namespace {

// Frame i: a left half of grey 20 + 30 i, a right half of a colour that changes with i.
pd::ImageU8 test_frame(int w, int h, int i) {
  pd::ImageU8 f{w, h, 3, std::vector<uint8_t>(size_t(w) * h * 3)};
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool left = x < w / 2;
      f.at(x, y, 0) = uint8_t(left ? 20 + 30 * i : 200);
      f.at(x, y, 1) = uint8_t(left ? 20 + 30 * i : 40 + 20 * i);
      f.at(x, y, 2) = uint8_t(left ? 20 + 30 * i : 60);
    }
  return f;
}

double mean_abs_diff(const pd::ImageU8& a, const pd::ImageU8& b) {
  double d = 0;
  for (size_t i = 0; i < a.data.size(); ++i) d += std::abs(int(a.data[i]) - int(b.data[i]));
  return d / double(a.data.size());
}

std::vector<std::string> files_in(const fs::path& dir) {
  std::vector<std::string> r;
  for (const auto& e : fs::directory_iterator(dir)) r.push_back(e.path().filename().string());
  return r;
}

}  // namespace

TEST(VideoWriter, Mp4AndAviReadBackWithTheFramesSizeAndColoursWritten) {
  TempDir tmp("pd_video_writer");
  for (const std::string name : {"clip.mp4", "clip.avi"}) {
    const std::string path = (tmp.dir / "sub" / name).string();  // a missing folder is created
    const int W = 96, H = 64, N = 7;
    {
      pd::VideoWriter w(path, W, H, 12.0);
      EXPECT_FALSE(w.codec().empty());
      for (int i = 0; i < N; ++i) w.write(test_frame(W, H, i));
      EXPECT_EQ(w.frames(), N);
      EXPECT_FALSE(fs::exists(path)) << "the file appears only when finished";
      w.finish();
      std::cout << name << ": codec " << w.codec() << "\n";
    }
    ASSERT_TRUE(fs::exists(path));
    EXPECT_EQ(pd::video_frame_count(path), N) << name;
    for (int i : {0, 3, N - 1}) {
      const pd::ImageU8 f = pd::read_video_frame(path, i);
      ASSERT_EQ(f.width, W);
      ASSERT_EQ(f.height, H);
      // Lossy, but each frame is closest to the one written at its index.
      const double own = mean_abs_diff(f, test_frame(W, H, i));
      EXPECT_LT(own, 12.0) << name << " frame " << i;
      for (int j = 0; j < N; ++j)
        if (j != i) EXPECT_LT(own, mean_abs_diff(f, test_frame(W, H, j))) << name << " frame " << i << " vs " << j;
    }
    EXPECT_EQ(files_in(tmp.dir / "sub").size(), name == "clip.mp4" ? 1u : 2u) << "no temporary file left";
  }
}

TEST(VideoWriter, AnUnfinishedVideoLeavesNoFileAndTheOldOneAsItWas) {
  TempDir tmp("pd_video_unfinished");
  const std::string path = (tmp.dir / "out.mp4").string();
  std::ofstream(path) << "old";
  {
    pd::VideoWriter w(path, 32, 32, 30);
    w.write(test_frame(32, 32, 1));
    w.write(test_frame(32, 32, 2));
  }  // destroyed without finish(): a cancelled render
  std::ifstream in(path);
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(s, "old");
  EXPECT_EQ(files_in(tmp.dir).size(), 1u);
}

TEST(VideoWriter, BadSizesExtensionsAndFramesAreErrorsNamingTheFile) {
  TempDir tmp("pd_video_bad");
  const std::string mp4 = (tmp.dir / "v.mp4").string();
  EXPECT_TRUE(has(error_of([&] { pd::VideoWriter(mp4, 65, 48, 30); }), "must be even"));
  EXPECT_TRUE(has(error_of([&] { pd::VideoWriter(mp4, 8, 8, 30); }), "outside 16..8192"));
  EXPECT_TRUE(has(error_of([&] { pd::VideoWriter(mp4, 64, 48, 0); }), "frame rate"));
  const std::string png = (tmp.dir / "v.png").string();
  EXPECT_TRUE(has(error_of([&] { pd::VideoWriter(png, 64, 48, 30); }), "v.png: a video file must end in .mp4 or .avi"));
  EXPECT_TRUE(has(error_of([&] { pd::VideoWriter(tmp.dir.string() + "/", 64, 48, 30); }), ".mp4"));
  pd::VideoWriter w(mp4, 64, 48, 30);
  const std::string e = error_of([&] { w.write(test_frame(48, 48, 0)); });
  EXPECT_TRUE(has(e, "v.mp4") && has(e, "48x48") && has(e, "64x48")) << e;
  EXPECT_TRUE(has(error_of([&] { w.finish(); }), "no frame was written"));
  EXPECT_FALSE(fs::exists(mp4));
  // RGBA and grey frames are taken (alpha dropped).
  pd::ImageU8 rgba{64, 48, 4, std::vector<uint8_t>(64 * 48 * 4, 128)};
  pd::ImageU8 grey{64, 48, 1, std::vector<uint8_t>(64 * 48, 50)};
  w.write(rgba);
  w.write(grey);
  w.finish();
  EXPECT_EQ(pd::video_frame_count(mp4), 2);
  EXPECT_NEAR(pd::read_video_frame(mp4, 1).at(10, 10, 1), 50, 8);
}

#endif  // PD_TEST_HAVE_IMAGE
