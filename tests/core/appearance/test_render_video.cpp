// Renders to files (core/appearance/render_video.h) and the torch-free neural facade
// (core/appearance/neural_look.h): a look made here from the shipped renderer prior, rendered at
// any camera, re-draped only when the body changes; stills and videos written frame by frame, a
// cancelled render leaving nothing; render-outfit's turntable and pose-sequence videos, neural
// and from a session's points.
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/appearance/neural_look.h"
#include "core/appearance/render_video.h"
#include "core/fit/fit_session.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using pd_test::error_of;
using pd_test::has;

namespace {

const std::string& prior_look() {  // one per test process (ctest: one per TEST)
  static const std::string path = [] {
    const std::string p = process_temp_dir("pd_render_video_look") + "/look.pt";
    pd::write_prior_appearance(p, 5);
    return p;
  }();
  return path;
}

pd::Camera framing(int w, int h, double yaw) {
  const pd::Body body(pd::default_body_path());
  pd::Bounds b;
  b.add(body.pose(pd::pose_preset("a-pose")).vertices);
  return pd::framing_camera(b, w, h, yaw);
}

size_t count(const pd::ImageU8& alpha, int above) {
  size_t n = 0;
  for (uint8_t v : alpha.data) n += v > above;
  return n;
}

}  // namespace

TEST(NeuralLook, RendersAtTheCameraSizeAndReDrapesOnlyWhenTheBodyChanges) {
  pd::NeuralLook look;
  EXPECT_FALSE(look.loaded());
  EXPECT_TRUE(has(error_of([&] { look.render(pd::pose_preset("a-pose"), framing(64, 48, 0)); }), "no appearance"));
  look.load(prior_look());
  ASSERT_TRUE(look.loaded());
  EXPECT_TRUE(look.has_points());
  const pd::BodyParams a = pd::pose_preset("a-pose");
  const pd::NeuralLook::Frame f = look.render(a, framing(96, 64, 0));
  EXPECT_EQ(f.rgb.width, 96);
  EXPECT_EQ(f.rgb.height, 64);
  EXPECT_EQ(f.rgb.channels, 3);
  ASSERT_EQ(f.person.channels, 1);
  ASSERT_EQ(f.person.data.size(), 96u * 64u);
  EXPECT_GT(f.drape_ms, 0.0);
  // The person mask covers the body in the middle more than the empty corners.
  EXPECT_GT(f.person.at(48, 32), f.person.at(1, 1));
  EXPECT_GT(count(f.person, 127), 96u * 64u / 50);
  // Same body, another camera: the kept drape; another pose: re-draped.
  const pd::NeuralLook::Frame side = look.render(a, framing(96, 64, 90));
  EXPECT_EQ(side.drape_ms, 0.0);
  const pd::NeuralLook::Frame walk = look.render(pd::pose_preset("walk"), framing(96, 64, 90));
  EXPECT_GT(walk.drape_ms, 0.0);
  // The side view of a body is narrower than the front view.
  EXPECT_LT(count(side.person, 127), count(f.person, 127));

  const pd::ImageU8 c = pd::composite_person(f, {10, 200, 30});
  EXPECT_EQ(c.at(1, 1, 1) > 150, f.person.at(1, 1) < 40);
  const pd::ImageU8 rgba = pd::neural_rgba(f, /*cloth=*/false);
  ASSERT_EQ(rgba.channels, 4);
  EXPECT_EQ(rgba.at(48, 32, 3), f.person.at(48, 32));
  EXPECT_TRUE(has(error_of([&] { look.render(a, framing(4, 4, 0)); }), "outside 8..4096"));
  EXPECT_TRUE(has(error_of([&] { pd::NeuralLook().load((fs::temp_directory_path() / "missing_look.pt").string()); }),
                  "missing_look.pt"));
}

TEST(NeuralLook, ItsTwoStagesRunOnTwoThreadsAndAPoseRendersOnlyThroughItsOwnLook) {
  pd::NeuralLook look, other;
  look.load(prior_look());
  other.load(prior_look());
  const pd::Camera cam = framing(96, 64, 0);
  const pd::NeuralLook::Frame whole = look.render(pd::pose_preset("walk"), cam);
  // pose(): a new body drapes, the same body again reuses the scene.
  const pd::NeuralLook::Posed a = look.pose(pd::pose_preset("a-pose"));
  EXPECT_GT(a.drape_ms, 0.0);
  const pd::NeuralLook::Posed again = look.pose(pd::pose_preset("a-pose"));
  EXPECT_EQ(again.drape_ms, 0.0);
  EXPECT_EQ(again.scene, a.scene);
  // One thread renders the a-pose while this one drapes the walk: the same pictures as one
  // thread doing both (the staged frame equals render(params, camera)).
  pd::NeuralLook::Frame fa;
  std::thread renderer([&] { fa = look.render(a, cam); });
  const pd::NeuralLook::Posed walk = look.pose(pd::pose_preset("walk"));
  renderer.join();
  EXPECT_GT(walk.drape_ms, 0.0);
  const pd::NeuralLook::Frame fw = look.render(walk, cam);
  EXPECT_EQ(fw.rgb.data, whole.rgb.data);
  EXPECT_EQ(fw.person.data, whole.person.data);
  EXPECT_EQ(fa.drape_ms, a.drape_ms);
  EXPECT_EQ(fa.rgb.data, look.render(pd::pose_preset("a-pose"), cam).rgb.data);
  EXPECT_NE(fa.person.data, fw.person.data);  // the walk is another silhouette
  // A pose of another look, or none, is refused by name.
  EXPECT_TRUE(has(error_of([&] { other.render(a, cam); }), "another appearance"));
  EXPECT_TRUE(has(error_of([&] { look.render(pd::NeuralLook::Posed{}, cam); }), "another appearance"));
  EXPECT_TRUE(has(error_of([&] { pd::NeuralLook().pose(pd::pose_preset("a-pose")); }), "no appearance"));
}

TEST(RenderVideo, WritesStillsAndVideosFrameByFrameAndACancelLeavesNothing) {
  TempDir tmp("pd_render_video");
  int made = 0;
  const auto frame = [&](int i) {
    ++made;
    return pd::ImageU8{64, 48, 3, std::vector<uint8_t>(64 * 48 * 3, uint8_t(10 * i))};
  };
  const pd::RenderOutput v = pd::write_render((tmp.dir / "v.mp4").string(), 9, 15, frame);
  EXPECT_EQ(made, 9);
  EXPECT_EQ(v.frames, 9);
  EXPECT_EQ(pd::video_frame_count(v.out), 9);
  const pd::RenderOutput s = pd::write_render((tmp.dir / "s.png").string(), 1, 30, frame);
  EXPECT_EQ(pd::load_image(s.out).width, 64);
  EXPECT_TRUE(has(error_of([&] { pd::write_render((tmp.dir / "s.png").string(), 3, 30, frame); }), "write a .mp4"));
  EXPECT_TRUE(has(error_of([&] { pd::write_render((tmp.dir / "s.gif").string(), 1, 30, frame); }), "s.gif"));
  const auto growing = [&](int i) { return pd::ImageU8{64 + 2 * i, 48, 3, std::vector<uint8_t>((64 + 2 * i) * 48 * 3, 0)}; };
  EXPECT_TRUE(has(error_of([&] { pd::write_render((tmp.dir / "g.mp4").string(), 3, 30, growing); }), "frame 1 is 66x48"));
  EXPECT_FALSE(fs::exists(tmp.dir / "g.mp4"));

  // A job cancelled after 3 frames: no file, nothing left in the folder.
  pd::Job job;
  std::atomic<int> drawn{0};
  job.start("render", [&](pd::JobContext& ctx) {
    pd::write_render((tmp.dir / "c.mp4").string(), 1000, 30,
                     [&](int i) {
                       if (++drawn == 3) job.cancel();
                       return frame(i);
                     },
                     &ctx);
  });
  job.wait();
  EXPECT_EQ(job.state(), pd::Job::State::Cancelled);
  EXPECT_LT(drawn.load(), 10);
  EXPECT_FALSE(fs::exists(tmp.dir / "c.mp4"));
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(tmp.dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);  // v.mp4, s.png
}

TEST(RenderVideo, PoseSequencesComeFromPresetsOrFiles) {
  const pd::PoseSequence loop = pd::render_pose_sequence("walk, sit", 12);
  ASSERT_EQ(loop.frames.size(), 12u);
  EXPECT_EQ(loop.frames[0].pose, pd::pose_preset("walk").pose);
  EXPECT_NE(loop.frames[6].pose, loop.frames[0].pose);
  TempDir tmp("pd_render_sequence");
  const std::string file = (tmp.dir / "seq.json").string();
  pd::save_pose_sequence(file, pd::pose_sequence_preset({"a-pose", "squat"}, 20, 24));
  const pd::PoseSequence f = pd::render_pose_sequence(file, 8);
  EXPECT_EQ(f.frames.size(), 8u);
  EXPECT_DOUBLE_EQ(f.fps, 24);
  EXPECT_EQ(pd::render_pose_sequence(file, 0).frames.size(), 20u);
  EXPECT_DOUBLE_EQ(pd::render_pose_sequence(file, 0, 10).fps, 10);
  const std::string e = error_of([&] { pd::render_pose_sequence("walk,dance", 10); });
  EXPECT_TRUE(has(e, "'dance' is neither a file nor a pose preset") && has(e, "walk")) << e;
  EXPECT_TRUE(has(error_of([&] { pd::render_pose_sequence((tmp.dir / "none.json").string(), 10); }), "none.json"));
}

TEST(RenderOutfitCli, WritesNeuralTurntableAndSessionSequenceVideos) {
  TempDir tmp("pd_render_outfit_cli");
  int rc = 0;
  const std::string turn = (tmp.dir / "turn.mp4").string();
  std::string out = pd_test::run_cli("render-outfit --appearance " + prior_look() +
                                         " --turntable --frames 6 --fps 12 --size 64 --out " + turn,
                                     &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_TRUE(has(out, "\"frames\":6") && has(out, "\"renderer\":\"neural\"")) << out;
  ASSERT_EQ(pd::video_frame_count(turn), 6);
  const pd::ImageU8 f0 = pd::read_video_frame(turn, 0), f3 = pd::read_video_frame(turn, 3);
  EXPECT_EQ(f0.width, 64);
  EXPECT_EQ(f0.height, 64);
  double d = 0;
  for (size_t i = 0; i < f0.data.size(); ++i) d += std::abs(int(f0.data[i]) - int(f3.data[i]));
  EXPECT_GT(d / f0.data.size(), 2.0) << "the front and the back view look the same";

  // A session's points over the shaded body on a preset loop (no appearance).
  pd::FitSession s;
  s.inputs.image = (tmp.dir / "photo.png").string();
  pd::save_image(s.inputs.image, pd::ImageU8{256, 256, 3, std::vector<uint8_t>(256 * 256 * 3, 90)});
  s.image_width = s.image_height = 256;
  s.crop.scale = 1.0;
  s.crop.size = 256;
  s.camera = s.camera_original = pd::Camera::front_view(256, 256);
  s.body = pd::pose_preset("a-pose");
  s.body_path = pd::default_body_path();
  s.code = {0.2f, -0.3f, 0.1f, 0.4f, 0.0f, -0.1f, 0.2f, 0.05f};
  s.points.assign(8192 * 3, 0.0f);
  pd::save_session((tmp.dir / "session").string(), s);
  const std::string seq = (tmp.dir / "seq.mp4").string();
  out = pd_test::run_cli("render-outfit --session " + (tmp.dir / "session").string() +
                             " --sequence walk,sit --frames 4 --size 80 --out " + seq,
                         &rc);
  ASSERT_EQ(rc, 0) << out;
  EXPECT_TRUE(has(out, "\"renderer\":\"points\"")) << out;
  EXPECT_EQ(pd::video_frame_count(seq), 4);
  EXPECT_EQ(pd::read_video_frame(seq, 2).width, 80);

  // Errors name what is wrong and leave no file.
  out = pd_test::run_cli("render-outfit --appearance " + prior_look() + " --turntable --size 65 --out " +
                             (tmp.dir / "odd.mp4").string(), &rc);
  EXPECT_NE(rc, 0);
  EXPECT_TRUE(has(out, "even")) << out;
  out = pd_test::run_cli("render-outfit --appearance " + prior_look() + " --size 64 --out " + (tmp.dir / "x.mp4").string(), &rc);
  EXPECT_NE(rc, 0);
  EXPECT_TRUE(has(out, "--turntable or --sequence")) << out;
  out = pd_test::run_cli("render-outfit --size 64 --out " + (tmp.dir / "x.png").string(), &rc);
  EXPECT_NE(rc, 0);
  EXPECT_TRUE(has(out, "--appearance or --session")) << out;
  EXPECT_FALSE(fs::exists(tmp.dir / "odd.mp4"));
  EXPECT_FALSE(fs::exists(tmp.dir / "x.mp4"));
}
