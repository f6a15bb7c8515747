// eval-video (see eval_video.h).
#include "core/eval/eval_video.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>

#include <torch/torch.h>

#include "core/appearance/capture.h"
#include "core/appearance/capture_train.h"
#include "core/appearance/session_capture.h"
#include "core/body/body.h"
#include "core/drape/losses.h"
#include "core/fit/body_fit.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/video_fit.h"
#include "core/fit/fit_session.h"
#include "core/geom/camera.h"
#include "core/io/ply.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/json.h"
#include "core/util/log.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

struct TruthFrame {
  BodyParams body;
  Camera camera;
};

struct Truth {
  std::array<float, 10> betas{};
  std::map<std::string, TruthFrame> frames;
  std::map<std::string, std::string> garment_points;  // frame name -> file (relative to the capture)
};

Truth read_truth(const std::string& dir) {
  const std::string path = dir + "/truth.json";
  const nlohmann::json j = parse_json(read_file(path), path);
  Truth t;
  try {
    const auto betas = j.at("betas").get<std::vector<float>>();
    for (size_t i = 0; i < std::min<size_t>(10, betas.size()); ++i) t.betas[i] = betas[i];
    for (const auto& [name, f] : j.at("frames").items()) {
      TruthFrame tf;
      tf.body.pose = f.at("pose").get<std::array<float, 72>>();
      tf.body.trans = f.at("trans").get<std::array<float, 3>>();
      tf.body.betas = t.betas;
      tf.camera = camera_from_json(f.at("camera"), path + ": frames." + name + ".camera");
      t.frames[name] = tf;
    }
    if (j.contains("garment_points"))
      for (const auto& [name, file] : j["garment_points"].items()) t.garment_points[name] = file.get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw_error(path, std::string("malformed truth: ") + e.what());
  }
  return t;
}

// The 24 joints relative to the pelvis in the camera's axes (24*3).
std::vector<double> camera_joints(const Body& body, const BodyParams& p, const Camera& cam) {
  const auto J = body.pose(p).joints;
  std::vector<double> out(J.size());
  for (size_t j = 0; j < J.size() / 3; ++j)
    for (int r = 0; r < 3; ++r) {
      double v = 0;
      for (int c = 0; c < 3; ++c) v += cam.R[size_t(3 * r + c)] * (double(J[3 * j + size_t(c)]) - J[size_t(c)]);
      out[3 * j + size_t(r)] = v;
    }
  return out;
}

double mean_joint_distance(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  const size_t n = a.size() / 3;
  for (size_t j = 0; j < n; ++j)
    s += std::sqrt(std::pow(a[3 * j] - b[3 * j], 2) + std::pow(a[3 * j + 1] - b[3 * j + 1], 2) +
                   std::pow(a[3 * j + 2] - b[3 * j + 2], 2));
  return s / double(n);
}

struct TrackScores {
  double joint_mm = 0, jitter_mm = 0, truth_motion_mm = 0;
  int frames = 0;
};

// `fits[i]` (joints in camera axes) against `truths[i]`; consecutive entries are consecutive frames.
TrackScores score_track(const std::vector<std::vector<double>>& fits, const std::vector<std::vector<double>>& truths) {
  TrackScores s;
  s.frames = int(fits.size());
  for (size_t i = 0; i < fits.size(); ++i) s.joint_mm += 1000.0 * mean_joint_distance(fits[i], truths[i]);
  if (!fits.empty()) s.joint_mm /= double(fits.size());
  int n = 0;
  for (size_t i = 1; i < fits.size(); ++i) {
    std::vector<double> df(fits[i].size()), dt(fits[i].size()), zero(fits[i].size(), 0.0);
    for (size_t k = 0; k < df.size(); ++k) {
      df[k] = fits[i][k] - fits[i - 1][k];
      dt[k] = truths[i][k] - truths[i - 1][k];
    }
    s.jitter_mm += 1000.0 * mean_joint_distance(df, dt);
    s.truth_motion_mm += 1000.0 * mean_joint_distance(dt, zero);
    ++n;
  }
  if (n > 0) {
    s.jitter_mm /= n;
    s.truth_motion_mm /= n;
  }
  return s;
}

// The names of a capture's "train" frames, in order (capture.json).
std::vector<std::string> capture_train_frames(const std::string& capture_dir) {
  const std::string info_path = capture_dir + "/capture.json";
  const nlohmann::json info = parse_json(read_file(info_path), info_path);
  std::vector<std::string> names;
  try {
    for (const auto& f : info.at("frames"))
      if (f.at("split").get<std::string>() == "train") names.push_back(f.at("name").get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw_error(info_path, std::string("malformed frames: ") + e.what());
  }
  if (names.empty()) throw_error(info_path, "no frame of the split \"train\"");
  return names;
}

// The fitted session `session` of capture `cap` captured and scored on the capture's held-out
// frames (EvalVideoOptions: appearance_*).
nlohmann::json eval_appearance_end_to_end(const EvalVideoOptions& o, const std::string& cap, const std::string& name,
                                          const std::string& session, const VideoFit& v, const Body& body,
                                          JobContext* ctx) {
  SessionCaptureOptions so;
  so.session = session;
  so.out = o.work_dir + "/" + name + "_fitted_capture";
  so.max_frames = o.appearance_frames;
  const SessionCaptureResult sr = write_session_capture(so, ctx);
  // The held-out frames: bodies fitted on their keypoints, the video's shape held, nothing of truth.json.
  CaptureLoadOptions lo;
  lo.splits = {"heldout_camera", "heldout_pose"};
  lo.truth = false;
  const Capture held = load_capture(cap, lo);
  const BodyFitOptions bopt = load_body_fit_options();
  const int S = v.crop_size;
  std::vector<FittedFrame> frames;
  for (const CaptureFrame& f : held.frames) {
    if (ctx) ctx->check_cancelled();
    if (!f.has_keypoints) continue;
    FittedFrame ff;
    ff.name = f.name;
    ff.split = f.split;
    ff.image = f.rgb;
    ff.cloth = f.cloth;
    ff.keypoints = f.keypoints;
    ff.crop = working_crop(&f.keypoints, &f.cloth, S, bopt.crop_margin);
    const PersonKeypoints kp = keypoints_in_crop(f.keypoints, ff.crop);
    const BodyFitResult fresh = fit_body(body, kp, S, S, bopt);
    BodyFitStart start;
    start.params = fresh.params;
    start.params.betas = v.betas;
    start.cam_t = fresh.camera.t;
    start.fix_shape = true;
    const BodyFitResult r = fit_body(body, kp, S, S, bopt, nullptr, nullptr, nullptr, &start);
    ff.camera = r.camera;
    ff.body = r.params;
    frames.push_back(std::move(ff));
  }
  append_fitted_frames(so.out, frames, body);

  auto run = [&](const std::string& capture, const std::string& mode, const std::string& look) {
    CaptureTrainOptions t;
    t.captures = {capture};
    t.out = o.work_dir + "/" + name + "_" + look + ".pt";
    t.body_mode = mode;
    t.iterations = o.appearance_iterations;
    t.config = o.appearance_config;
    t.seed = o.seed;
    t.command = "eval-video (" + look + ")";
    const auto t0 = std::chrono::steady_clock::now();
    const CaptureTrainResult r = capture_appearance(t, ctx);
    nlohmann::json j = {{"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}};
    for (const std::string split : {"heldout_camera", "heldout_pose"}) {
      const FrameScores fs = score_frames(r.appearance, body, r.prepared, split_frames(r.prepared.capture, {split}));
      j[split] = {{"ssim", fs.ssim}, {"ms_ssim", fs.ms_ssim}, {"psnr", fs.psnr}, {"frames", fs.frames}};
    }
    const FrameScores all =
        score_frames(r.appearance, body, r.prepared, split_frames(r.prepared.capture, {"heldout_camera", "heldout_pose"}));
    j["heldout_ssim"] = all.ssim;
    j["heldout_ms_ssim"] = all.ms_ssim;
    j["heldout_frames"] = all.frames;
    j["unseen_points"] = r.appearance.capture.value("unseen_points", 0);
    log_info("eval-video: ", name, " appearance (", look, "): held-out SSIM ", all.ssim, ", MS-SSIM ", all.ms_ssim);
    return j;
  };
  nlohmann::json j = {{"iterations", o.appearance_iterations},
                      {"fitted_frames", sr.frames},
                      {"person_masks_from_grabcut", sr.derived_person_masks},
                      {"heldout_frames_fitted", frames.size()}};
  j["fitted"] = run(so.out, "fitted", "fitted_look");
  if (o.appearance_truth) j["truth_bodies"] = run(cap, "truth", "truth_look");
  return j;
}

}  // namespace

int write_capture_as_video(const std::string& capture_dir, const std::string& out, int stride, int max_frames) {
  const std::vector<std::string> names = capture_train_frames(capture_dir);
  for (const char* sub : {"frames", "masks", "keypoints"}) fs::create_directories(out + "/" + sub);
  int n = 0;
  for (size_t i = 0; i < names.size(); i += size_t(std::max(1, stride))) {
    if (max_frames > 0 && n >= max_frames) break;
    char num[32];
    std::snprintf(num, sizeof num, "%06zu", i);
    char num12[32];
    std::snprintf(num12, sizeof num12, "%012zu", i);
    const std::string src = capture_dir + "/" + names[i];
    const auto opts = fs::copy_options::overwrite_existing;
    fs::copy_file(src + ".png", out + "/frames/" + num + ".png", opts);
    fs::copy_file(src + "_cloth.png", out + "/masks/" + num + "_cloth.png", opts);
    fs::copy_file(src + "_keypoints.json", out + "/keypoints/video_" + num12 + "_keypoints.json", opts);
    ++n;
  }
  return n;
}

nlohmann::json eval_video(const EvalVideoOptions& o, JobContext* ctx) {
  if (o.captures.empty()) throw_error("eval-video", "--captures: at least one capture folder");
  if (o.work_dir.empty()) throw_error("eval-video", "--work-dir is required");
  Body body(default_body_path());
  nlohmann::json per = nlohmann::json::array();
  double sum_joint = 0, sum_jitter = 0, sum_chamfer = 0, sum_spf = 0, sum_base_joint = 0, sum_base_jitter = 0;
  int n_cap = 0, n_chamfer = 0;
  for (const auto& cap : o.captures) {
    if (ctx) ctx->check_cancelled();
    const Truth truth = read_truth(cap);
    const std::string name = fs::path(cap).lexically_normal().filename().string();
    const std::string vdir = o.work_dir + "/" + name + "_video";
    const int frames = write_capture_as_video(cap, vdir, o.stride, o.max_frames);
    VideoFitRequest req;
    req.video = vdir + "/frames";
    req.masks = vdir + "/masks";
    req.keypoints = vdir + "/keypoints";
    req.model_path = o.model_path;
    req.video_config = o.video_config;
    req.outfit_config = o.outfit_config;
    log_info("eval-video: ", name, ": fitting ", frames, " frames (truth hidden)");
    const FitSession s = run_video_fit(req, ctx);
    save_session(o.work_dir + "/" + name + "_session", s);
    const VideoFit v = video_fit_from_json(s.video, name + " video fit");

    // The frames' truth: frame i of the layout is the i*stride-th frame of the turn.
    const std::vector<std::string> train = capture_train_frames(cap);
    std::vector<std::vector<double>> fit_j, truth_j, base_j, base_truth_j;
    BodyFitOptions bopt = load_body_fit_options();
    for (const auto& f : v.frames) {
      if (!f.fitted) continue;
      const std::string tname = train.at(size_t(f.number));
      const TruthFrame& tf = truth.frames.at(tname);
      fit_j.push_back(camera_joints(body, f.body, f.camera));
      truth_j.push_back(camera_joints(body, tf.body, tf.camera));
      if (o.baseline) {
        const BodyFitResult r = fit_body(body, keypoints_in_crop(f.keypoints, f.crop), v.crop_size, v.crop_size, bopt);
        base_j.push_back(camera_joints(body, r.params, r.camera));
        base_truth_j.push_back(truth_j.back());
      }
    }
    const TrackScores ts = score_track(fit_j, truth_j);
    nlohmann::json cj = {{"capture", name},
                         {"frames", frames},
                         {"fitted", v.fitted_count()},
                         {"joint_error_mm", ts.joint_mm},
                         {"jitter_mm", ts.jitter_mm},
                         {"true_motion_mm", ts.truth_motion_mm},
                         {"seconds_per_frame", v.seconds_body / std::max(1, v.fitted_count())},
                         {"seconds", v.seconds},
                         {"code_mask_iou", v.code_mask_iou}};
    int reacquired = 0;
    for (const auto& f : v.frames) reacquired += f.reacquired;
    cj["reacquired"] = reacquired;
    if (o.baseline) {
      const TrackScores bs = score_track(base_j, base_truth_j);
      cj["baseline_joint_error_mm"] = bs.joint_mm;
      cj["baseline_jitter_mm"] = bs.jitter_mm;
      sum_base_joint += bs.joint_mm;
      sum_base_jitter += bs.jitter_mm;
    }
    // The code against the true garment, draped on the true bodies of the garment frames.
    if (!v.code.empty() && !truth.garment_points.empty()) {
      const OutfitModel model = load_outfit_model(o.model_path, default_body_path());
      double sum = 0;
      int n = 0;
      nlohmann::json per_frame = nlohmann::json::object();
      for (const auto& [fname, file] : truth.garment_points) {
        const auto it = truth.frames.find(fname);
        if (it == truth.frames.end()) continue;
        const std::vector<float> pts = drape_outfit(model, body, it->second.body, v.code);
        const std::vector<float> gt = read_points_ply(cap + "/" + file);
        const double c = chamfer_squared(torch::tensor(pts).view({1, -1, 3}), torch::tensor(gt).view({1, -1, 3})).item<double>();
        if (!std::isfinite(c)) throw_error(cap + "/" + file, "the code's Chamfer is not finite");
        per_frame[fname] = c;
        sum += c;
        ++n;
      }
      if (n > 0) {
        cj["code_chamfer_m2"] = sum / n;
        cj["code_chamfer_frames"] = per_frame;
        sum_chamfer += sum / n;
        ++n_chamfer;
      }
    } else if (truth.garment_points.empty()) {
      cj["code_chamfer_m2"] = nullptr;
      cj["note"] = "truth.json has no garment_points (a capture made before they were written)";
    }
    if (o.appearance_iterations > 0)
      cj["appearance"] = eval_appearance_end_to_end(o, cap, name, o.work_dir + "/" + name + "_session", v, body, ctx);
    log_info("eval-video: ", name, ": joint error ", ts.joint_mm, " mm, jitter ", ts.jitter_mm, " mm, ",
             cj["seconds_per_frame"].get<double>(), " s per frame");
    sum_joint += ts.joint_mm;
    sum_jitter += ts.jitter_mm;
    sum_spf += cj["seconds_per_frame"].get<double>();
    ++n_cap;
    per.push_back(cj);
  }
  nlohmann::json r = {{"captures", per},
                      {"joint_error_mm", sum_joint / n_cap},
                      {"jitter_mm", sum_jitter / n_cap},
                      {"seconds_per_frame", sum_spf / n_cap},
                      {"code_chamfer_m2", n_chamfer ? nlohmann::json(sum_chamfer / n_chamfer) : nlohmann::json(nullptr)},
                      {"convention",
                       "joints relative to the pelvis in each camera's axes, mm; jitter: frame-to-frame joint motion "
                       "against the true motion, mm; Chamfer: squared, m^2, directions summed, the code draped on the "
                       "true bodies of truth.json's garment frames"}};
  if (o.baseline) {
    r["baseline_joint_error_mm"] = sum_base_joint / n_cap;
    r["baseline_jitter_mm"] = sum_base_jitter / n_cap;
  }
  return r;
}

}  // namespace pd
