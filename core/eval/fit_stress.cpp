#include "core/eval/fit_stress.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <unistd.h>
#include <random>
#include <vector>

#include "core/body/body.h"
#include "core/fit/body_fit.h"
#include "core/fit/fit_pipeline.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {

namespace {

std::vector<double> root_relative_joints(const Body& body, const BodyParams& p) {
  BodyParams q = p;
  q.trans = {0, 0, 0};
  PosedBody posed = body.pose(q);
  std::vector<double> j(72);
  for (int i = 0; i < 24; ++i)
    for (int a = 0; a < 3; ++a) j[3 * i + a] = posed.joints[3 * i + a] - posed.joints[a];
  return j;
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

}  // namespace

nlohmann::json bench_fit_stress(const FitStressOptions& o) {
  if (o.trials < 1) throw_error("bench fit-stress", "trials must be >= 1");
  if (!(o.drop >= 0 && o.drop < 1)) throw_error("bench fit-stress", "drop must be in [0, 1)");
  const std::string dir = o.sample_dir.empty() ? asset_path("samples") : o.sample_dir;
  FitRequest req;
  req.image = dir + "/sample.png";
  req.mask = dir + "/sample_mask.png";
  req.keypoints = dir + "/sample_keypoints.json";
  req.fit_outfit = false;
  const FitInputs clean = load_fit_inputs(req);
  Body body(default_body_path());
  // The true body of the sample.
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
  const auto truth_joints = root_relative_joints(body, truth_params);

  // The two priors, as two body-fit configs in a scratch folder.
  BodyFitOptions base = load_body_fit_options();
  const std::string mocap = o.mocap.empty() ? base.pose_prior_mocap : o.mocap;
  if (mocap.empty()) throw_error("bench fit-stress", "no mocap pose file (give --mocap or set pose_prior_mocap)");
  const std::string scratch = (std::filesystem::temp_directory_path() / ("pd_fit_stress_" + std::to_string(::getpid()))).string();
  std::filesystem::create_directories(scratch);
  nlohmann::json cfg = parse_json(read_file(asset_path("configs/fit_body.json")), "fit_body.json");
  const std::vector<std::pair<std::string, std::string>> priors = {{"synthetic", ""}, {"mocap", mocap}};

  // The damaged keypoint sets (the same for both priors).
  std::mt19937_64 rng(o.seed);
  std::vector<int> detected;
  for (int k = 0; k < kBody25Count; ++k)
    if (clean.keypoints.points[k].confidence > 0) detected.push_back(k);
  const int drop_n = int(std::lround(o.drop * detected.size()));
  std::vector<PersonKeypoints> damaged;
  std::vector<std::vector<int>> dropped;
  for (int t = 0; t < o.trials; ++t) {
    PersonKeypoints kp = clean.keypoints;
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

  nlohmann::json out = {{"bench", "fit-stress"}, {"trials", o.trials}, {"drop", o.drop}, {"dropped_per_trial", drop_n},
                        {"detected", detected.size()}, {"conf_noise", o.conf_noise}, {"px_noise", o.px_noise},
                        {"mocap_file", mocap}, {"input", req.image},
                        {"mix", o.mix >= 0 ? o.mix : base.pose_prior_mocap_mix_samples}};
  for (const auto& [name, file] : priors) {
    nlohmann::json c = cfg;
    c["pose_prior_mocap"] = file;
    if (o.mix >= 0) c["pose_prior_mocap_mix_samples"] = o.mix;
    const std::string cpath = scratch + "/fit_body_" + name + ".json";
    write_file_atomic(cpath, c.dump(1));
    FitRequest r = req;
    r.body_config = cpath;
    FitSession s0 = run_fit(r, clean);
    const auto clean_joints = root_relative_joints(body, s0.body);
    std::vector<double> vs_clean, vs_truth, kp_err, secs;
    for (int t = 0; t < o.trials; ++t) {
      FitInputs in = clean;
      in.keypoints = damaged[size_t(t)];
      in.keypoints_source = InputSource{"", true};
      FitSession s = run_fit(r, in);
      const auto j = root_relative_joints(body, s.body);
      vs_clean.push_back(joint_error_mm(j, clean_joints));
      vs_truth.push_back(joint_error_mm(j, truth_joints));
      secs.push_back(s.seconds_body);
      auto proj = project_body_keypoints(body, s.body, s.camera_original);
      for (int k : dropped[size_t(t)]) {
        if (!std::isfinite(proj[k][0])) continue;
        kp_err.push_back(std::hypot(proj[k][0] - clean.keypoints.points[k].x, proj[k][1] - clean.keypoints.points[k].y));
      }
    }
    auto sorted = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      return v;
    };
    out[name] = {{"clean_joint_error_vs_truth_mm", joint_error_mm(clean_joints, truth_joints)},
                 {"clean_reproj_px", s0.reproj_px},
                 {"joint_error_vs_clean_mm_mean", mean(vs_clean)},
                 {"joint_error_vs_clean_mm_max", sorted(vs_clean).back()},
                 {"joint_error_vs_truth_mm_mean", mean(vs_truth)},
                 {"dropped_keypoint_error_px_mean", mean(kp_err)},
                 {"dropped_keypoint_error_px_median", kp_err.empty() ? 0.0 : sorted(kp_err)[kp_err.size() / 2]},
                 {"seconds_body_mean", mean(secs)}};
  }
  std::error_code ec;
  std::filesystem::remove_all(scratch, ec);
  return out;
}

}  // namespace pd
