#include "core/fit/outfit_fit.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/drape/network.h"
#include "core/geom/raster.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"
#include "core/util/json.h"

namespace pd {

namespace {

// For every pixel, the linear index (y*w+x) of the nearest "seed" pixel (seed[i] != 0).
// Uses OpenCV's labelled distance transform (each seed pixel its own label).
std::vector<int32_t> nearest_seed(const std::vector<uint8_t>& seed, int w, int h) {
  cv::Mat src(h, w, CV_8UC1);
  for (int i = 0; i < w * h; ++i) src.data[i] = seed[i] ? 0 : 1;
  cv::Mat dist, labels;
  cv::distanceTransform(src, dist, labels, cv::DIST_L2, 5, cv::DIST_LABEL_PIXEL);
  std::vector<int32_t> label_pixel(size_t(w) * h + 2, -1);
  const int32_t* lab = labels.ptr<int32_t>();
  for (int i = 0; i < w * h; ++i)
    if (seed[i] && lab[i] >= 0 && size_t(lab[i]) < label_pixel.size()) label_pixel[lab[i]] = i;
  std::vector<int32_t> out(size_t(w) * h);
  for (int i = 0; i < w * h; ++i) {
    int32_t l = lab[i];
    out[i] = (l >= 0 && size_t(l) < label_pixel.size()) ? label_pixel[l] : -1;
  }
  return out;
}

torch::Tensor project_points(const torch::Tensor& X, const Camera& cam) {
  // X (...,3) world -> (...,3) {u, v, z}.
  auto R = torch::tensor(std::vector<float>(cam.R.begin(), cam.R.end())).view({3, 3});
  auto t = torch::tensor({float(cam.t[0]), float(cam.t[1]), float(cam.t[2])});
  auto Xc = torch::matmul(X, R.t()) + t;
  auto z = Xc.select(-1, 2);
  auto zs = z.clamp_min(1e-4);
  auto u = Xc.select(-1, 0) / zs * float(cam.fx) + float(cam.cx);
  auto v = Xc.select(-1, 1) / zs * float(cam.fy) + float(cam.cy);
  return torch::stack({u, v, z}, -1);
}

std::vector<uint8_t> visibility_of(const torch::Tensor& uvz, const DepthMap& dm, double tol) {
  auto a = uvz.detach().contiguous();
  const float* p = a.data_ptr<float>();
  const int64_t N = a.size(0);
  std::vector<uint8_t> vis(N, 1);
  for (int64_t i = 0; i < N; ++i) {
    float u = p[3 * i], v = p[3 * i + 1], z = p[3 * i + 2];
    if (!(z > 0)) {
      vis[i] = 0;
      continue;
    }
    int x = int(std::lround(u)), y = int(std::lround(v));
    if (x < 0 || y < 0 || x >= dm.width || y >= dm.height) continue;
    float d = dm.at(x, y);
    if (std::isfinite(d) && z > d + tol) vis[i] = 0;
  }
  return vis;
}

std::vector<float> to_vector(const torch::Tensor& t) {
  auto c = t.detach().to(torch::kFloat32).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

OutfitFitOptions load_outfit_fit_options(const std::string& path_in) {
  std::string path = path_in.empty() ? asset_path("configs/fit_outfit.json") : path_in;
  OutfitFitOptions o;
  if (path_in.empty() && !std::filesystem::exists(path)) return o;
  nlohmann::json j = parse_json(read_file(path), path);
  check_config_version(j, path);
  read_opt(j, "starts", o.starts, path);
  read_opt(j, "coarse_iterations", o.coarse_iterations, path);
  read_opt(j, "refine_iterations", o.refine_iterations, path);
  read_opt(j, "lr", o.lr, path);
  read_opt(j, "beta1", o.beta1, path);
  read_opt(j, "beta2", o.beta2, path);
  read_opt(j, "eps", o.eps, path);
  read_opt(j, "lr_decay", o.lr_decay, path);
  read_opt(j, "eval_every", o.eval_every, path);
  read_opt(j, "visibility_tolerance", o.visibility_tolerance, path);
  read_opt(j, "image_size", o.image_size, path);
  read_opt(j, "splat_radius_px", o.splat_radius_px, path);
  read_opt(j, "init_std", o.init_std, path);
  read_opt(j, "seed", o.seed, path);
  read_opt(j, "start_pool", o.start_pool, path);
  read_opt(j, "outside_weight", o.outside_weight, path);
  if (o.start_pool < 0) throw_error(path, "start_pool >= 0 expected");
  if (!(std::isfinite(o.outside_weight) && o.outside_weight > 0)) throw_error(path, "outside_weight > 0 expected");
  if (o.starts < 1 || o.image_size < 16 || o.eval_every < 1) throw_error(path, "starts >= 1, image_size >= 16, eval_every >= 1 expected");
  return o;
}

MaskChamfer::MaskChamfer(const Mask& mask, double outside_weight)
    : w_(mask.width), h_(mask.height), outside_weight_(outside_weight) {
  if (!(std::isfinite(outside_weight) && outside_weight > 0))
    throw_error("outfit fit", "outside_weight must be a finite number > 0");
  if (mask.count() == 0) throw_error("outfit fit", "the cloth mask is empty");
  scale_ = float(std::max(w_, h_)) / 10.0f;
  std::vector<int32_t> row_of(size_t(w_) * h_, -1);
  std::vector<float> xy;
  for (int y = 0; y < h_; ++y)
    for (int x = 0; x < w_; ++x)
      if (mask.at(x, y)) {
        row_of[size_t(y) * w_ + x] = int32_t(mask_lin_.size());
        mask_lin_.push_back(y * w_ + x);
        xy.push_back(float(x));
        xy.push_back(float(y));
      }
  mask_xy_ = torch::tensor(xy).view({-1, 2});
  auto near = nearest_seed(mask.data, w_, h_);
  nearest_.resize(near.size());
  for (size_t i = 0; i < near.size(); ++i) nearest_[i] = near[i] >= 0 ? row_of[near[i]] : 0;
}

torch::Tensor MaskChamfer::operator()(const torch::Tensor& uv, const std::vector<uint8_t>& visible_in) const {
  const int64_t N = uv.size(0);
  std::vector<uint8_t> visible = visible_in;
  int64_t nvis = 0;
  for (auto v : visible) nvis += v;
  if (nvis == 0) std::fill(visible.begin(), visible.end(), 1), nvis = N;  // nothing visible: use all
  auto uvd = uv.detach().contiguous();
  const float* p = uvd.data_ptr<float>();
  // Point -> mask: nearest mask pixel of the (clamped, rounded) position.
  std::vector<int64_t> vis_idx, target;
  vis_idx.reserve(nvis);
  target.reserve(nvis);
  std::vector<uint8_t> occ(size_t(w_) * h_, 0);
  std::vector<int32_t> occ_point(size_t(w_) * h_, -1);
  for (int64_t i = 0; i < N; ++i) {
    if (!visible[i]) continue;
    float u = p[2 * i], v = p[2 * i + 1];
    if (!std::isfinite(u) || !std::isfinite(v)) continue;
    int x = std::clamp(int(std::lround(u)), 0, w_ - 1), y = std::clamp(int(std::lround(v)), 0, h_ - 1);
    vis_idx.push_back(i);
    target.push_back(nearest_[size_t(y) * w_ + x]);
    if (std::lround(u) == x && std::lround(v) == y) {
      occ[size_t(y) * w_ + x] = 1;
      occ_point[size_t(y) * w_ + x] = int32_t(i);
    }
  }
  if (vis_idx.empty()) return (uv * 0).sum();
  auto vi = torch::tensor(vis_idx, torch::kLong);
  auto tg = torch::tensor(target, torch::kLong);
  auto a = uv.index_select(0, vi);
  auto q = mask_xy_.index_select(0, tg);
  auto term1 = ((a - q) / scale_).pow(2).sum(-1).mean();
  // Mask -> point: nearest occupied pixel of each mask pixel -> its point.
  bool any_occ = false;
  for (auto o : occ) any_occ |= o;
  torch::Tensor term2;
  if (any_occ) {
    auto near = nearest_seed(occ, w_, h_);
    std::vector<int64_t> j(mask_lin_.size());
    for (size_t m = 0; m < mask_lin_.size(); ++m) j[m] = occ_point[near[mask_lin_[m]]];
    auto b = uv.index_select(0, torch::tensor(j, torch::kLong));
    term2 = ((mask_xy_ - b) / scale_).pow(2).sum(-1).mean();
  } else {
    // Every visible point is outside the image: pull the cloud's centre to the mask's.
    term2 = ((a.mean(0) - mask_xy_.mean(0)) / scale_).pow(2).sum();
  }
  return outside_weight_ == 1.0 ? term1 + term2 : outside_weight_ * term1 + term2;
}

Mask splat_points_mask(const std::vector<float>& points, const std::vector<uint8_t>& visible, const Camera& cam,
                       double radius) {
  Mask m;
  m.width = cam.width;
  m.height = cam.height;
  m.data.assign(size_t(m.width) * m.height, 0);
  const size_t N = points.size() / 3;
  for (size_t i = 0; i < N; ++i) {
    if (!visible.empty() && !visible[i]) continue;
    auto p = cam.project({points[3 * i], points[3 * i + 1], points[3 * i + 2]});
    if (!(p[2] > 0)) continue;
    raster_point(p[0], p[1], radius, m.width, m.height, [&](int, int, size_t pix) { m.data[pix] = 1; });
  }
  return m;
}

torch::Tensor average_codes_slerp(const torch::Tensor& codes) {
  torch::NoGradGuard ng;
  auto norms = codes.norm(2, 1);
  auto unit = codes / norms.clamp_min(1e-12).unsqueeze(1);
  auto acc = unit[0].clone();
  for (int64_t i = 1; i < codes.size(0); ++i) {
    auto b = unit[i];
    double cosw = std::clamp(acc.dot(b).item<double>(), -1.0, 1.0);
    double om = std::acos(cosw);
    if (om < 1e-6) {
      acc = ((acc + b) * 0.5);
    } else {
      double s = std::sin(om);
      acc = acc * (std::sin(0.5 * om) / s) + b * (std::sin(0.5 * om) / s);
    }
    acc = acc / acc.norm().clamp_min(1e-12);
  }
  return acc * norms.mean();
}

namespace {

// The `starts` candidates of lowest loss out of opt.start_pool (see OutfitFitOptions).
torch::Tensor select_starts(const DrapeFunction& drape, int d, const Camera& cam, const DepthMap& depth,
                            const MaskChamfer& chamfer, const OutfitFitOptions& opt, torch::Generator& gen) {
  torch::NoGradGuard ng;
  torch::Tensor pool;
  const torch::Tensor& cand = opt.start_candidates;
  if (cand.defined() && cand.numel() > 0) {
    if (cand.dim() != 2 || cand.size(1) != d)
      throw_error("fit_outfit_code", "start candidates must be (K," + std::to_string(d) + ")");
    const int64_t K = cand.size(0);
    pool = K <= opt.start_pool ? cand : cand.index_select(0, torch::randperm(K, gen, torch::kInt64).narrow(0, 0, opt.start_pool));
    pool = pool.to(torch::kFloat32).contiguous();
  } else {
    pool = torch::randn({opt.start_pool, d}, gen) * opt.init_std;
  }
  const int64_t P = pool.size(0);
  if (P <= opt.starts) return pool.clone();
  std::vector<std::pair<double, int64_t>> scored;
  const int64_t chunk = 8;
  for (int64_t c0 = 0; c0 < P; c0 += chunk) {
    torch::Tensor clouds = drape(pool.narrow(0, c0, std::min(chunk, P - c0)));
    for (int64_t t = 0; t < clouds.size(0); ++t) {
      auto uvz = project_points(clouds[t], cam);
      double l = chamfer(uvz.slice(1, 0, 2), visibility_of(uvz, depth, opt.visibility_tolerance)).item<double>();
      scored.push_back({std::isfinite(l) ? l : std::numeric_limits<double>::infinity(), c0 + t});
    }
  }
  std::stable_sort(scored.begin(), scored.end());
  std::vector<int64_t> pick;
  for (int i = 0; i < opt.starts; ++i) pick.push_back(scored[i].second);
  return pool.index_select(0, torch::tensor(pick, torch::kInt64)).clone();
}

}  // namespace

OutfitFitResult fit_outfit_code(const DrapeFunction& drape, int d, const Camera& cam, const Mask& mask,
                                const DepthMap& depth, const OutfitFitOptions& opt, JobContext* ctx,
                                Snapshot<OutfitFitState>* snapshot) {
  auto t0 = std::chrono::steady_clock::now();
  if (cam.width != mask.width || cam.height != mask.height)
    throw_error("fit_outfit_code", "camera image size " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                                       " differs from the mask size " + std::to_string(mask.width) + "x" +
                                       std::to_string(mask.height));
  if (depth.width != cam.width || depth.height != cam.height)
    throw_error("fit_outfit_code", "body depth map size differs from the camera image size");
  torch::AutoGradMode grad_on(true);
  MaskChamfer chamfer(mask, opt.outside_weight);
  torch::Generator gen = at::detail::createCPUGenerator(opt.seed);
  auto codes = opt.start_pool > opt.starts ? select_starts(drape, d, cam, depth, chamfer, opt, gen)
                                           : torch::randn({opt.starts, d}, gen) * opt.init_std;
  codes.set_requires_grad(true);

  OutfitFitResult res;
  const int total = opt.coarse_iterations + opt.refine_iterations;
  double best_loss = std::numeric_limits<double>::infinity();
  torch::Tensor best_code = codes.detach()[0].clone();
  int it_global = 0;
  // Where the iterations' time goes (logged at the end): drape forward, loss
  // (projection, visibility, Chamfer), backward, Adam step.
  using clk = std::chrono::steady_clock;
  double t_fwd = 0, t_loss = 0, t_bwd = 0, t_step = 0;
  auto since = [](clk::time_point a) { return std::chrono::duration<double>(clk::now() - a).count(); };

  // One iteration of a group of starts: drape, loss of each start, backward. With two or more
  // starts and threads the starts are split into two groups that run this on their own thread
  // (the drape kernels then run serially inside each), so a thread goes from its forward to its
  // backward without waiting for the other and the per-start losses run in parallel too.
  struct GroupStep {
    torch::Tensor clouds;  // (T_g,N,3), detached
    std::vector<double> losses;
    std::vector<std::vector<uint8_t>> vis;
    double fwd = 0, loss = 0, bwd = 0;
  };
  auto group_step = [&](const torch::Tensor& z) {
    torch::AutoGradMode on(true);  // worker threads do not inherit the caller's grad mode
    GroupStep g;
    auto ta = clk::now();
    auto clouds = drape(z);  // (T_g,N,3)
    g.fwd = since(ta);
    ta = clk::now();
    if (clouds.dim() != 3 || clouds.size(0) != z.size(0) || clouds.size(2) != 3)
      throw_error("fit_outfit_code", "draping function must return (T,N,3)");
    g.losses.resize(z.size(0));
    g.vis.resize(z.size(0));
    torch::Tensor total_loss = torch::zeros({});
    for (int64_t t = 0; t < z.size(0); ++t) {
      auto uvz = project_points(clouds[t], cam);
      g.vis[t] = visibility_of(uvz, depth, opt.visibility_tolerance);
      auto l = chamfer(uvz.slice(1, 0, 2), g.vis[t]);
      g.losses[t] = l.item<double>();
      total_loss = total_loss + l;
    }
    for (double l : g.losses)
      if (!std::isfinite(l))
        throw_error("outfit fit", "the mask loss is not finite (NaN/inf) in the phase from iteration " +
                                      std::to_string(it_global) + ": a non-finite drape or camera; the best code so far is the last good state");
    g.loss = since(ta);
    ta = clk::now();
    total_loss.backward();
    g.bwd = since(ta);
    g.clouds = clouds.detach();
    return g;
  };

  // One phase: each group of starts runs its own iterations (on its own thread when there are
  // two groups) with its own Adam (Adam is per parameter, so this is the same optimisation as one
  // Adam over all starts) and without waiting for the other group at every iteration: a thread
  // that the UI or the system delays holds back only its own group. The preview shows the best
  // of the groups' latest states and changes as soon as either group has a new one. After the
  // phase the groups' per-iteration losses are merged in iteration order (loss curve, best code).
  auto run_phase = [&](std::vector<torch::Tensor>& zs, int iterations, bool refining) {
    const size_t G = zs.size();
    int64_t T = 0;
    for (const auto& z : zs) T += z.size(0);
    std::vector<std::vector<double>> g_loss(G, std::vector<double>(iterations, INFINITY));
    std::vector<std::vector<torch::Tensor>> g_code(G, std::vector<torch::Tensor>(iterations));
    std::mutex mu;  // guards what follows
    std::vector<int> done(G, 0);
    std::vector<OutfitFitState> latest(G);  // each group's newest state (no points yet: none)
    int shown_group = -1, shown_iteration = -1;
    const int it0 = it_global;
    auto run_group = [&](size_t g) {
      torch::optim::Adam adam({zs[g]}, torch::optim::AdamOptions(opt.lr * std::pow(opt.lr_decay, it0))
                                          .betas({opt.beta1, opt.beta2})
                                          .eps(opt.eps));
      for (int it = 0; it < iterations; ++it) {
        if (ctx) ctx->check_cancelled();
        adam.zero_grad();
        GroupStep st = group_step(zs[g]);
        const size_t br = std::min_element(st.losses.begin(), st.losses.end()) - st.losses.begin();
        const torch::Tensor zb = project_to_unit_ball(zs[g].detach()[static_cast<int64_t>(br)]).clone();
        g_loss[g][it] = st.losses[br];
        g_code[g][it] = zb;
        if (g == 0) {
          t_fwd += st.fwd;  // the first group's thread (the others run alongside)
          t_loss += st.loss;
          t_bwd += st.bwd;
        }
        {
          std::lock_guard<std::mutex> lock(mu);
          done[g] = it + 1;
          const int progress = it0 + *std::min_element(done.begin(), done.end());
          if (snapshot) {
            OutfitFitState& s = latest[g];
            s.points = to_vector(st.clouds[static_cast<int64_t>(br)]);
            s.visible = st.vis[br];
            s.code = to_vector(zb);
            s.iteration = it;
            s.total = total;
            s.loss = st.losses[br];
            s.refining = refining;
            size_t b = g;
            for (size_t k = 0; k < G; ++k)
              if (!latest[k].points.empty() && latest[k].loss < latest[b].loss) b = k;
            if (static_cast<int>(b) != shown_group || latest[b].iteration != shown_iteration) {
              shown_group = static_cast<int>(b);
              shown_iteration = latest[b].iteration;
              OutfitFitState shown = latest[b];
              shown.iteration = progress;
              snapshot->publish(std::move(shown));
            }
          }
          if (ctx) ctx->report(progress, total, st.losses[br], refining ? "refine" : cat(T, " starts"));
        }
        auto ta = clk::now();
        adam.step();
        if (g == 0) t_step += since(ta);
        for (auto& pg : adam.param_groups())
          static_cast<torch::optim::AdamOptions&>(pg.options()).lr(opt.lr * std::pow(opt.lr_decay, it0 + it + 1));
      }
    };
    if (G == 1) {
      run_group(0);
    } else {
      at::parallel_for(0, static_cast<int64_t>(G), 1, [&](int64_t g0, int64_t g1) {
        for (int64_t g = g0; g < g1; ++g) run_group(static_cast<size_t>(g));
      });
    }
    for (int it = 0; it < iterations; ++it, ++it_global) {
      size_t bg = 0;
      for (size_t g = 1; g < G; ++g)
        if (g_loss[g][it] < g_loss[bg][it]) bg = g;
      const bool check = (it_global % opt.eval_every == 0) || it == iterations - 1;
      if (check && g_loss[bg][it] < best_loss) {
        best_loss = g_loss[bg][it];
        best_code = g_code[bg][it];
      }
      res.loss_curve.push_back(g_loss[bg][it]);
    }
  };

  // The starts as one or two leaf groups (two when there are two threads to run them).
  std::vector<torch::Tensor> groups;
  if (opt.starts >= 2 && at::get_num_threads() >= 2 && !at::in_parallel_region()) {
    const int64_t h = (opt.starts + 1) / 2;
    groups.push_back(codes.detach().narrow(0, 0, h).clone().set_requires_grad(true));
    groups.push_back(codes.detach().narrow(0, h, opt.starts - h).clone().set_requires_grad(true));
  } else {
    groups.push_back(codes);
  }
  run_phase(groups, opt.coarse_iterations, false);
  if (opt.refine_iterations > 0) {
    std::vector<torch::Tensor> parts;
    for (const auto& g : groups) parts.push_back(g.detach());
    std::vector<torch::Tensor> refine{average_codes_slerp(torch::cat(parts, 0)).unsqueeze(0).clone().set_requires_grad(true)};
    run_phase(refine, opt.refine_iterations, true);
    const torch::Tensor& z = refine[0];
    // Final state of the refined code.
    torch::NoGradGuard ng;
    auto cloud = drape(z.detach())[0];
    auto uvz = project_points(cloud, cam);
    double l = chamfer(uvz.slice(1, 0, 2), visibility_of(uvz, depth, opt.visibility_tolerance)).item<double>();
    if (l < best_loss) {
      best_loss = l;
      best_code = project_to_unit_ball(z.detach()[0]).clone();
    }
  }
  torch::NoGradGuard ng;
  auto cloud = drape(best_code.unsqueeze(0))[0];
  auto uvz = project_points(cloud, cam);
  res.visible = visibility_of(uvz, depth, opt.visibility_tolerance);
  res.points = to_vector(cloud);
  res.code = to_vector(best_code);
  res.loss = best_loss;
  res.iterations = it_global;
  double radius = opt.splat_radius_px * cam.width / 256.0;
  const Mask splat = splat_points_mask(res.points, res.visible, cam, radius);
  res.mask_iou = mask_iou(splat, mask);
  res.outside_mask = mask_outside_fraction(splat, mask);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("outfit fit: ", it_global, " iterations in ", res.seconds, " s: drape forward ", t_fwd, " s, loss ", t_loss,
           " s, backward ", t_bwd, " s, Adam ", t_step, " s");
  if (snapshot) {
    OutfitFitState s;
    s.points = res.points;
    s.visible = res.visible;
    s.code = res.code;
    s.iteration = total;
    s.total = total;
    s.loss = best_loss;
    s.refining = true;
    snapshot->publish(std::move(s));
  }
  if (ctx) ctx->report(total, total, best_loss, "done");
  return res;
}

OutfitFitResult fit_outfit_code_views(const std::vector<OutfitView>& views, int d, const OutfitFitOptions& opt,
                                      int seed_views, int joint_iterations, JobContext* ctx) {
  if (views.empty()) throw_error("fit_outfit_code_views", "no views");
  auto t0 = std::chrono::steady_clock::now();
  std::vector<MaskChamfer> chamfers;
  for (const auto& v : views) {
    if (v.camera.width != v.mask.width || v.camera.height != v.mask.height || v.depth.width != v.camera.width ||
        v.depth.height != v.camera.height)
      throw_error("fit_outfit_code_views", "a view's camera, mask and depth map differ in size");
    chamfers.emplace_back(v.mask, opt.outside_weight);
  }
  // Mean Chamfer of codes z (1,d) over every view (differentiable when z requires grad).
  auto joint_loss = [&](const torch::Tensor& z) {
    torch::Tensor total = torch::zeros({});
    for (size_t i = 0; i < views.size(); ++i) {
      auto uvz = project_points(views[i].drape(z)[0], views[i].camera);
      total = total + chamfers[i](uvz.slice(1, 0, 2), visibility_of(uvz, views[i].depth, opt.visibility_tolerance));
    }
    return total / double(views.size());
  };
  const int seeds = std::max(1, std::min<int>(seed_views, int(views.size())));
  const int total = seeds * (opt.coarse_iterations + opt.refine_iterations) + joint_iterations;
  torch::Tensor best;
  double best_loss = std::numeric_limits<double>::infinity();
  OutfitFitResult res;
  for (int s = 0; s < seeds; ++s) {
    const size_t vi = size_t(s) * views.size() / size_t(seeds);
    OutfitFitResult r = fit_outfit_code(views[vi].drape, d, views[vi].camera, views[vi].mask, views[vi].depth, opt);
    torch::NoGradGuard ng;
    torch::Tensor z = torch::tensor(r.code).view({1, d});
    const double l = joint_loss(z).item<double>();
    if (l < best_loss) {
      best_loss = l;
      best = z;
    }
    res.iterations += r.iterations;
    if (ctx) ctx->report((s + 1) * (opt.coarse_iterations + opt.refine_iterations), total, l, "single-view codes");
  }
  torch::AutoGradMode grad_on(true);
  torch::Tensor z = best.clone().set_requires_grad(true);
  torch::optim::Adam adam({z}, torch::optim::AdamOptions(opt.lr * std::pow(opt.lr_decay, opt.coarse_iterations))
                                   .betas({opt.beta1, opt.beta2})
                                   .eps(opt.eps));
  for (int it = 0; it < joint_iterations; ++it) {
    if (ctx) ctx->check_cancelled();
    adam.zero_grad();
    torch::Tensor l = joint_loss(z);
    const double lv = l.item<double>();
    if (!std::isfinite(lv)) throw_error("fit_outfit_code_views", "the joint loss is not finite at iteration " + cat(it));
    if (lv < best_loss) {
      best_loss = lv;
      best = project_to_unit_ball(z.detach()[0]).view({1, d}).clone();
    }
    res.loss_curve.push_back(lv);
    l.backward();
    adam.step();
    for (auto& pg : adam.param_groups())
      static_cast<torch::optim::AdamOptions&>(pg.options()).lr(opt.lr * std::pow(opt.lr_decay, opt.coarse_iterations + it + 1));
    if (ctx) ctx->report(seeds * (opt.coarse_iterations + opt.refine_iterations) + it + 1, total, lv, "joint");
  }
  res.iterations += joint_iterations;
  torch::NoGradGuard ng;
  res.code = to_vector(best.view({d}));
  res.loss = best_loss;
  double iou = 0, outside = 0;
  for (size_t i = 0; i < views.size(); ++i) {
    auto cloud = views[i].drape(best)[0];
    auto uvz = project_points(cloud, views[i].camera);
    auto vis = visibility_of(uvz, views[i].depth, opt.visibility_tolerance);
    std::vector<float> pts = to_vector(cloud);
    const double radius = opt.splat_radius_px * views[i].camera.width / 256.0;
    const Mask splat = splat_points_mask(pts, vis, views[i].camera, radius);
    iou += mask_iou(splat, views[i].mask);
    outside += mask_outside_fraction(splat, views[i].mask);
    if (i == 0) {
      res.points = pts;
      res.visible = vis;
    }
  }
  res.mask_iou = iou / double(views.size());
  res.outside_mask = outside / double(views.size());
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  log_info("outfit fit over ", views.size(), " views: mean Chamfer ", best_loss, ", mean mask IoU ", res.mask_iou, " in ",
           res.seconds, " s");
  return res;
}

}  // namespace pd
