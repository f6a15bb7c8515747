// The capture trainer end to end on a tiny synthetic capture (make-capture): a tiny renderer
// overfits its frames, the appearance file it writes loads and renders on a new pose, and a
// resumed run continues from its checkpoint; a one-photo fit session becomes a capture whose
// unseen points take their seen neighbours' descriptors.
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
#include "core/appearance/session_capture.h"
#include "core/fit/fit_session.h"
#include "core/fit/outfit_drape.h"
#include "core/eval/eval_appearance.h"
#include "core/eval/make_capture.h"
#include "core/io/image.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "tests/core/eval/capture_test_data.h"
#include "tests/test_util.h"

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
  const MakeCaptureOptions mc = pd_test::small_capture((s.dir / "capture").string(), "skirt", 11, 4, 64, 1, "");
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

TEST(CaptureAppearance, UnseenDescriptorsTakeTheMeanOfTheirNearestSeenOnes) {
  // Five points on a line, the middle one and the last one unseen.
  const std::vector<float> pos = {0, 0, 0, 1, 0, 0, 2, 0, 0, 3, 0, 0, 10, 0, 0};
  torch::Tensor d = torch::tensor({1.f, 2.f, 99.f, 4.f, 99.f}).view({5, 1});
  torch::Tensor seen = torch::tensor({true, true, false, true, false});
  EXPECT_EQ(fill_unseen_descriptors(d, pos, seen, 2), 2);
  EXPECT_FLOAT_EQ(d[2][0].item<float>(), 3.f);   // neighbours 1 (2) and 3 (4)
  EXPECT_FLOAT_EQ(d[4][0].item<float>(), 3.f);   // neighbours 3 (4) and 1 (2)
  EXPECT_FLOAT_EQ(d[0][0].item<float>(), 1.f);   // seen rows unchanged
  EXPECT_FLOAT_EQ(d[3][0].item<float>(), 4.f);
  torch::Tensor all = torch::ones({5}, torch::kBool);
  EXPECT_EQ(fill_unseen_descriptors(d, pos, all, 2), 0);
  EXPECT_NE(pd_test::error_of([&] { fill_unseen_descriptors(d, {0, 0, 0}, seen, 2); }).find("positions"), std::string::npos);
}

TEST(CaptureAppearance, AOnePhotoSessionIsCapturedWithItsCodeAndTheBackFilledFromTheFront) {
  TinySetup s = tiny_setup("session");
  const Capture cap = load_capture(s.capture);
  const CaptureFrame* fr = nullptr;
  for (const auto& f : cap.frames)
    if (f.name == "train/0000") fr = &f;
  ASSERT_NE(fr, nullptr);
  ASSERT_TRUE(fr->has_truth && fr->has_keypoints);
  // A session as the photo fit writes it, with the true body as its fit.
  const std::string session = (s.dir / "session").string();
  const FitSession fit = pd_test::photo_session_of_frame(s.capture, "train/0000", session, 128);
  // The capture folder: one frame, the session's code, the fitted body, a GrabCut person mask.
  SessionCaptureOptions so;
  so.session = session;
  so.out = (s.dir / "session_capture").string();
  const SessionCaptureResult sr = write_session_capture(so);
  EXPECT_EQ(sr.frames, 1);
  EXPECT_EQ(sr.derived_person_masks, 1);
  CaptureLoadOptions lo;
  lo.bodies_file = "fitted.json";
  const Capture sc = load_capture(so.out, lo);
  ASSERT_EQ(sc.frames.size(), 1u);
  EXPECT_EQ(sc.width, 128);
  EXPECT_TRUE(sc.frames[0].has_truth);
  EXPECT_EQ(sc.info.at("code").get<std::vector<float>>(), fit.code);
  const Mask true_person = crop_mask(fr->person, fit.crop);
  const double iou = mask_iou(sc.frames[0].person, true_person);
  std::printf("session capture: person mask IoU %.3f against the true one\n", iou);
  EXPECT_GT(iou, 0.8);
  for (size_t i = 0; i < sc.frames[0].cloth.data.size(); ++i)
    if (sc.frames[0].cloth.data[i]) ASSERT_TRUE(sc.frames[0].person.data[i]) << "cloth outside the person mask";

  // A frame fitted elsewhere (eval-video's held-out frames) joins the capture; a taken name is refused.
  const std::string extended = (s.dir / "session_capture_plus").string();
  fs::copy(so.out, extended, fs::copy_options::recursive);
  FittedFrame extra;
  extra.name = "heldout_pose/0000";
  extra.split = "heldout_pose";
  extra.image = fr->rgb;
  extra.cloth = fr->cloth;
  extra.person = fr->person;
  extra.keypoints = fr->keypoints;
  extra.crop = fit.crop;
  extra.camera = fit.camera;
  extra.body = fit.body;
  append_fitted_frames(extended, {extra}, Body(default_body_path()));
  const Capture plus = load_capture(extended, lo);
  ASSERT_EQ(plus.frames.size(), 2u);
  EXPECT_EQ(plus.split("heldout_pose").size(), 1u);
  EXPECT_TRUE(plus.frames[1].has_truth);
  EXPECT_NE(pd_test::error_of([&] { append_fitted_frames(extended, {extra}, Body(default_body_path())); })
                .find("already has a frame"),
            std::string::npos);

  // Captured from its one frame: the session's code is kept, the back was never seen and is filled.
  CaptureTrainOptions o = s.options("photo_look.pt", 2);
  o.captures.clear();
  o.session = session;
  o.iterations = 30;
  const CaptureTrainResult r = capture_appearance(o);
  EXPECT_EQ(r.appearance.code, fit.code);
  EXPECT_EQ(r.appearance.capture.value("body", ""), "fitted");
  const int unseen = r.appearance.capture.value("unseen_points", -1);
  const int n = int(r.appearance.point_descriptors.size(0));
  std::printf("one-photo capture: %d of %d outfit points never seen\n", unseen, n);
  EXPECT_GT(unseen, n / 10);
  EXPECT_LT(unseen, n);
  EXPECT_GT(r.appearance.capture.value("unseen_body_vertices", -1), 0);
  EXPECT_TRUE(fs::exists(o.out + ".capture/capture.json"));
  EXPECT_NO_THROW(load_appearance(o.out, default_body_path()));
}
