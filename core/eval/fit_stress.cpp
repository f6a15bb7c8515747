#include "core/eval/fit_stress.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <unistd.h>
#include <random>
#include <vector>

#include "core/body/body.h"
#include "core/drape/losses.h"
#include "core/fit/body_fit.h"
#include "core/fit/fit_pipeline.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/visibility.h"
#include "core/geom/rotation.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {

namespace {

std::array<double, 3> rotate(const std::array<double, 9>& R, double x, double y, double z) {
  return {R[0] * x + R[1] * y + R[2] * z, R[3] * x + R[4] * y + R[5] * z, R[6] * x + R[7] * y + R[8] * z};
}

// The 24 joints relative to the root, in the camera's axes (metres): comparable between two
// bodies seen by two cameras whatever each one's world frame.
std::vector<double> camera_joints(const Body& body, const BodyParams& p, const Camera& cam) {
  const PosedBody posed = body.pose(p);
  std::vector<double> j(72);
  for (int i = 0; i < 24; ++i) {
    const auto c = rotate(cam.R, posed.joints[3 * i] - posed.joints[0], posed.joints[3 * i + 1] - posed.joints[1],
                          posed.joints[3 * i + 2] - posed.joints[2]);
    for (int a = 0; a < 3; ++a) j[3 * i + a] = c[a];
  }
  return j;
}

// The body's forward direction (body frame +Z turned by the global orientation) in camera axes.
std::array<double, 3> camera_forward(const BodyParams& p, const Camera& cam) {
  const auto g = axis_angle_to_matrix(p.pose.data());
  const auto f = rotate(g, 0, 0, 1);
  return rotate(cam.R, f[0], f[1], f[2]);
}

double angle_deg(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  const double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const double n = std::sqrt((a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]));
  return std::acos(std::clamp(d / std::max(n, 1e-12), -1.0, 1.0)) * 180.0 / M_PI;
}

double joint_error_mm(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (int i = 0; i < 24; ++i)
    s += std::sqrt(std::pow(a[3 * i] - b[3 * i], 2) + std::pow(a[3 * i + 1] - b[3 * i + 1], 2) +
                   std::pow(a[3 * i + 2] - b[3 * i + 2], 2));
  return 1000.0 * s / 24;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

double max_of(const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// One outfit draped on `p`, root-relative in the camera's axes: (1,N,3).
torch::Tensor camera_outfit(const OutfitModel& model, const std::vector<float>& code, const Body& body,
                            const BodyParams& p, const Camera& cam) {
  const std::vector<float> pts = drape_outfit(model, body, p, code);
  const PosedBody posed = body.pose(p);
  std::vector<float> c(pts.size());
  for (size_t i = 0; i < pts.size() / 3; ++i) {
    const auto q = rotate(cam.R, pts[3 * i] - posed.joints[0], pts[3 * i + 1] - posed.joints[1],
                          pts[3 * i + 2] - posed.joints[2]);
    for (int a = 0; a < 3; ++a) c[3 * i + a] = float(q[a]);
  }
  return torch::from_blob(c.data(), {1, int64_t(c.size() / 3), 3}, torch::kFloat32).clone();
}

double chamfer_m2(const torch::Tensor& a, const torch::Tensor& b) {
  torch::NoGradGuard ng;
  return chamfer_squared(a, b).item<double>();
}

// The true body's BODY_25 keypoints through `cam`: the ones the body hides (their 3D point more
// than `hidden_m` behind the body surface at their pixel, or outside the image) left out.
PersonKeypoints view_keypoints(const Body& body, const BodyParams& truth, const Camera& cam, double hidden_m) {
  const PosedBody posed = body.pose(truth);
  const DepthMap depth = rasterize_depth(posed.vertices, body.faces(), cam);
  const auto targets = keypoint_targets(body);
  PersonKeypoints kp;
  for (int k = 0; k < kBody25Count; ++k) {
    const float* X = targets[k].joint >= 0    ? &posed.joints[3 * size_t(targets[k].joint)]
                     : targets[k].vertex >= 0 ? &posed.vertices[3 * size_t(targets[k].vertex)]
                                              : nullptr;
    if (!X) continue;
    const auto p = cam.project({X[0], X[1], X[2]});
    const int u = int(std::lround(p[0])), v = int(std::lround(p[1]));
    if (u < 0 || v < 0 || u >= cam.width || v >= cam.height || !(p[2] > 0)) continue;
    if (p[2] > depth.at(u, v) + hidden_m) continue;
    kp.points[k] = Keypoint{float(p[0]), float(p[1]), 0.9f};
  }
  return kp;
}

// `count` damaged copies of `clean` (drop, confidence noise, pixel noise), the dropped ids of each.
void damage(const PersonKeypoints& clean, const FitStressOptions& o, int count, std::mt19937_64& rng,
            std::vector<PersonKeypoints>& damaged, std::vector<std::vector<int>>& dropped) {
  std::vector<int> detected;
  for (int k = 0; k < kBody25Count; ++k)
    if (clean.points[k].confidence > 0) detected.push_back(k);
  const int drop_n = int(std::lround(o.drop * detected.size()));
  for (int t = 0; t < count; ++t) {
    PersonKeypoints kp = clean;
    std::vector<int> d = detected;
    std::shuffle(d.begin(), d.end(), rng);
    d.resize(size_t(drop_n));
    for (int k : d) kp.points[k] = Keypoint{};
    std::uniform_real_distribution<double> cu(1.0 - o.conf_noise, 1.0);
    std::normal_distribution<double> g(0.0, o.px_noise);
    for (auto& p : kp.points)
      if (p.confidence > 0) {
        p.confidence = float(p.confidence * cu(rng));
        p.x = float(p.x + g(rng));
        p.y = float(p.y + g(rng));
      }
    damaged.push_back(kp);
    dropped.push_back(d);
  }
}

}  // namespace

nlohmann::json bench_fit_stress(const FitStressOptions& o) {
  if (o.trials < 1) throw_error("bench fit-stress", "trials must be >= 1");
  if (o.view_trials < 0) throw_error("bench fit-stress", "view trials must be >= 0");
  if (!(o.drop >= 0 && o.drop < 1)) throw_error("bench fit-stress", "drop must be in [0, 1)");
  const std::string dir = o.sample_dir.empty() ? asset_path("samples") : o.sample_dir;
  FitRequest req;
  req.image = dir + "/sample.png";
  req.mask = dir + "/sample_mask.png";
  req.keypoints = dir + "/sample_keypoints.json";
  req.fit_outfit = false;
  const FitInputs clean = load_fit_inputs(req);
  Body body(default_body_path());
  // The true body and camera of the sample.
  const std::string truth_path = dir + "/sample_truth.json";
  nlohmann::json truth = parse_json(read_file(truth_path), truth_path);
  BodyParams truth_params;
  {
    auto pose = truth.at("body").at("pose").get<std::vector<float>>();
    auto betas = truth.at("body").at("betas").get<std::vector<float>>();
    if (pose.size() != 72) throw_error(truth_path + ": key 'body.pose'", "expected 72 numbers");
    std::copy(pose.begin(), pose.end(), truth_params.pose.begin());
    for (size_t i = 0; i < std::min<size_t>(10, betas.size()); ++i) truth_params.betas[i] = betas[i];
  }
  const Camera truth_cam = camera_from_json(truth.at("camera"), truth_path + ": key 'camera'");
  const auto truth_joints = camera_joints(body, truth_params, truth_cam);

  // The configurations, as body-fit configs in a scratch folder.
  BodyFitOptions base = load_body_fit_options();
  const std::string mocap = o.mocap.empty() ? base.pose_prior_mocap : o.mocap;
  if (mocap.empty()) throw_error("bench fit-stress", "no mocap pose file (give --mocap or set pose_prior_mocap)");
  const std::string scratch = (std::filesystem::temp_directory_path() / ("pd_fit_stress_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(scratch);
  nlohmann::json cfg = parse_json(read_file(asset_path("configs/fit_body.json")), "fit_body.json");
  struct Config {
    std::string name, prior;
    bool front_start_only;
  };
  const std::vector<Config> configs = {{"synthetic", "", false}, {"mocap", mocap, false}, {"mocap_front_start_only", mocap, true}};

  // The damaged keypoint sets of the sample (the same for every configuration).
  std::mt19937_64 rng(o.seed);
  std::vector<PersonKeypoints> damaged;
  std::vector<std::vector<int>> dropped;
  damage(clean.keypoints, o, o.trials, rng, damaged, dropped);

  // The turned views: a camera orbiting the true body, its visible keypoints, damaged copies.
  struct View {
    double yaw = 0;
    Camera cam;
    PersonKeypoints keypoints;
    std::vector<PersonKeypoints> damaged;
    std::vector<std::vector<int>> dropped;
    std::vector<double> joints;
    std::array<double, 3> forward{};
  };
  std::vector<View> views;
  {
    const PosedBody tp = body.pose(truth_params);
    const std::array<double, 3> centre{tp.joints[0], tp.joints[1], tp.joints[2]};
    for (double yaw : o.view_yaws_deg) {
      View v;
      v.yaw = yaw;
      v.cam = Camera::orbit_view(clean.image.width, clean.image.height, centre, 1.9, yaw, 0.0, 0.85, truth_cam.fx);
      v.keypoints = view_keypoints(body, truth_params, v.cam, 0.12);
      damage(v.keypoints, o, o.view_trials, rng, v.damaged, v.dropped);
      v.joints = camera_joints(body, truth_params, v.cam);
      v.forward = camera_forward(truth_params, v.cam);
      views.push_back(std::move(v));
    }
  }
  const OutfitModel model = load_outfit_model();
  std::vector<float> code(size_t(model.code_dim), 0.0f);
  if (model.codes.defined() && model.codes.size(0) > 0) {
    const torch::Tensor c0 = model.codes[0].contiguous().to(torch::kFloat32);
    std::copy(c0.data_ptr<float>(), c0.data_ptr<float>() + model.code_dim, code.begin());
  }

  nlohmann::json out = {{"bench", "fit-stress"}, {"trials", o.trials}, {"drop", o.drop},
                        {"dropped_per_trial", dropped.empty() ? 0 : int(dropped[0].size())},
                        {"conf_noise", o.conf_noise}, {"px_noise", o.px_noise},
                        {"mocap_file", mocap}, {"input", req.image}, {"view_yaws_deg", o.view_yaws_deg},
                        {"view_trials", o.view_trials},
                        {"mix", o.mix >= 0 ? o.mix : base.pose_prior_mocap_mix_samples}};
  for (const View& v : views) {
    int n = 0;
    for (const auto& p : v.keypoints.points) n += p.confidence > 0;
    out["view_keypoints"].push_back({{"yaw_deg", v.yaw}, {"visible", n}});
  }
  for (const Config& c : configs) {
    nlohmann::json jc = cfg;
    jc["pose_prior_mocap"] = c.prior;
    if (o.mix >= 0) jc["pose_prior_mocap_mix_samples"] = o.mix;
    if (c.front_start_only) jc["init_yaws_deg"] = std::vector<double>{0.0};
    const std::string cpath = scratch + "/fit_body_" + c.name + ".json";
    write_file_atomic(cpath, jc.dump(1));
    FitRequest r = req;
    r.body_config = cpath;
    auto fit_with = [&](const PersonKeypoints& kp) {
      FitInputs in = clean;
      in.keypoints = kp;
      in.keypoints_source = InputSource{"", true};
      return run_fit(r, in);
    };
    const FitSession s0 = run_fit(r, clean);
    const auto clean_joints = camera_joints(body, s0.body, s0.camera_original);
    std::vector<double> vs_clean, vs_truth, kp_err, secs;
    for (int t = 0; t < o.trials; ++t) {
      const FitSession s = fit_with(damaged[size_t(t)]);
      const auto j = camera_joints(body, s.body, s.camera_original);
      vs_clean.push_back(joint_error_mm(j, clean_joints));
      vs_truth.push_back(joint_error_mm(j, truth_joints));
      secs.push_back(s.seconds_body);
      auto proj = project_body_keypoints(body, s.body, s.camera_original);
      for (int k : dropped[size_t(t)]) {
        if (!std::isfinite(proj[k][0])) continue;
        kp_err.push_back(std::hypot(proj[k][0] - clean.keypoints.points[k].x, proj[k][1] - clean.keypoints.points[k].y));
      }
    }
    nlohmann::json jr = {{"clean_joint_error_vs_truth_mm", joint_error_mm(clean_joints, truth_joints)},
                         {"clean_reproj_px", s0.reproj_px},
                         {"joint_error_vs_clean_mm_mean", mean(vs_clean)},
                         {"joint_error_vs_clean_mm_max", max_of(vs_clean)},
                         {"joint_error_vs_truth_mm_mean", mean(vs_truth)},
                         {"dropped_keypoint_error_px_mean", mean(kp_err)},
                         {"dropped_keypoint_error_px_median", median(kp_err)},
                         {"seconds_body_mean", mean(secs)}};
    for (const View& v : views) {
      const torch::Tensor truth_outfit = camera_outfit(model, code, body, truth_params, v.cam);
      const FitSession sv = fit_with(v.keypoints);
      const auto jv = camera_joints(body, sv.body, sv.camera_original);
      const torch::Tensor clean_outfit = camera_outfit(model, code, body, sv.body, sv.camera_original);
      std::vector<double> d_truth, d_clean, d_facing, d_chamfer;
      for (size_t t = 0; t < v.damaged.size(); ++t) {
        const FitSession s = fit_with(v.damaged[t]);
        const auto j = camera_joints(body, s.body, s.camera_original);
        d_truth.push_back(joint_error_mm(j, v.joints));
        d_clean.push_back(joint_error_mm(j, jv));
        d_facing.push_back(angle_deg(camera_forward(s.body, s.camera_original), v.forward));
        d_chamfer.push_back(chamfer_m2(camera_outfit(model, code, body, s.body, s.camera_original), clean_outfit));
      }
      jr["views"].push_back(
          {{"yaw_deg", v.yaw},
           {"joint_error_vs_truth_mm", joint_error_mm(jv, v.joints)},
           {"facing_error_deg", angle_deg(camera_forward(sv.body, sv.camera_original), v.forward)},
           {"outfit_chamfer_vs_truth_m2", chamfer_m2(clean_outfit, truth_outfit)},
           {"reproj_px", sv.reproj_px},
           {"damaged_joint_error_vs_truth_mm_mean", mean(d_truth)},
           {"damaged_joint_error_vs_clean_mm_mean", mean(d_clean)},
           {"damaged_facing_error_deg_max", max_of(d_facing)},
           {"damaged_outfit_chamfer_vs_clean_m2_mean", mean(d_chamfer)}});
    }
    out[c.name] = jr;
  }
  std::error_code ec;
  std::filesystem::remove_all(scratch, ec);
  return out;
}

}  // namespace pd
