// The capture trainer end to end on a tiny synthetic capture (make-capture): a tiny renderer
// overfits its frames, the appearance file it writes loads and renders on a new pose, and a
// resumed run continues from its checkpoint.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/appearance/appearance_file.h"
#include "core/appearance/capture_train.h"
#include "core/appearance/neural_render.h"
#include "core/eval/eval_appearance.h"
#include "core/eval/make_capture.h"
#include "core/io/image.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"

namespace fs = std::filesystem;
using namespace pd;

namespace {

fs::path temp_dir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("pd_test_capture_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A tiny capture, a tiny renderer and a short, augmentation-free training config.
struct TinySetup {
  fs::path dir;
  std::string capture, renderer, config;
  // Trainer options for this capture: a fresh tiny renderer, the short config, `out` in dir.
  CaptureTrainOptions options(const std::string& out, uint64_t seed) const {
    CaptureTrainOptions o;
    o.captures = {capture};
    o.out = (dir / out).string();
    o.no_init = true;
    o.renderer_config = renderer;
    o.config = config;
    o.seed = seed;
    return o;
  }
};
TinySetup tiny_setup(const std::string& name) {
  TinySetup s;
  s.dir = temp_dir(name);
  MakeCaptureOptions mc;
  mc.out = (s.dir / "capture").string();
  mc.outfit = 0;
  mc.outfit_class = "skirt";
  mc.seed = 11;
  mc.frames = 4;
  mc.heldout_camera = 1;
  mc.heldout_pose = 1;
  mc.slow = 2;
  mc.size = 64;
  make_capture(mc);
  s.capture = mc.out;
  s.renderer = (s.dir / "renderer.json").string();
  write_file_atomic(s.renderer, R"({"version": 1, "in_channels": 10, "filters": [16, 32], "block": "conv_bn_relu",
                                    "convs_per_block": 1, "mask_channels": 2})");
  s.config = (s.dir / "train.json").string();
  write_file_atomic(s.config, R"({"version": 1, "size": 64, "iterations": 200, "batch": 2, "descriptor_dim": 8,
    "lr_renderer": 3e-3, "lr_descriptors": 5e-2,
    "augment": {"rotate_deg": 0, "translate": 0, "scale_min": 1, "scale_max": 1, "random_background": false},
    "eval_every": 100, "eval_frames": 2, "checkpoint_every": 100,
    "code_fit": {"views": 2, "seed_views": 1, "joint_iterations": 5, "coarse_iterations": 10, "refine_iterations": 5}})");
  return s;
}

}  // namespace

TEST(CaptureAppearance, ATinyCaptureOverfitsAndItsFileRendersOnANewPose) {
  TinySetup s = tiny_setup("overfit");
  CaptureTrainOptions o = s.options("look.pt", 1);
  CaptureTrainResult r = capture_appearance(o);
  ASSERT_EQ(r.loss_curve.size(), 200u);
  // Mean of the first and last 10 iterations: the loss falls at least 10x.
  double first = 0, last = 0;
  for (int i = 0; i < 10; ++i) {
    first += r.loss_curve[i] / 10;
    last += r.loss_curve[r.loss_curve.size() - 1 - i] / 10;
  }
  std::printf("tiny capture: loss %.4f -> %.4f\n", first, last);
  EXPECT_LT(last, first / 10);
  ASSERT_FALSE(r.log.empty());
  EXPECT_TRUE(r.log.back().contains("heldout_ssim"));
  EXPECT_FALSE(fs::exists(o.out + ".ckpt"));  // removed once the file is written

  // The file holds what was trained and renders on another pose.
  Appearance a = load_appearance(o.out, default_body_path());
  EXPECT_EQ(a.point_descriptors.size(1), 8);
  EXPECT_TRUE(torch::allclose(a.point_descriptors, r.appearance.point_descriptors));
  EXPECT_EQ(a.code, r.appearance.code);
  AppearanceRenderer renderer(o.out);
  BodyParams p = pose_preset("walk");
  Camera cam = Camera::orbit_view(64, 64, {0.0, 0.0, 0.0}, 2.0, 30.0);
  auto frame = renderer.render(p, cam);
  EXPECT_EQ(frame.rgb.width, 64);
  EXPECT_GT(frame.person.count(), 50u);
  EXPECT_LT(frame.person.count(), 64u * 64u / 2);

  // render-outfit: a held-out frame's truth next to the render, and a preset pose from the side.
  const std::string side_by_side = (s.dir / "frame.png").string(), side = (s.dir / "side.png").string();
  const std::string bin = PD_TEST_BINARY;
  ASSERT_EQ(std::system((bin + " render-outfit --appearance " + o.out + " --capture " + s.capture +
                         " --frame heldout_pose/0000 --size 64 --out " + side_by_side + " > /dev/null 2>&1")
                            .c_str()),
            0);
  ImageU8 sbs = load_image(side_by_side);
  EXPECT_EQ(sbs.width, 2 * 64 + 4);
  EXPECT_EQ(sbs.height, 64);
  ASSERT_EQ(std::system((bin + " render-outfit --appearance " + o.out + " --pose walk --camera side --size 64 --out " +
                         side + " > /dev/null 2>&1")
                            .c_str()),
            0);
  EXPECT_EQ(load_image(side).width, 64);
  // A frame that is not in the capture is an error, and nothing is written.
  EXPECT_NE(std::system((bin + " render-outfit --appearance " + o.out + " --capture " + s.capture +
                         " --frame heldout_pose/0099 --out " + (s.dir / "none.png").string() + " > /dev/null 2>&1")
                            .c_str()),
            0);
  EXPECT_FALSE(fs::exists(s.dir / "none.png"));
  fs::remove_all(s.dir);
}

TEST(CaptureAppearance, ACancelledCaptureResumesFromItsCheckpoint) {
  TinySetup s = tiny_setup("resume");
  CaptureTrainOptions o = s.options("look.pt", 2);
  const std::string ckpt = o.out + ".ckpt";
  // Cancelled after 80 iterations: the checkpoint keeps what was trained, no file is written.
  {
    Job job;
    job.start("capture", [&](JobContext& ctx) { capture_appearance(o, &ctx); });
    while (job.running()) {
      JobProgress p = job.progress();
      if (p.message == "capture" && p.step >= 80) job.cancel();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    job.wait();
    EXPECT_EQ(job.state(), Job::State::Cancelled) << job.error();
  }
  ASSERT_TRUE(fs::exists(ckpt));
  EXPECT_FALSE(fs::exists(o.out));
  o.resume = true;
  CaptureTrainResult r = capture_appearance(o);
  const size_t done_before = 200 - r.loss_curve.size();
  EXPECT_GE(done_before, 80u);
  EXPECT_LT(done_before, 200u);
  // The resumed run starts where the first stopped, not from a fresh renderer: its first loss is
  // well below a fresh run's first loss.
  o.resume = false;
  o.iterations = 1;
  o.out = (s.dir / "fresh.pt").string();
  CaptureTrainResult fresh = capture_appearance(o);
  ASSERT_EQ(fresh.loss_curve.size(), 1u);
  std::printf("resume: first loss %.4f (fresh %.4f)\n", r.loss_curve.front(), fresh.loss_curve.front());
  EXPECT_LT(r.loss_curve.front(), 0.5 * fresh.loss_curve.front());
  EXPECT_FALSE(fs::exists(ckpt));
  // Bad input: a capture folder without capture.json is a clear error naming it.
  CaptureTrainOptions bad = o;
  bad.captures = {(s.dir / "nothing").string()};
  try {
    capture_appearance(bad);
    FAIL() << "no error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("nothing"), std::string::npos) << e.what();
  }
  fs::remove_all(s.dir);
}

// A non-finite loss (here an l1 weight of 1e39: inf in float) stops the training with an error
// naming the iteration, before any step: a fresh run writes nothing; a resumed run leaves its
// checkpoint (the last good state) as it was, and --resume with a sane config continues from it.
TEST(CaptureAppearance, ANonFiniteLossStopsTheTrainingAndKeepsTheLastCheckpoint) {
  TinySetup s = tiny_setup("nonfinite");
  const std::string bad_config = (s.dir / "inf_loss.json").string();
  nlohmann::json cfg = nlohmann::json::parse(read_file(s.config));
  cfg["loss"] = {{"l1", 1e39}};
  write_file_atomic(bad_config, cfg.dump());
  CaptureTrainOptions o = s.options("look.pt", 4);
  const std::string ckpt = o.out + ".ckpt";
  CaptureTrainOptions bad = o;
  bad.config = bad_config;
  auto error_of = [](const CaptureTrainOptions& opts) -> std::string {
    try {
      capture_appearance(opts);
    } catch (const pd::Error& e) {
      return e.what();
    }
    return "";
  };
  // A fresh run: the first loss is inf.
  std::string e = error_of(bad);
  EXPECT_NE(e.find("capture-appearance: the loss or its gradient is not finite (loss inf) at iteration 1 of 200"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("nothing is written"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(o.out));
  EXPECT_FALSE(fs::exists(ckpt));
  // A few good iterations, cancelled: a checkpoint.
  {
    Job job;
    job.start("capture", [&](JobContext& ctx) { capture_appearance(o, &ctx); });
    while (job.running()) {
      if (job.progress().message == "capture" && job.progress().step >= 3) job.cancel();
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    job.wait();
    ASSERT_EQ(job.state(), Job::State::Cancelled) << job.error();
  }
  ASSERT_TRUE(fs::exists(ckpt));
  const std::string good = read_file(ckpt);
  // Resumed with the inf weight: stops at once, naming the checkpoint, which stays as it was.
  bad.resume = true;
  e = error_of(bad);
  EXPECT_NE(e.find("not finite (loss inf) at iteration "), std::string::npos) << e;
  EXPECT_NE(e.find("the checkpoint " + ckpt + " keeps iteration "), std::string::npos) << e;
  EXPECT_EQ(read_file(ckpt), good);
  EXPECT_FALSE(fs::exists(o.out));
  // The checkpoint is whole: the sane config resumes from it and finishes.
  o.resume = true;
  CaptureTrainResult r = capture_appearance(o);
  EXPECT_LT(r.loss_curve.size(), 200u);
  EXPECT_TRUE(fs::exists(o.out));
  for (double l : r.loss_curve) EXPECT_TRUE(std::isfinite(l));
  fs::remove_all(s.dir);
}

// The prior path and the benchmark: a renderer prior trained across captures is a renderer file
// a capture starts from; eval-appearance scores ours and the baseline from it, per capture and per
// class, with the training frames' scores and the flicker of the slow motion.
TEST(CaptureAppearance, APriorStartsTheBenchmarksCapturesAndTheScoresAreConsistent) {
  TinySetup s = tiny_setup("prior_eval");
  CaptureTrainOptions p = s.options("prior.pt", 3);
  p.prior = true;
  p.iterations = 20;
  capture_appearance(p);
  RendererConfig rc;
  NeuralRenderer prior = load_renderer(p.out, &rc);
  EXPECT_EQ(rc.in_channels, 10);
  EXPECT_FALSE(prior->parameters().empty());

  EvalAppearanceOptions e;
  e.captures = {s.capture};
  e.train = s.options("unused.pt", 4);
  e.train.no_init = false;
  e.train.init = p.out;
  e.train.iterations = 20;
  e.work_dir = (s.dir / "work").string();
  nlohmann::json j = eval_appearance(e);
  ASSERT_EQ(j["captures"].size(), 1u);
  const nlohmann::json& c = j["captures"][0];
  EXPECT_EQ(c["outfit_class"], "skirt");
  for (const char* method : {"ours", "baseline"}) {
    SCOPED_TRACE(method);
    const nlohmann::json& m = c[method];
    for (const char* split : {"heldout", "heldout_camera", "heldout_pose", "train"}) {
      SCOPED_TRACE(split);
      ASSERT_TRUE(m.contains(split));
      EXPECT_GT(m[split]["frames"].get<int>(), 0);
      EXPECT_GT(m[split]["ssim"].get<double>(), 0.0);
      EXPECT_LE(m[split]["ssim"].get<double>(), 1.0);
      EXPECT_LE(m[split]["ms_ssim"].get<double>(), 1.0);
    }
    EXPECT_GT(m["flicker"].get<double>(), 0.0);
    // The capture started from the prior, and the file it wrote says so.
    Appearance a = load_appearance((s.dir / "work" / (std::string("capture_") + method + ".pt")).string(),
                                   default_body_path());
    EXPECT_EQ(a.training.value("init", ""), "prior.pt");
    EXPECT_DOUBLE_EQ(j[method]["ssim"].get<double>(), m["heldout"]["ssim"].get<double>());
  }
  EXPECT_NEAR(j["ssim_gain"].get<double>(), j["ours"]["ssim"].get<double>() - j["baseline"]["ssim"].get<double>(), 1e-12);
  EXPECT_NEAR(j["per_class"]["skirt"]["ssim_gain"].get<double>(), j["ssim_gain"].get<double>(), 1e-12);
}
