// Hostile and broken inputs of the fitting pipeline: sessions that are saved atomically as a
// whole and refused when mixed or of another version, non-finite and absurd body parameters,
// keypoints outside the photo, body-fit configs, a model of another body, non-finite network
// outputs and losses, and the command line's checks that run before the work.
#include <gtest/gtest.h>
#include <torch/torch.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>

#include "core/drape/model_file.h"
#include "core/fit/body_fit.h"
#include "core/fit/body_params_check.h"
#include "core/fit/fit_session.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/retarget.h"
#include "core/io/session_io.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"
#include "tests/temp_dir.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;
using namespace pd;

namespace {

using pd_test::error_of;
using pd_test::has;
using pd_test::run_cli;

// A grey width x height photo, as if read from photo.png, and keypoints from keypoints.json.
FitInputs grey_photo(int width, int height) {
  FitInputs in;
  in.image.width = width;
  in.image.height = height;
  in.image.channels = 3;
  in.image.data.assign(size_t(width) * height * 3, 128);
  in.image_source.path = "photo.png";
  in.keypoints_source.path = "keypoints.json";
  return in;
}

// The body's keypoints in `params` seen through `cam` (confidence 0.9).
PersonKeypoints projected_person(const Body& body, const BodyParams& params, const Camera& cam) {
  const auto proj = project_body_keypoints(body, params, cam);
  PersonKeypoints kp;
  for (int k = 0; k < kBody25Count; ++k)
    if (std::isfinite(proj[k][0])) kp.points[k] = {float(proj[k][0]), float(proj[k][1]), 0.9f};
  return kp;
}

// A small session as the fit writes it: `value` marks its points, code and betas.
FitSession small_session(float value) {
  FitSession s;
  s.inputs.image = "/nowhere/photo.png";
  s.inputs.keypoints = "/nowhere/keypoints.json";
  s.image_source.path = s.inputs.image;
  s.keypoints_source.path = s.inputs.keypoints;
  s.image_width = 300;
  s.image_height = 400;
  s.crop.scale = 1.28;
  s.crop.dx = 10;
  s.crop.dy = -20;
  s.crop.size = 512;
  s.camera = Camera::front_view(512, 512);
  s.camera_original = Camera::front_view(300, 400);
  s.body_path = default_body_path();
  s.body.betas[0] = value;
  s.code.assign(8, value);
  for (int i = 0; i < 30; ++i) s.points.push_back(value + 0.01f * i);
  s.keypoints_crop.points[0] = {100, 100, 0.9f};
  s.overlay.width = s.overlay.height = 8;
  s.overlay.channels = 3;
  s.overlay.data.assign(8 * 8 * 3, static_cast<uint8_t>(value * 100));
  return s;
}

void edit_json(const std::string& path, const std::function<void(nlohmann::json&)>& f) {
  nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
  f(j);
  std::ofstream(path) << j.dump(1);
}

}  // namespace

TEST(SessionAtomic, AFailedSaveLeavesTheOldSessionWholeAndLoadable) {
  const TempDir tmp("pd_session_atomic");
  const std::string dir = (tmp.dir / "session").string();
  save_session(dir, small_session(0.25f));
  // The second save fails partway: its points and keypoints are written, its overlay cannot be.
  FitSession broken = small_session(0.75f);
  broken.overlay.data.resize(5);
  EXPECT_THROW(save_session(dir, broken), Error);
  const FitSession old = load_session(dir);
  EXPECT_EQ(old.code, std::vector<float>(8, 0.25f));
  EXPECT_FLOAT_EQ(old.points[0], 0.25f);
  EXPECT_FLOAT_EQ(old.body.betas[0], 0.25f);
  // Nothing is left beside the session (the staging folder is removed).
  int entries = 0;
  for (const auto& e : fs::directory_iterator(tmp.dir)) entries += e.path().filename() != "session";
  EXPECT_EQ(entries, 0);
  // overlay.png being a folder no longer stops a save; the user's own files are kept.
  fs::remove(dir + "/overlay.png");
  fs::create_directories(dir + "/overlay.png/inside");
  std::ofstream(dir + "/notes.txt") << "mine";
  fs::create_directories(dir + "/renders");
  std::ofstream(dir + "/renders/front.png") << "png";
  save_session(dir, small_session(0.5f));
  EXPECT_EQ(load_session(dir).code, std::vector<float>(8, 0.5f));
  EXPECT_TRUE(fs::is_regular_file(dir + "/overlay.png"));
  EXPECT_EQ(read_file(dir + "/notes.txt"), "mine");
  EXPECT_EQ(read_file(dir + "/renders/front.png"), "png");
  // A trailing separator names the same folder.
  save_session(dir + "/", small_session(0.125f));
  EXPECT_EQ(load_session(dir).code, std::vector<float>(8, 0.125f));
  EXPECT_EQ(read_file(dir + "/notes.txt"), "mine");
}

TEST(SessionAtomic, AMixedFolderIsRefused) {
  const TempDir tmp("pd_session_mixed");
  const std::string a = (tmp.dir / "a").string(), b = (tmp.dir / "b").string();
  save_session(a, small_session(0.25f));
  save_session(b, small_session(0.75f));
  fs::copy_file(b + "/outfit.ply", a + "/outfit.ply", fs::copy_options::overwrite_existing);
  const std::string e = error_of([&] { load_session(a); });
  EXPECT_TRUE(has(e, "outfit.ply") && has(e, "manifest")) << e;
  // A file the manifest does not name, or one it names that is missing.
  save_session(a, small_session(0.25f));
  fs::copy_file(b + "/keypoints.json", a + "/" + kSessionEditedKeypoints);
  EXPECT_TRUE(has(error_of([&] { load_session(a); }), kSessionEditedKeypoints));
  fs::remove(a + "/" + kSessionEditedKeypoints);
  fs::remove(a + "/keypoints.json");
  EXPECT_TRUE(has(error_of([&] { load_session(a); }), "keypoints.json"));
}

TEST(SessionAtomic, TheVersionIsCheckedAndVersionOneStillLoads) {
  const TempDir tmp("pd_session_version");
  const std::string dir = (tmp.dir / "s").string();
  save_session(dir, small_session(0.25f));
  const std::string json = dir + "/session.json";
  EXPECT_EQ(nlohmann::json::parse(std::ifstream(json))["version"], kSessionVersion);
  for (const nlohmann::json& v : {nlohmann::json(99), nlohmann::json("2"), nlohmann::json()}) {
    save_session(dir, small_session(0.25f));
    edit_json(json, [&](nlohmann::json& j) {
      if (v.is_null()) j.erase("version");
      else j["version"] = v;
    });
    const std::string e = error_of([&] { load_session(dir); });
    EXPECT_TRUE(has(e, "session.json: version") && has(e, "expected 1 or 2")) << v.dump() << ": " << e;
  }
  // A session as this format's version 1 wrote it (no manifest) loads as before.
  save_session(dir, small_session(0.25f));
  edit_json(json, [](nlohmann::json& j) {
    j["version"] = 1;
    j.erase("files");
  });
  EXPECT_EQ(load_session(dir).code, std::vector<float>(8, 0.25f));
}

TEST(SessionValues, AbsurdValuesAreErrorsOnLoad) {
  const TempDir tmp("pd_session_values");
  const std::string dir = (tmp.dir / "s").string();
  const std::string json = dir + "/session.json";
  struct Case {
    std::function<void(nlohmann::json&)> edit;
    const char* field;
  };
  const std::vector<Case> cases = {
      {[](nlohmann::json& j) { j["crop"]["scale"] = 0; }, "crop"},
      {[](nlohmann::json& j) { j["crop"]["scale"] = -1.5; }, "crop"},
      {[](nlohmann::json& j) { j["body"]["betas"][1] = 1e30; }, "betas[1]"},
      {[](nlohmann::json& j) { j["body"]["trans"][2] = 1e9; }, "trans[2]"},
      {[](nlohmann::json& j) { j["image_size"] = {0, 400}; }, "image_size"},
  };
  for (const Case& c : cases) {
    save_session(dir, small_session(0.25f));
    edit_json(json, c.edit);
    const std::string e = error_of([&] { load_session(dir); });
    EXPECT_TRUE(has(e, c.field)) << c.field << ": " << e;
  }
  // inf betas as the JSON writer of another tool writes them (a bare number too large for a float).
  save_session(dir, small_session(0.25f));
  std::string text = read_file(json);
  const size_t at = text.find("\"betas\"");
  ASSERT_NE(at, std::string::npos);
  const size_t open = text.find('[', at);
  text.replace(open + 1, text.find(',', open) - open - 1, "1e39");
  write_file_atomic(json, text);
  EXPECT_TRUE(has(error_of([&] { load_session(dir); }), "betas[0]"));
}

TEST(SessionTarget, TheOutputFolderIsCheckedBeforeTheWork) {
  const TempDir tmp("pd_session_target");
  const std::string file = (tmp.dir / "file").string();
  std::ofstream(file) << "x";
  EXPECT_TRUE(has(error_of([&] { check_session_folder_target(file); }), "is a file"));
  fs::create_directories(tmp.dir / "other");
  std::ofstream(tmp.dir / "other" / "photo.jpg") << "x";
  EXPECT_TRUE(has(error_of([&] { check_session_folder_target((tmp.dir / "other").string()); }), "other files"));
  EXPECT_TRUE(has(error_of([&] { check_session_folder_target(file + "/below"); }), "file"));
  EXPECT_EQ(error_of([&] { check_session_folder_target((tmp.dir / "new" / "deeper").string()); }), "");
  EXPECT_EQ(error_of([&] { check_session_folder_target((tmp.dir / "other" / "s").string()); }), "");
  // `fit` refuses an --out that is a file at once, not after the fit. Its inputs are unreadable (a
  // 1-byte text file as the photo, keypoints and mask), so any work begun before the check would
  // end in that input's error instead: the --out error, and no other, shows the order.
  int rc = 0;
  const std::string out = run_cli("fit --image " + file + " --keypoints " + file + " --mask " + file + " --out " + file, &rc);
  EXPECT_EQ(rc, 1) << out;
  EXPECT_TRUE(has(out, file + ": is a file")) << out;
  EXPECT_FALSE(has(out, "image")) << out;
  EXPECT_FALSE(has(out, "keypoints")) << out;
  EXPECT_FALSE(has(out, "JSON")) << out;
}

TEST(BodyParamsCheck, NonFiniteAndAbsurdValuesAreErrorsOrClamped) {
  for (float bad : {NAN, INFINITY, -INFINITY, 50.0f}) {
    BodyParams p;
    p.betas[3] = bad;
    EXPECT_TRUE(has(error_of([&] { check_body_params(p, "here"); }), "here: betas[3]")) << bad;
    EXPECT_FALSE(clamp_body_params(p).empty());
    EXPECT_TRUE(std::isfinite(p.betas[3]) && std::abs(p.betas[3]) <= kMaxAbsBeta);
    EXPECT_EQ(clamp_body_params(p), "");
  }
  BodyParams p;
  p.pose[5] = NAN;
  EXPECT_TRUE(has(error_of([&] { check_body_params(p, "x"); }), "pose[5]"));
  p = BodyParams{};
  p.betas[0] = -9.5f;
  EXPECT_EQ(error_of([&] { check_body_params(p, "x"); }), "");
}

TEST(FitInputsCheck, KeypointsOutsideThePhotoAndTinyPhotosAreErrors) {
  FitInputs in = grey_photo(300, 400);
  for (int k = 0; k < 15; ++k) in.keypoints.points[k] = {1000.0f + 10 * k, 2000.0f + 20 * k, 0.9f};
  FitRequest req;
  req.fit_outfit = false;
  std::string e = error_of([&] { run_fit(req, in); });
  EXPECT_TRUE(has(e, "keypoints.json: 0 of 15 detected keypoints") && has(e, "300x400")) << e;
  in.image.width = in.image.height = 1;
  in.image.data.assign(3, 128);
  e = error_of([&] { run_fit(req, in); });
  EXPECT_TRUE(has(e, "photo.png: image is 1x1")) << e;
}

TEST(BodyFitConfig, CropIsReadAndUsedAndBadValuesAreErrors) {
  const TempDir tmp("pd_fit_body_config");
  const std::string path = (tmp.dir / "fit_body.json").string();
  write_file_atomic(path, R"({"version": 1, "crop_size": 256, "crop_margin": 1.5})");
  BodyFitOptions o = load_body_fit_options(path);
  EXPECT_EQ(o.crop_size, 256);
  EXPECT_DOUBLE_EQ(o.crop_margin, 1.5);
  const BodyFitOptions shipped = load_body_fit_options();
  EXPECT_EQ(shipped.crop_size, 512);
  for (const char* text : {R"({"focal": -5000})", R"({"focal": 0})", R"({"crop_size": 10})", R"({"crop_margin": 0})",
                           R"({"version": 2})"}) {
    write_file_atomic(path, text);
    const std::string e = error_of([&] { load_body_fit_options(path); });
    EXPECT_TRUE(has(e, path + ": key '")) << text << ": " << e;
  }
  // The pipeline's crop is the config's: a short fit on a synthetic person at crop_size 128.
  write_file_atomic(path, R"({"crop_size": 128, "crop_margin": 1.5, "stage_iterations": [5, 5, 5, 5],
                              "camera_iterations": 5, "pose_prior_samples": 200, "pose_prior_em_iterations": 3})");
  Body body(default_body_path());
  FitInputs in = grey_photo(300, 400);
  in.keypoints = projected_person(body, BodyParams{}, Camera::front_view(300, 400, 5000, 30));
  FitRequest req;
  req.fit_outfit = false;
  req.body_config = path;
  const FitSession s = run_fit(req, in);
  EXPECT_EQ(s.crop.size, 128);
  EXPECT_EQ(s.camera.width, 128);
  EXPECT_EQ(s.inputs.crop_size, 128);
  EXPECT_DOUBLE_EQ(s.inputs.crop_margin, 1.5);
}

// Resizing the fit inputs keeps the mask and the keypoints on the same place of the photo.
TEST(FitLargePhoto, ResizedInputsKeepTheMaskAndKeypointsTogether) {
  FitInputs in = grey_photo(5000, 600);
  in.mask.width = 5000;
  in.mask.height = 600;
  in.mask.data.assign(size_t(5000) * 600, 0);
  for (int y = 200; y < 400; ++y)
    for (int x = 3000; x < 3400; ++x) in.mask.data[size_t(y) * 5000 + x] = 1;
  in.keypoints.points[0] = {3199.5f, 299.5f, 0.9f};  // the square's centre
  const FitInputs small = resize_fit_inputs(in, 2500, 300);
  EXPECT_EQ(small.image.width, 2500);
  EXPECT_EQ(small.mask.width, 2500);
  EXPECT_EQ(small.mask.height, 300);
  const auto b = small.mask.bbox();  // {x0, y0, x1, y1}
  EXPECT_NEAR(0.5 * (b[0] + b[2]), small.keypoints.points[0].x, 1.0);
  EXPECT_NEAR(0.5 * (b[1] + b[3]), small.keypoints.points[0].y, 1.0);
  EXPECT_NEAR(small.mask.count(), 200 * 100, 200 + 100);
}

// A photo above kMaxFitImageSide on its longest side is fitted downscaled, with a message naming
// both sizes; the session is in the photo's own pixels (its camera_original reprojects the body
// onto the original keypoints as well as the fit did in the crop).
TEST(FitLargePhoto, APhotoAboveTheSideLimitIsFittedDownscaledAndTheSessionKeepsItsPixels) {
  const TempDir tmp("pd_fit_large_photo");
  const std::string config = (tmp.dir / "fit_body.json").string();
  write_file_atomic(config, R"({"crop_size": 128, "stage_iterations": [5, 5, 5, 5], "camera_iterations": 5,
                                "pose_prior_samples": 200, "pose_prior_em_iterations": 3})");
  Body body(default_body_path());
  const int W = 5000, H = 600;
  FitInputs in = grey_photo(W, H);
  in.keypoints = projected_person(body, BodyParams{}, Camera::front_view(W, H, 5000, 30));
  FitRequest req;
  req.fit_outfit = false;
  req.body_config = config;
  std::vector<std::string> logged;
  set_log_sink([&](LogLevel, const std::string& m) { logged.push_back(m); });
  const FitSession s = run_fit(req, in);
  set_log_sink(nullptr);
  bool said = false;
  for (const auto& m : logged) said = said || (has(m, "photo.png") && has(m, "5000x600") && has(m, "4096x492"));
  EXPECT_TRUE(said) << "no message naming the sizes";
  EXPECT_EQ(s.image_width, W);
  EXPECT_EQ(s.image_height, H);
  EXPECT_EQ(s.camera_original.width, W);
  for (int k = 0; k < kBody25Count; ++k) {
    if (in.keypoints.points[k].confidence <= 0) continue;
    const auto c = s.crop.to_crop(in.keypoints.points[k].x, in.keypoints.points[k].y);
    EXPECT_NEAR(c[0], s.keypoints_crop.points[k].x, 0.5) << k;
    EXPECT_NEAR(c[1], s.keypoints_crop.points[k].y, 0.5) << k;
  }
  const auto proj = project_body_keypoints(body, s.body, s.camera_original);
  double sum = 0;
  int n = 0;
  for (int k = 0; k < kBody25Count; ++k) {
    if (in.keypoints.points[k].confidence <= 0 || !std::isfinite(proj[k][0])) continue;
    sum += std::hypot(proj[k][0] - in.keypoints.points[k].x, proj[k][1] - in.keypoints.points[k].y);
    ++n;
  }
  ASSERT_GT(n, 10);
  EXPECT_NEAR(sum / n, s.reproj_px, 0.1 * s.reproj_px + 1.0);
}

TEST(BodyFitFinite, ANonFiniteLossStopsTheFitNamingTheStageAndKeepsTheLastGoodState) {
  Body body(default_body_path());
  PersonKeypoints kp = projected_person(body, BodyParams{}, Camera::front_view(256, 256, 5000, 30));
  kp.points[4].x = NAN;  // a wrist
  BodyFitOptions opt;
  opt.pose_prior_samples = 200;
  opt.pose_prior_em_iterations = 3;
  Snapshot<BodyFitState> snap;
  const std::string e = error_of([&] { fit_body(body, kp, 256, 256, opt, nullptr, &snap); });
  EXPECT_TRUE(has(e, "body fit: the loss or the parameters became non-finite") && has(e, "stage")) << e;
  BodyFitState last;
  unsigned long gen = 0;
  ASSERT_TRUE(snap.take_if_newer(gen, last));
  for (float v : last.params.pose) EXPECT_TRUE(std::isfinite(v));
  for (double v : last.camera.t) EXPECT_TRUE(std::isfinite(v));
}

TEST(OutfitModelChecks, AnotherBodyAndNonFiniteOutputsAreErrorsNamingTheModel) {
  const TempDir tmp("pd_outfit_model");
  const DrapeConfig cfg = load_drape_config(asset_path("configs/drape_fast.json"));
  DrapeModel m = make_drape_model(cfg, 2, 0.1, 1);
  m.body_fingerprint = "0123456789abcdef";
  m.body_name = "other.npz";
  const std::string other = (tmp.dir / "other_body.pt").string();
  save_drape_model(m, other);
  std::string e = error_of([&] { load_outfit_model(other, default_body_path()); });
  EXPECT_TRUE(has(e, other) && has(e, "another body")) << e;
  // retarget with a session naming that model: the same error.
  FitSession s = small_session(0.1f);
  s.model_source = other;
  e = error_of([&] { retarget_outfit(s, s.body, ""); });
  EXPECT_TRUE(has(e, "another body")) << e;

  // NaN weights: refused when the model loads, naming the model.
  m.body_fingerprint = body_fingerprint(default_body_path());
  {
    torch::NoGradGuard ng;
    m.net->parameters()[0].fill_(NAN);
  }
  const std::string nan_model = (tmp.dir / "nan.pt").string();
  save_drape_model(m, nan_model);
  e = error_of([&] { load_outfit_model(nan_model, default_body_path()); });
  EXPECT_TRUE(has(e, nan_model) && has(e, "NaN")) << e;
  // Finite weights whose output overflows: the drape is an error naming the model, never
  // non-finite points.
  {
    torch::NoGradGuard ng;
    for (auto& w : m.net->parameters()) w.fill_(1e30f);
  }
  const std::string huge_model = (tmp.dir / "huge.pt").string();
  save_drape_model(m, huge_model);
  const OutfitModel om = load_outfit_model(huge_model, default_body_path());
  Body body(default_body_path());
  e = error_of([&] { drape_outfit(om, body, BodyParams{}, std::vector<float>(cfg.code_dim, 0.1f)); });
  EXPECT_TRUE(has(e, huge_model) && has(e, "not finite")) << e;
  // Non-finite shape coefficients are refused before the network runs.
  BodyParams p;
  p.betas[0] = NAN;
  e = error_of([&] { drape_outfit(om, body, p, std::vector<float>(cfg.code_dim, 0.1f)); });
  EXPECT_TRUE(has(e, "betas[0]")) << e;
}

TEST(FitCli, BadNumbersAndMissingOutputsAreClearErrors) {
  const TempDir tmp("pd_fit_cli_checks");
  const std::string dir = (tmp.dir / "s").string();
  save_session(dir, small_session(0.1f));
  int rc = 0;
  for (const char* betas : {"nan,0", "0,50"}) {  // inf, 1e39: the same check (BodyParamsCheck); a run costs a start-up
    const std::string out = run_cli("retarget --session " + dir + " --betas " + betas + " --out " +
                                        (tmp.dir / "r.png").string(), &rc);
    EXPECT_EQ(rc, 1) << betas << ": " << out;
    EXPECT_TRUE(has(out, "--betas")) << betas << ": " << out;
    EXPECT_FALSE(fs::exists(tmp.dir / "r.png"));
  }
  // make-sample and make-body never write into the bundled assets by default.
  for (const char* cmd : {"make-sample", "make-body"}) {
    const std::string out = run_cli(cmd, &rc);
    EXPECT_NE(rc, 0) << cmd;
    EXPECT_TRUE(has(out, "--out")) << cmd << ": " << out;
  }
}
