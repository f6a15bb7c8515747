#include "core/fit/body_fit.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>

#include "core/body/body_model.h"
#include "core/fit/limb_torso.h"
#include "core/fit/pose_prior.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"
#include "core/util/json.h"

namespace pd {

namespace {

// BODY_25 -> SMPL joint (-1: a landmark vertex instead).
const int kBody25Joint[kBody25Count] = {-1, 12, 17, 19, 21, 16, 18, 20, 0, 2, 5, 8, 1, 4, 7,
                                        -1, -1, -1, -1, -1, -1, -1, -1, -1, -1};

std::string normalise_name(std::string s) {
  std::string out;
  for (char c : s)
    if (std::isalnum(static_cast<unsigned char>(c))) out += char(std::tolower(static_cast<unsigned char>(c)));
  // Common abbreviations: l_/r_ prefixes.
  if (out.rfind("l", 0) == 0 && out.rfind("left", 0) != 0 && out.size() > 1) out = "left" + out.substr(1);
  if (out.rfind("r", 0) == 0 && out.rfind("right", 0) != 0 && out.size() > 1) out = "right" + out.substr(1);
  return out;
}

torch::Tensor gmof(const torch::Tensor& sq, double rho) {
  double r2 = rho * rho;
  return r2 * sq / (sq + r2);
}

// Reduced body model whose vertices are `idx` plus 24 pseudo-vertices carrying the
// regressed joints, so pd::lbs gives exact joints and the chosen vertices cheaply.
BodyModel reduced_model(const BodyModel& m, const std::vector<int64_t>& idx_in) {
  torch::NoGradGuard ng;
  auto idx = torch::tensor(idx_in, torch::kLong);
  const int64_t n = idx.size(0);
  BodyModel r;
  auto jt = m.J_regressor.mm(m.v_template);                                     // (24,3)
  auto js = torch::einsum("jv,vcb->jcb", {m.J_regressor, m.shapedirs});       // (24,3,B)
  r.v_template = torch::cat({m.v_template.index_select(0, idx), jt}, 0).contiguous();
  r.shapedirs = torch::cat({m.shapedirs.index_select(0, idx), js}, 0).contiguous();
  if (m.posedirs.defined())
    r.posedirs = torch::cat({m.posedirs.index_select(0, idx), torch::zeros({kNumJoints, 3, m.posedirs.size(2)})}, 0)
                     .contiguous();
  r.J_regressor = torch::cat({torch::zeros({kNumJoints, n}), torch::eye(kNumJoints)}, 1).contiguous();
  r.weights = torch::cat({m.weights.index_select(0, idx), torch::eye(kNumJoints)}, 0).contiguous();
  r.faces = torch::zeros({0, 3}, torch::kLong);
  r.parents = m.parents;
  r.parts = torch::cat({m.parts.defined() ? m.parts.index_select(0, idx) : torch::zeros({n}, torch::kLong),
                        torch::zeros({kNumJoints}, torch::kLong)});
  r.source = m.source + " (reduced)";
  return r;
}

struct FitTensors {
  torch::Tensor global, body_pose, betas, cam_t;  // (1,3) (1,69) (1,B) (1,3)
};

class Fitter {
 public:
  Fitter(const Body& body, const PersonKeypoints& kp, int width, int height, const BodyFitOptions& opt,
         const Mask* person_mask)
      : body_(body), opt_(opt), width_(width), height_(height) {
    const BodyModel& m = body.model();
    targets_ = keypoint_targets(body);
    cam_ = Camera::front_view(width, height, opt.focal, 20.0);
    R_ = torch::tensor(std::vector<float>(cam_.R.begin(), cam_.R.end())).view({3, 3});
    // Vertices we need: landmark targets + silhouette samples.
    std::vector<int64_t> verts;
    for (const auto& t : targets_)
      if (t.joint < 0 && t.vertex >= 0) verts.push_back(t.vertex);
    num_landmark_rows_ = int(verts.size());
    if (person_mask) {
      if (person_mask->width != width || person_mask->height != height)
        throw_error("fit_body", "person mask size differs from the image size");
      std::mt19937_64 rng(opt.seed);
      std::uniform_int_distribution<int64_t> pick(0, m.num_vertices() - 1);
      for (int i = 0; i < opt.silhouette_vertices; ++i) verts.push_back(pick(rng));
      build_distance_field(*person_mask);
    }
    if (verts.empty()) verts.push_back(0);  // lbs needs at least one vertex row
    reduced_ = reduced_model(m, verts);
    num_betas_ = std::min(10, m.num_betas());
    // Keypoint targets: for each used keypoint, a row of the lbs output.
    std::vector<float> obs, w;
    int lm = 0;
    for (int k = 0; k < kBody25Count; ++k) {
      const auto& t = targets_[k];
      int row = -1;
      if (t.joint >= 0) row = int(verts.size()) + t.joint;
      else if (t.vertex >= 0) row = lm++;
      if (row < 0) continue;
      const auto& p = kp.points[k];
      double c = p.confidence >= opt.min_confidence ? p.confidence : 0.0;
      double jw = std::find(opt.zero_weight_keypoints.begin(), opt.zero_weight_keypoints.end(), k) !=
                          opt.zero_weight_keypoints.end() ? 0.0 : 1.0;
      kp_index_.push_back(k);
      rows_.push_back(row);
      obs.push_back(p.x);
      obs.push_back(p.y);
      w.push_back(float(c * c * jw));
      conf_.push_back(c);
    }
    rows_t_ = torch::tensor(rows_, torch::kLong);
    obs_ = torch::tensor(obs).view({-1, 2});
    w_ = torch::tensor(w);
    n_vertex_rows_ = int(verts.size());
    kp_ = kp;
  }

  // Posed rows (vertex rows then joints), (1, Vr+24, 3) world.
  torch::Tensor posed_rows(const FitTensors& p) {
    auto pose = torch::cat({p.global, p.body_pose}, 1);
    auto out = lbs(reduced_, p.betas, pose, torch::zeros({1, 3}));
    return torch::cat({out.vertices.slice(1, 0, n_vertex_rows_), out.joints}, 1);
  }

  torch::Tensor project(const torch::Tensor& X, const torch::Tensor& cam_t) {
    auto Xc = torch::matmul(X, R_.t()) + cam_t.view({1, 1, 3});
    auto z = Xc.select(-1, 2).clamp_min(1e-3);
    auto u = Xc.select(-1, 0) / z * float(cam_.fx) + float(cam_.cx);
    auto v = Xc.select(-1, 1) / z * float(cam_.fy) + float(cam_.cy);
    return torch::stack({u, v}, -1);
  }

  // Robust data term over the keypoints (weights w: (K)).
  torch::Tensor data_term(const torch::Tensor& rows, const torch::Tensor& cam_t, const torch::Tensor& w) {
    auto uv = project(rows, cam_t).squeeze(0).index_select(0, rows_t_);
    auto sq = (uv - obs_).pow(2).sum(-1);
    return (w * gmof(sq, opt_.rho)).sum();
  }

  torch::Tensor silhouette_term(const torch::Tensor& rows, const torch::Tensor& cam_t) {
    auto sil = rows.slice(1, num_landmark_rows_, n_vertex_rows_);
    auto uv = project(sil, cam_t);  // (1,S,2)
    auto gx = uv.select(-1, 0) / float(width_ - 1) * 2 - 1;
    auto gy = uv.select(-1, 1) / float(height_ - 1) * 2 - 1;
    auto grid = torch::stack({gx, gy}, -1).unsqueeze(1);  // (1,1,S,2)
    auto d = torch::nn::functional::grid_sample(
        dist_, grid, torch::nn::functional::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kBorder).align_corners(true));
    return d.pow(2).mean();
  }

  double torso_depth_init(const FitTensors& p, torch::Tensor& cam_t_out) {
    torch::NoGradGuard ng;
    auto rows = posed_rows(p).squeeze(0);
    auto J = rows.slice(0, n_vertex_rows_);  // (24,3)
    auto P = [&](int k) { return kp_.points[k]; };
    auto ok = [&](int k) { return P(k).confidence >= opt_.min_confidence; };
    std::vector<double> l3, l2;
    const int pairs[2][4] = {{5, 12, 16, 1}, {2, 9, 17, 2}};  // (kp shoulder, kp hip, joint shoulder, joint hip)
    for (auto& pr : pairs)
      if (ok(pr[0]) && ok(pr[1])) {
        l3.push_back((J[pr[2]] - J[pr[3]]).norm().item<double>());
        l2.push_back(std::hypot(P(pr[0]).x - P(pr[1]).x, P(pr[0]).y - P(pr[1]).y));
      }
    double z;
    if (!l3.empty() && l2[0] + (l2.size() > 1 ? l2[1] : 0) > 1.0) {
      double s3 = 0, s2 = 0;
      for (size_t i = 0; i < l3.size(); ++i) {
        s3 += l3[i];
        s2 += l2[i];
      }
      z = opt_.focal * s3 / s2;
    } else {
      // Fallback: keypoint box height vs the body's joint height span.
      auto b = kp_.bbox(float(opt_.min_confidence));
      double h2 = std::max(1.0, double(b[3] - b[1]));
      double h3 = (J.select(1, 1).max() - J.select(1, 1).min()).item<double>();
      z = opt_.focal * h3 / h2;
    }
    // Centre: torso keypoints centre <-> matching joints centre.
    std::vector<int> kps = {2, 5, 9, 12}, js = {17, 16, 2, 1};
    double uc = 0, vc = 0;
    torch::Tensor Xc = torch::zeros({3});
    int n = 0;
    for (size_t i = 0; i < kps.size(); ++i)
      if (ok(kps[i])) {
        uc += P(kps[i]).x;
        vc += P(kps[i]).y;
        Xc += J[js[i]];
        ++n;
      }
    if (n == 0) {
      auto b = kp_.bbox(float(opt_.min_confidence));
      uc = 0.5 * (b[0] + b[2]);
      vc = 0.5 * (b[1] + b[3]);
      Xc = J[0].clone();
      n = 1;
    }
    uc /= n;
    vc /= n;
    Xc /= n;
    auto RX = R_.mv(Xc);
    double tz = z - RX[2].item<double>();
    double tx = z * (uc - cam_.cx) / cam_.fx - RX[0].item<double>();
    double ty = z * (vc - cam_.cy) / cam_.fy - RX[1].item<double>();
    cam_t_out = torch::tensor({float(tx), float(ty), float(tz)}).view({1, 3});
    return z;
  }

  void build_distance_field(const Mask& mask) {
    cv::Mat inv(mask.height, mask.width, CV_8UC1);
    for (int y = 0; y < mask.height; ++y)
      for (int x = 0; x < mask.width; ++x) inv.at<uint8_t>(y, x) = mask.at(x, y) ? 0 : 255;
    cv::Mat dist;
    cv::distanceTransform(inv, dist, cv::DIST_L2, 3);
    dist_ = torch::from_blob(dist.ptr<float>(), {1, 1, mask.height, mask.width}, torch::kFloat32).clone();
    has_sil_ = true;
  }

  // Bending prior on elbows (about their y axis) and knees (about x), SMPLify's signs.
  static torch::Tensor bending(const torch::Tensor& body_pose) {
    // body_pose index = 3*(joint-1) + axis.
    auto le = body_pose.select(1, 3 * 17 + 1), re = body_pose.select(1, 3 * 18 + 1);
    auto lk = body_pose.select(1, 3 * 3 + 0), rk = body_pose.select(1, 3 * 4 + 0);
    return (torch::exp(le) + torch::exp(-re) + torch::exp(-lk) + torch::exp(-rk)).sum();
  }

  const Body& body_;
  BodyFitOptions opt_;
  int width_, height_;
  Camera cam_;
  torch::Tensor R_;
  std::array<KeypointTarget, kBody25Count> targets_;
  BodyModel reduced_;
  int num_betas_ = 10;
  int num_landmark_rows_ = 0, n_vertex_rows_ = 0;
  std::vector<int> kp_index_;
  std::vector<int64_t> rows_;
  std::vector<double> conf_;
  torch::Tensor rows_t_, obs_, w_, dist_;
  bool has_sil_ = false;
  PersonKeypoints kp_;
};

BodyParams to_params(const FitTensors& p) {
  BodyParams b;
  auto g = p.global.detach().contiguous(), bp = p.body_pose.detach().contiguous(), be = p.betas.detach().contiguous();
  for (int i = 0; i < 3; ++i) b.pose[i] = g.data_ptr<float>()[i];
  for (int i = 0; i < 69; ++i) b.pose[3 + i] = bp.data_ptr<float>()[i];
  for (int i = 0; i < std::min<int64_t>(10, be.size(1)); ++i) b.betas[i] = be.data_ptr<float>()[i];
  b.trans = {0, 0, 0};
  return b;
}

Camera with_t(Camera c, const torch::Tensor& t) {
  auto tt = t.detach().contiguous();
  for (int i = 0; i < 3; ++i) c.t[i] = tt.data_ptr<float>()[i];
  return c;
}

}  // namespace

BodyFitOptions load_body_fit_options(const std::string& path_in) {
  std::string path = path_in.empty() ? asset_path("configs/fit_body.json") : path_in;
  BodyFitOptions o;
  if (path_in.empty() && !std::filesystem::exists(path)) return o;
  nlohmann::json j = parse_json(read_file(path), path);
  check_config_version(j, path);
  read_opt(j, "focal", o.focal, path);
  read_opt(j, "crop_size", o.crop_size, path);
  read_opt(j, "crop_margin", o.crop_margin, path);
  read_opt(j, "rho", o.rho, path);
  read_opt(j, "zero_weight_keypoints", o.zero_weight_keypoints, path);
  read_opt(j, "min_confidence", o.min_confidence, path);
  read_opt(j, "pose_prior_weights", o.pose_prior_weights, path);
  read_opt(j, "shape_weights", o.shape_weights, path);
  read_opt(j, "bending_weights", o.bending_weights, path);
  read_opt(j, "silhouette_weights", o.silhouette_weights, path);
  read_opt(j, "torso_weights", o.torso_weights, path);
  for (double w : o.torso_weights)
    if (!(std::isfinite(w) && w >= 0)) throw_error(path + ": key 'torso_weights'", "expected 4 finite weights >= 0");
  read_opt(j, "stage_iterations", o.stage_iterations, path);
  read_opt(j, "camera_iterations", o.camera_iterations, path);
  read_opt(j, "depth_weight", o.depth_weight, path);
  read_opt(j, "init_yaws_deg", o.init_yaws_deg, path);
  if (o.init_yaws_deg.empty() || o.init_yaws_deg.size() > 8) throw_error(path + ": key 'init_yaws_deg'", "expected 1..8 angles");
  for (double y : o.init_yaws_deg)
    if (!std::isfinite(y)) throw_error(path + ": key 'init_yaws_deg'", "expected finite angles (degrees)");
  read_opt(j, "silhouette_vertices", o.silhouette_vertices, path);
  read_opt(j, "pose_prior_components", o.pose_prior_components, path);
  read_opt(j, "pose_prior_samples", o.pose_prior_samples, path);
  read_opt(j, "pose_prior_em_iterations", o.pose_prior_em_iterations, path);
  read_opt(j, "pose_prior_jitter_rad", o.pose_prior_jitter_rad, path);
  read_opt(j, "pose_prior_covariance_reg", o.pose_prior_covariance_reg, path);
  read_opt(j, "pose_prior_mocap", o.pose_prior_mocap, path);
  read_opt(j, "pose_prior_mocap_jitter_rad", o.pose_prior_mocap_jitter_rad, path);
  read_opt(j, "pose_prior_unmeasured_std_rad", o.pose_prior_unmeasured_std_rad, path);
  read_opt(j, "pose_prior_mocap_mix_samples", o.pose_prior_mocap_mix_samples, path);
  read_opt(j, "seed", o.seed, path);
  if (!o.pose_prior_mocap.empty() && std::filesystem::path(o.pose_prior_mocap).is_relative() &&
      !std::filesystem::exists(o.pose_prior_mocap))
    o.pose_prior_mocap = asset_path(o.pose_prior_mocap);
  if (!o.pose_prior_mocap.empty() && !std::filesystem::exists(o.pose_prior_mocap))
    throw_error(path + ": key 'pose_prior_mocap'", "no such pose file: " + o.pose_prior_mocap);
  if (!std::isfinite(o.focal) || !(o.focal > 0))
    throw_error(path + ": key 'focal'", "expected a focal length > 0 px, got " + std::to_string(o.focal));
  if (o.crop_size < 64 || o.crop_size > 4096)
    throw_error(path + ": key 'crop_size'", "expected 64 .. 4096 px, got " + std::to_string(o.crop_size));
  if (!std::isfinite(o.crop_margin) || o.crop_margin < 0.5 || o.crop_margin > 10)
    throw_error(path + ": key 'crop_margin'", "expected 0.5 .. 10, got " + std::to_string(o.crop_margin));
  return o;
}

std::array<KeypointTarget, kBody25Count> keypoint_targets(const Body& body) {
  const BodyModel& m = body.model();
  std::map<std::string, int> lm;
  for (const auto& [name, v] : m.landmarks) lm[normalise_name(name)] = v;
  std::array<KeypointTarget, kBody25Count> t{};
  for (int k = 0; k < kBody25Count; ++k) {
    if (kBody25Joint[k] >= 0) {
      t[k].joint = kBody25Joint[k];
      continue;
    }
    auto it = lm.find(normalise_name(kBody25Names[k]));
    if (it != lm.end() && it->second >= 0 && it->second < m.num_vertices()) t[k].vertex = it->second;
  }
  return t;
}

std::array<std::array<double, 2>, kBody25Count> project_body_keypoints(const Body& body, const BodyParams& params,
                                                                       const Camera& camera) {
  PosedBody posed = body.pose(params);
  auto targets = keypoint_targets(body);
  std::array<std::array<double, 2>, kBody25Count> out{};
  for (int k = 0; k < kBody25Count; ++k) {
    const float* p = nullptr;
    if (targets[k].joint >= 0) p = &posed.joints[3 * targets[k].joint];
    else if (targets[k].vertex >= 0) p = &posed.vertices[3 * targets[k].vertex];
    if (!p) {
      out[k] = {std::nan(""), std::nan("")};
      continue;
    }
    auto uvz = camera.project({p[0], p[1], p[2]});
    out[k] = {uvz[0], uvz[1]};
  }
  return out;
}

BodyFitResult fit_body(const Body& body, const PersonKeypoints& kp, int width, int height, const BodyFitOptions& opt,
                       JobContext* ctx, Snapshot<BodyFitState>* snapshot, const Mask* person_mask,
                       const BodyFitStart* start) {
  auto t0 = std::chrono::steady_clock::now();
  if (width <= 0 || height <= 0) throw_error("fit_body", "image size must be positive");
  if (kp.num_detected(float(opt.min_confidence)) < 4)
    throw_error("fit_body", "too few keypoints (need at least 4 with confidence >= " +
                                std::to_string(opt.min_confidence) + ")");
  torch::AutoGradMode grad_on(true);
  PosePriorConfig pc;
  pc.components = opt.pose_prior_components;
  pc.samples = opt.pose_prior_samples;
  pc.em_iterations = opt.pose_prior_em_iterations;
  pc.jitter_rad = opt.pose_prior_jitter_rad;
  pc.covariance_reg = opt.pose_prior_covariance_reg;
  pc.seed = opt.seed;
  pc.mocap_path = opt.pose_prior_mocap;
  pc.mocap_jitter_rad = opt.pose_prior_mocap_jitter_rad;
  pc.unmeasured_std_rad = opt.pose_prior_unmeasured_std_rad;
  pc.mocap_mix_samples = opt.pose_prior_mocap_mix_samples;
  const PosePrior& prior = default_pose_prior(pc);
  Fitter F(body, kp, width, height, opt, person_mask);

  long evaluations = 0;
  log_debug("body fit: set-up (pose prior, reduced model) ",
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), " s");
  const long total = long(start ? 1 : std::max<size_t>(1, opt.init_yaws_deg.size())) * (opt.camera_iterations +
                     opt.stage_iterations[0] + opt.stage_iterations[1] +
                     opt.stage_iterations[2] + opt.stage_iterations[3]);
  long done = 0;
  auto publish = [&](const FitTensors& p, int stage, double loss) {
    if (snapshot) snapshot->publish(BodyFitState{to_params(p), with_t(F.cam_, p.cam_t), stage, loss});
    if (ctx) {
      ctx->report(done, total, loss, stage == 0 ? "camera" : cat("stage ", stage, "/4"));
      ctx->check_cancelled();
    }
  };

  // Initial state: zero pose and shape, camera from the torso length.
  auto make_init = [&](double yaw) {
    FitTensors p;
    p.global = torch::tensor({0.0f, float(yaw), 0.0f}).view({1, 3});
    p.body_pose = torch::zeros({1, 69});
    p.betas = torch::zeros({1, F.num_betas_});
    F.torso_depth_init(p, p.cam_t);
    return p;
  };

  // Camera stage: translation + global orientation on the torso keypoints.
  std::vector<int64_t> torso_sel;
  for (size_t i = 0; i < F.kp_index_.size(); ++i) {
    int k = F.kp_index_[i];
    torso_sel.push_back(k == 2 || k == 5 || k == 9 || k == 12);
  }
  auto torso_w = torch::tensor(std::vector<float>(F.conf_.begin(), F.conf_.end())).pow(2) *
                 torch::tensor(torso_sel, torch::kLong).to(torch::kFloat32);
  auto run_lbfgs = [&](std::vector<torch::Tensor> params, int iterations, const std::function<torch::Tensor()>& loss_fn,
                       const FitTensors& state, int stage) {
    for (auto& t : params) t.set_requires_grad(true);
    torch::optim::LBFGS optim(params, torch::optim::LBFGSOptions(1.0).max_iter(5).history_size(20).line_search_fn("strong_wolfe")
                                          .tolerance_grad(1e-7).tolerance_change(1e-9));
    double last = 0;
    int chunks = std::max(1, iterations / 5);
    for (int c = 0; c < chunks; ++c) {
      auto closure = [&]() -> torch::Tensor {
        ++evaluations;
        optim.zero_grad();
        auto l = loss_fn();
        l.backward();
        return l;
      };
      std::vector<torch::Tensor> good;  // the parameters before this chunk
      for (const auto& t : params) good.push_back(t.detach().clone());
      double l = optim.step(closure).item<double>();
      bool finite = std::isfinite(l);
      for (const auto& t : params) finite = finite && torch::isfinite(t.detach()).all().item<bool>();
      if (!finite) {
        // Stop with the last good state restored (and shown), naming the step.
        torch::NoGradGuard ng;
        for (size_t i = 0; i < params.size(); ++i) params[i].detach().copy_(good[i]);
        for (auto& t : params) t.set_requires_grad(false);
        if (snapshot) snapshot->publish(BodyFitState{to_params(state), with_t(F.cam_, state.cam_t), stage, last});
        throw_error("body fit", std::string("the loss or the parameters became non-finite (NaN/inf) in ") +
                                    (stage == 0 ? std::string("the camera stage") : cat("stage ", stage, "/4")) +
                                    ", L-BFGS step " + std::to_string(5 * c + 1) + "-" + std::to_string(5 * c + 5) +
                                    ": keypoints or a silhouette with absurd values? The last finite state is kept");
      }
      done += 5;
      publish(state, stage, l);
      if (c > 0 && std::abs(last - l) < 1e-6 * std::max(1.0, std::abs(l))) {
        done += 5 * (chunks - c - 1);
        last = l;
        break;
      }
      last = l;
    }
    for (auto& t : params) t.set_requires_grad(false);
    return last;
  };

  auto camera_stage = [&](FitTensors& p) {
    double z0 = p.cam_t[0][2].item<double>();
    auto loss_fn = [&]() {
      auto rows = F.posed_rows(p);
      auto l = F.data_term(rows, p.cam_t, torso_w);
      return l + opt.depth_weight * (p.cam_t.select(1, 2) - z0).pow(2).sum();
    };
    return run_lbfgs({p.global, p.cam_t}, opt.camera_iterations, loss_fn, p, 0);
  };

  // Four stages over everything (the betas held when the start says so), from `p` in place.
  torch::Tensor start_pose;  // (1,72) the temporal term's anchor
  const double wt = start ? start->temporal_weight : 0.0;
  auto run_stages = [&](FitTensors& p, double loss) {
    for (int s = 0; s < 4; ++s) {
      if (opt.stage_iterations[s] <= 0) continue;
      double wp = opt.pose_prior_weights[s], ws = opt.shape_weights[s], wb = opt.bending_weights[s];
      double wsil = opt.silhouette_weights[s], wtorso = opt.torso_weights[s];
      auto loss_fn = [&]() {
        auto rows = F.posed_rows(p);
        auto l = F.data_term(rows, p.cam_t, F.w_);
        l = l + wp * wp * prior(p.body_pose).sum() + ws * ws * p.betas.pow(2).sum() + wb * wb * Fitter::bending(p.body_pose);
        if (F.has_sil_ && wsil > 0) l = l + wsil * F.silhouette_term(rows, p.cam_t);
        if (wtorso > 0) l = l + wtorso * (limb_torso_depth(rows.slice(1, F.n_vertex_rows_)) / 0.01f).pow(2).sum();
        if (start_pose.defined()) l = l + wt * (torch::cat({p.global, p.body_pose}, 1) - start_pose).pow(2).sum();
        return l;
      };
      std::vector<torch::Tensor> vars{p.global, p.body_pose, p.cam_t};
      if (!(start && start->fix_shape)) vars.push_back(p.betas);
      loss = run_lbfgs(vars, opt.stage_iterations[s], loss_fn, p, s + 1);
      log_debug("body fit stage ", s + 1, ": loss ", loss, " after ", evaluations, " evaluations, ",
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), " s");
    }
    return loss;
  };

  FitTensors best;
  bool flipped = false;
  double loss = 0;
  if (start) {
    for (double v : start->params.pose)
      if (!std::isfinite(v)) throw_error("body fit", "the start pose is not finite");
    for (double v : start->cam_t)
      if (!std::isfinite(v)) throw_error("body fit", "the start camera translation is not finite");
    best.global = torch::tensor(std::vector<float>(start->params.pose.begin(), start->params.pose.begin() + 3)).view({1, 3});
    best.body_pose = torch::tensor(std::vector<float>(start->params.pose.begin() + 3, start->params.pose.end())).view({1, 69});
    best.betas = torch::zeros({1, F.num_betas_});
    for (int i = 0; i < std::min(F.num_betas_, 10); ++i) best.betas[0][i] = start->params.betas[i];
    best.cam_t = torch::tensor({float(start->cam_t[0]), float(start->cam_t[1]), float(start->cam_t[2])}).view({1, 3});
    done += opt.camera_iterations;
    if (wt > 0) start_pose = torch::cat({best.global, best.body_pose}, 1).detach().clone();
    loss = run_stages(best, 0.0);
  } else {
    // Each starting orientation (a turn about the vertical: facing the camera, facing away, ...)
    // is fitted whole, the camera stage and the four stages; the lowest final loss is kept.
    const long per_start = total / long(opt.init_yaws_deg.size());
    double best_loss = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < opt.init_yaws_deg.size(); ++i) {
      const double yaw_deg = opt.init_yaws_deg[i];
      done = long(i) * per_start;
      FitTensors cand = make_init(yaw_deg * M_PI / 180.0);
      const double l = run_stages(cand, camera_stage(cand));
      done = long(i + 1) * per_start;
      log_debug("body fit: start turned ", yaw_deg, " deg: loss ", l);
      if (std::isfinite(l) && l < best_loss) {
        best_loss = l;
        best = cand;
        flipped = std::abs(std::remainder(yaw_deg, 360.0)) > 90.0;
      }
    }
    if (!std::isfinite(best_loss)) throw_error("body fit", "no starting orientation gave a finite fit");
    loss = best_loss;
    // The live preview last showed the last start tried: show the one kept.
    if (opt.init_yaws_deg.size() > 1) publish(best, 4, loss);
  }

  BodyFitResult r;
  r.params = to_params(best);
  r.camera = with_t(F.cam_, best.cam_t);
  r.loss = loss;
  r.flipped = flipped;
  r.projected = project_body_keypoints(body, r.params, r.camera);
  double sum = 0;
  int n = 0;
  for (int k = 0; k < kBody25Count; ++k) r.keypoint_error_px[k] = -1;
  for (size_t i = 0; i < F.kp_index_.size(); ++i) {
    int k = F.kp_index_[i];
    if (F.w_[int64_t(i)].item<float>() <= 0) continue;
    double e = std::hypot(r.projected[k][0] - kp.points[k].x, r.projected[k][1] - kp.points[k].y);
    r.keypoint_error_px[k] = e;
    sum += e;
    ++n;
  }
  r.used_keypoints = n;
  r.reproj_px = n ? sum / n : 0.0;
  r.limb_torso_m = limb_torso_penetration_m(body, r.params);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (snapshot) snapshot->publish(BodyFitState{r.params, r.camera, 4, loss});
  if (ctx) ctx->report(total, total, loss, "done");
  return r;
}

}  // namespace pd
