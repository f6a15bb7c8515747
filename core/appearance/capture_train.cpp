// The capture trainer (see capture_train.h).
#include "core/appearance/capture_train.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <random>

#include "core/appearance/metrics.h"
#include "core/appearance/session_capture.h"
#include "core/drape/model_file.h"
#include "core/fit/body_fit.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/outfit_fit.h"
#include "core/fit/visibility.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/json.h"
#include "core/util/log.h"

namespace pd {

namespace {

using clk = std::chrono::steady_clock;
double since(clk::time_point t) { return std::chrono::duration<double>(clk::now() - t).count(); }

// (3,H,W) float [0,1] of an RGB image; (1,H,W) of a mask.
torch::Tensor image_tensor(const ImageU8& im) {
  auto t = torch::from_blob(const_cast<uint8_t*>(im.data.data()), {im.height, im.width, im.channels}, torch::kUInt8);
  return t.permute({2, 0, 1}).to(torch::kFloat32).div(255.0).contiguous();
}
torch::Tensor mask_tensor(const Mask& m) {
  auto t = torch::from_blob(const_cast<uint8_t*>(m.data.data()), {1, m.height, m.width}, torch::kUInt8);
  return t.to(torch::kFloat32).contiguous();
}

// The image-plane affine of the augmentation: u' = s Rot(theta) (u - c) + c + t, applied to a
// camera (exact for fx == fy: a roll about the optical axis, a focal scale, a principal-point shift).
struct Affine {
  double theta = 0, scale = 1, tx = 0, ty = 0;
};
Camera augment_camera(const Camera& cam, const Affine& a) {
  Camera c = cam;
  const double cs = std::cos(a.theta), sn = std::sin(a.theta);
  const std::array<double, 9> Rz{cs, -sn, 0, sn, cs, 0, 0, 0, 1};
  std::array<double, 9> R{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) R[3 * i + j] += Rz[3 * i + k] * cam.R[3 * k + j];
  std::array<double, 3> t{};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) t[i] += Rz[3 * i + k] * cam.t[k];
  c.R = R;
  c.t = t;
  c.fx *= a.scale;
  c.fy *= a.scale;
  c.cx += a.tx;
  c.cy += a.ty;
  return c;
}
// Warps (C,H,W) images by the affine about the principal point (cx, cy): output pixel u'
// samples u = Rot(-theta) (u' - c - t) / s + c (bilinear, zeros outside).
torch::Tensor warp_image(const torch::Tensor& img, const Affine& a, double cx, double cy) {
  const int64_t H = img.size(1), W = img.size(2);
  auto ys = torch::arange(H, torch::kFloat32).view({H, 1}).expand({H, W});
  auto xs = torch::arange(W, torch::kFloat32).view({1, W}).expand({H, W});
  const double cs = std::cos(a.theta), sn = std::sin(a.theta);
  auto dx = (xs - float(cx + a.tx)) / float(a.scale), dy = (ys - float(cy + a.ty)) / float(a.scale);
  auto sx = float(cs) * dx + float(sn) * dy + float(cx);
  auto sy = -float(sn) * dx + float(cs) * dy + float(cy);
  auto grid = torch::stack({sx * (2.0f / float(W - 1)) - 1.0f, sy * (2.0f / float(H - 1)) - 1.0f}, 2).unsqueeze(0);
  namespace F = torch::nn::functional;
  return F::grid_sample(img.unsqueeze(0), grid,
                        F::GridSampleFuncOptions().mode(torch::kBilinear).padding_mode(torch::kZeros).align_corners(true))[0];
}

std::vector<size_t> evenly(const std::vector<size_t>& all, int count) {
  if (count <= 0 || int(all.size()) <= count) return all;
  std::vector<size_t> out;
  for (int i = 0; i < count; ++i) out.push_back(all[size_t(i) * all.size() / size_t(count)]);
  return out;
}


// The truth composite over white and our render over white for one frame: (1,3,H,W) each,
// and the two person masks.
struct RenderedFrame {
  torch::Tensor ours, truth;
  Mask ours_mask;
};
RenderedFrame render_frame(const Appearance& a, const Body& body, const PreparedCapture& pc, size_t f) {
  torch::NoGradGuard ng;
  const CaptureFrame& fr = pc.capture.frames[f];
  NeuralImages im = decode(a, neural_input(a, body.faces(), pc.scenes[f], fr.camera));
  RenderedFrame r;
  r.ours = composite(im, std::array<float, 3>{1, 1, 1});
  auto person = mask_tensor(fr.person).unsqueeze(0);
  r.truth = person * image_tensor(fr.rgb).unsqueeze(0) + (1.0 - person);
  r.ours_mask = to_mask(im.mask.narrow(1, 0, 1));
  return r;
}

torch::Tensor crop(const torch::Tensor& t, const std::array<int, 4>& b) {
  return t.narrow(2, b[1], b[3] - b[1]).narrow(3, b[0], b[2] - b[0]);
}

}  // namespace

std::vector<size_t> split_frames(const Capture& c, const std::vector<std::string>& splits) {
  std::vector<size_t> out;
  for (size_t i = 0; i < c.frames.size(); ++i)
    if (std::find(splits.begin(), splits.end(), c.frames[i].split) != splits.end()) out.push_back(i);
  return out;
}

CaptureTrainConfig load_capture_train_config(const std::string& path_in) {
  const std::string path = path_in.empty() ? asset_path("configs/capture_appearance.json") : path_in;
  nlohmann::json j = parse_json(read_file(path), path);
  check_config_version(j, path);
  CaptureTrainConfig c;
  c.json = j;
  read_opt(j, "size", c.size, path);
  read_opt(j, "iterations", c.iterations, path);
  read_opt(j, "batch", c.batch, path);
  read_opt(j, "descriptor_dim", c.descriptor_dim, path);
  read_opt(j, "lr_renderer", c.lr_renderer, path);
  read_opt(j, "lr_descriptors", c.lr_descriptors, path);
  read_opt(j, "beta1", c.beta1, path);
  read_opt(j, "beta2", c.beta2, path);
  if (j.contains("loss")) {
    const auto& l = j["loss"];
    read_opt(l, "l1", c.w_l1, path + ": loss");
    read_opt(l, "ms_ssim", c.w_ms_ssim, path + ": loss");
    read_opt(l, "dice", c.w_dice, path + ": loss");
    read_opt(l, "mask_bce", c.w_mask_bce, path + ": loss");
  }
  if (j.contains("augment")) {
    const auto& a = j["augment"];
    read_opt(a, "rotate_deg", c.aug_rotate_deg, path + ": augment");
    read_opt(a, "translate", c.aug_translate, path + ": augment");
    read_opt(a, "scale_min", c.aug_scale_min, path + ": augment");
    read_opt(a, "scale_max", c.aug_scale_max, path + ": augment");
    read_opt(a, "random_background", c.random_background, path + ": augment");
  }
  if (j.contains("raster")) {
    const auto& r = j["raster"];
    read_opt(r, "radius_px", c.raster.radius_px, path + ": raster");
    read_opt(r, "max_per_pixel", c.raster.max_per_pixel, path + ": raster");
    read_opt(r, "opacity", c.raster.opacity, path + ": raster");
    read_opt(r, "occlusion_eps", c.raster.occlusion_eps, path + ": raster");
  }
  read_opt(j, "eval_every", c.eval_every, path);
  read_opt(j, "eval_frames", c.eval_frames, path);
  read_opt(j, "fill_neighbours", c.fill_neighbours, path);
  if (c.fill_neighbours < 1) throw_error(path + ": key 'fill_neighbours'", "expected a count >= 1");
  read_opt(j, "checkpoint_every", c.checkpoint_every, path);
  if (j.contains("code_fit")) {
    const auto& f = j["code_fit"];
    read_opt(f, "views", c.code_views, path + ": code_fit");
    read_opt(f, "seed_views", c.code_seed_views, path + ": code_fit");
    read_opt(f, "joint_iterations", c.code_joint_iterations, path + ": code_fit");
    read_opt(f, "coarse_iterations", c.code_coarse_iterations, path + ": code_fit");
    read_opt(f, "refine_iterations", c.code_refine_iterations, path + ": code_fit");
  }
  if (c.size < 32) throw_error(path, "size: expected at least 32 pixels");
  if (c.batch < 1) throw_error(path, "batch: expected at least 1");
  if (c.descriptor_dim < 1) throw_error(path, "descriptor_dim: expected at least 1");
  if (c.aug_scale_min <= 0 || c.aug_scale_max < c.aug_scale_min)
    throw_error(path, "augment: expected 0 < scale_min <= scale_max");
  return c;
}

PreparedCapture prepare_capture(const std::string& dir, const Body& body, const OutfitModel& drape,
                                const std::string& body_mode, const CaptureTrainConfig& cfg, bool points,
                                uint64_t seed, JobContext* ctx, const std::vector<std::string>& splits) {
  if (body_mode != "truth" && body_mode != "fit" && body_mode != "fitted")
    throw_error("--body", "expected truth, fit or fitted, got '" + body_mode + "'");
  PreparedCapture pc;
  CaptureLoadOptions lo;
  lo.width = cfg.size;
  lo.splits = splits;
  lo.truth = body_mode != "fit";
  if (body_mode == "fitted") lo.bodies_file = "fitted.json";
  pc.capture = load_capture(dir, lo);
  const Capture& c = pc.capture;
  if (split_frames(c, {"train"}).empty()) throw_error(dir + "/capture.json", "no frames of the split \"train\"");
  pc.bodies.resize(c.frames.size());
  std::vector<Camera> cameras(c.frames.size());
  if (body_mode != "fit") {
    for (size_t f = 0; f < c.frames.size(); ++f) {
      if (!c.frames[f].has_truth)
        throw_error(dir + "/" + lo.bodies_file, "no body for frame " + c.frames[f].name + " (--body " + body_mode +
                                                    " needs it; try --body fit)");
      pc.bodies[f] = c.frames[f].body;
    }
  } else {
    BodyFitOptions bo = load_body_fit_options();
    for (size_t f = 0; f < c.frames.size(); ++f) {
      if (ctx) ctx->check_cancelled();
      const CaptureFrame& fr = c.frames[f];
      if (!fr.has_keypoints)
        throw_error(dir + "/" + fr.name + "_keypoints.json", "missing: --body fit needs the frame's keypoints");
      BodyFitResult r = fit_body(body, fr.keypoints, c.width, c.height, bo, nullptr, nullptr, &fr.person);
      pc.bodies[f] = r.params;
      pc.capture.frames[f].camera = r.camera;
      if (ctx) ctx->report(long(f + 1), long(c.frames.size()), r.reproj_px, "body fit " + fr.name);
    }
  }
  pc.scenes.resize(c.frames.size());
  for (size_t f = 0; f < c.frames.size(); ++f) pc.scenes[f].body_vertices = body.pose(pc.bodies[f]).vertices;
  if (!points) return pc;
  // A capture made from a fit session keeps the session's code.
  if (body_mode == "fitted" && c.info.contains("code")) {
    const std::string where = dir + "/capture.json: key 'code'";
    try {
      pc.code = c.info.at("code").get<std::vector<float>>();
    } catch (const nlohmann::json::exception&) {
      throw_error(where, "expected an array of numbers");
    }
    if (int(pc.code.size()) != drape.code_dim)
      throw_error(where, "has " + std::to_string(pc.code.size()) + " numbers, the draping model's codes " +
                             std::to_string(drape.code_dim));
    for (float v : pc.code)
      if (!std::isfinite(v)) throw_error(where, "expected finite numbers");
    pc.code_mask_iou = c.info.value("code_mask_iou", 0.0);
    for (size_t f = 0; f < c.frames.size(); ++f) pc.scenes[f].points = drape_outfit(drape, body, pc.bodies[f], pc.code);
    return pc;
  }

  // One code for the capture: fitted jointly on `code_views` training frames' cloth masks.
  std::vector<OutfitView> views;
  for (size_t f : evenly(split_frames(c, {"train"}), cfg.code_views)) {
    const CaptureFrame& fr = pc.capture.frames[f];
    if (fr.cloth.count() == 0) continue;
    OutfitView v;
    v.drape = make_drape_function(drape, body, pc.bodies[f]);
    v.camera = fr.camera;
    v.mask = fr.cloth;
    v.depth = rasterize_depth(pc.scenes[f].body_vertices, body.faces(), fr.camera);
    views.push_back(std::move(v));
  }
  if (views.empty()) throw_error(dir, "no training frame shows any cloth (every cloth mask is empty)");
  OutfitFitOptions oo = load_outfit_fit_options();
  oo.seed = seed;
  if (cfg.code_coarse_iterations >= 0) oo.coarse_iterations = cfg.code_coarse_iterations;
  if (cfg.code_refine_iterations >= 0) oo.refine_iterations = cfg.code_refine_iterations;
  if (drape.codes.defined()) {
    oo.start_candidates = drape.codes;
    oo.start_pool = std::max(oo.start_pool, oo.starts);
  }
  OutfitFitResult code = fit_outfit_code_views(views, drape.code_dim, oo, cfg.code_seed_views, cfg.code_joint_iterations, ctx);
  pc.code = code.code;
  pc.code_mask_iou = code.mask_iou;
  for (size_t f = 0; f < c.frames.size(); ++f) pc.scenes[f].points = drape_outfit(drape, body, pc.bodies[f], pc.code);
  return pc;
}

FrameScores score_frames(const Appearance& a, const Body& body, const PreparedCapture& pc,
                         const std::vector<size_t>& frames) {
  FrameScores s;
  for (size_t f : frames) {
    RenderedFrame r = render_frame(a, body, pc, f);
    auto box = person_crop(pc.capture.frames[f].person, r.ours_mask);
    auto ours = crop(r.ours, box), truth = crop(r.truth, box);
    const int side = std::min(box[2] - box[0], box[3] - box[1]);
    s.ssim += ssim(ours, truth).item<double>();
    s.ms_ssim += ms_ssim(ours, truth, std::min(5, ms_ssim_scales(side))).item<double>();
    s.psnr += psnr(ours, truth).item<double>();
    ++s.frames;
  }
  if (s.frames > 0) {
    s.ssim /= s.frames;
    s.ms_ssim /= s.frames;
    s.psnr /= s.frames;
  }
  return s;
}

double flicker_ratio(const Appearance& a, const Body& body, const PreparedCapture& pc, const std::vector<size_t>& frames) {
  if (frames.size() < 2) throw_error("flicker", "needs at least two consecutive frames");
  std::vector<RenderedFrame> rs;
  std::array<int, 4> box{1 << 30, 1 << 30, 0, 0};
  for (size_t f : frames) {
    rs.push_back(render_frame(a, body, pc, f));
    auto b = person_crop(pc.capture.frames[f].person, rs.back().ours_mask);
    box = {std::min(box[0], b[0]), std::min(box[1], b[1]), std::max(box[2], b[2]), std::max(box[3], b[3])};
  }
  double ours = 0, truth = 0;
  for (size_t i = 1; i < rs.size(); ++i) {
    ours += (crop(rs[i].ours, box) - crop(rs[i - 1].ours, box)).abs().mean().item<double>();
    truth += (crop(rs[i].truth, box) - crop(rs[i - 1].truth, box)).abs().mean().item<double>();
  }
  if (truth <= 0) throw_error("flicker", "the true frames do not change: no motion to compare with");
  return ours / truth;
}

namespace {

// Per-capture trainable state and its fixed training targets.
struct TrainCapture {
  PreparedCapture prepared;
  Appearance appearance;  // shares the renderer
  std::vector<size_t> train, heldout;
  std::vector<torch::Tensor> rgb, person, cloth;  // per frame (3,H,W), (1,H,W), (1,H,W); train frames only
  // Per descriptor row: ever given a non-zero gradient (seen in some training frame), bool (N).
  torch::Tensor seen_points, seen_body;
};

// Marks the rows of `descriptors` whose gradient is non-zero in `seen`.
void mark_seen(const torch::Tensor& descriptors, torch::Tensor& seen) {
  if (!descriptors.defined() || !descriptors.grad().defined()) return;
  seen.logical_or_(descriptors.grad().abs().sum(1) > 0);
}

}  // namespace

int fill_unseen_descriptors(torch::Tensor& descriptors, const std::vector<float>& positions, const torch::Tensor& seen,
                            int k) {
  torch::NoGradGuard ng;
  const int64_t n = descriptors.size(0);
  if (int64_t(positions.size()) != 3 * n || seen.numel() != n)
    throw_error("fill unseen descriptors", "expected " + std::to_string(n) + " positions and seen flags");
  const torch::Tensor seen_idx = seen.nonzero().view(-1), unseen_idx = seen.logical_not().nonzero().view(-1);
  if (seen_idx.numel() == 0 || unseen_idx.numel() == 0) return 0;
  const torch::Tensor pos = torch::from_blob(const_cast<float*>(positions.data()), {n, 3}, torch::kFloat32).clone();
  const torch::Tensor ps = pos.index_select(0, seen_idx), pu = pos.index_select(0, unseen_idx);
  const int64_t kk = std::min<int64_t>(k, seen_idx.numel());
  torch::Tensor filled = torch::empty({unseen_idx.numel(), descriptors.size(1)});
  const torch::Tensor seen_desc = descriptors.index_select(0, seen_idx);
  for (int64_t a = 0; a < unseen_idx.numel(); a += 2048) {  // blocks: bounded memory for the distances
    const int64_t len = std::min<int64_t>(2048, unseen_idx.numel() - a);
    const torch::Tensor nn = std::get<1>(torch::cdist(pu.narrow(0, a, len), ps).topk(kk, 1, /*largest=*/false));
    filled.narrow(0, a, len).copy_(seen_desc.index_select(0, nn.reshape(-1)).view({len, kk, -1}).mean(1));
  }
  descriptors.index_copy_(0, unseen_idx, filled);
  return int(unseen_idx.numel());
}

namespace {

void save_checkpoint(const std::string& path, int iteration, double seconds, const std::vector<TrainCapture>& caps,
                     const NeuralRenderer& renderer, torch::optim::Adam& adam, const nlohmann::json& log) {
  torch::serialize::OutputArchive ar;
  ar.write("iteration", torch::tensor(int64_t(iteration)));
  ar.write("seconds", torch::tensor(seconds));
  const std::string lj = log.dump();
  auto lt = torch::empty({int64_t(lj.size())}, torch::kUInt8);
  std::memcpy(lt.data_ptr<uint8_t>(), lj.data(), lj.size());
  ar.write("log", lt);
  for (size_t c = 0; c < caps.size(); ++c) {
    if (caps[c].appearance.point_descriptors.defined())
      ar.write("points." + std::to_string(c), caps[c].appearance.point_descriptors.detach());
    ar.write("body." + std::to_string(c), caps[c].appearance.body_descriptors.detach());
    if (caps[c].seen_points.defined()) ar.write("seen_points." + std::to_string(c), caps[c].seen_points);
    if (caps[c].seen_body.defined()) ar.write("seen_body." + std::to_string(c), caps[c].seen_body);
  }
  for (const auto& p : renderer->named_parameters()) ar.write("renderer." + p.key(), p.value().detach());
  for (const auto& b : renderer->named_buffers()) ar.write("renderer." + b.key(), b.value().detach());
  torch::serialize::OutputArchive opt;
  adam.save(opt);
  ar.write("adam", opt);
  const std::string tmp = path + ".tmp";
  ar.save_to(tmp);
  std::filesystem::rename(tmp, path);
}

// Returns the iteration to continue from (0 when there is no checkpoint).
// True when every gradient the optimiser would apply is finite.
bool gradients_finite(torch::optim::Adam& adam) {
  std::vector<torch::Tensor> finite;
  for (auto& group : adam.param_groups())
    for (auto& p : group.params())
      if (p.grad().defined()) finite.push_back(torch::isfinite(p.grad()).all());
  return finite.empty() || torch::stack(finite).all().item<bool>();
}

int load_checkpoint(const std::string& path, std::vector<TrainCapture>& caps, NeuralRenderer& renderer,
                    torch::optim::Adam& adam, double& seconds, nlohmann::json& log) {
  if (!std::filesystem::exists(path)) return 0;
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path);
  } catch (const std::exception& e) {
    throw_error(path, std::string("unreadable checkpoint: ") + e.what());
  }
  torch::NoGradGuard ng;
  auto read = [&](const std::string& key, torch::Tensor& dst) {
    torch::Tensor v;
    if (!ar.try_read(key, v)) throw_error(path, "checkpoint has no \"" + key + "\"");
    if (v.sizes() != dst.sizes()) throw_error(path, "checkpoint \"" + key + "\" has another shape (another capture or config?)");
    dst.copy_(v);
  };
  auto scalar = [&](const std::string& key) {
    torch::Tensor v;  // a fresh tensor per read: the archive's storage cannot be resized
    if (!ar.try_read(key, v)) throw_error(path, "checkpoint has no \"" + key + "\"");
    return v;
  };
  const int it = int(scalar("iteration").item<int64_t>());
  seconds = scalar("seconds").item<double>();
  torch::Tensor lt = scalar("log").contiguous();
  log = nlohmann::json::parse(std::string(reinterpret_cast<const char*>(lt.data_ptr<uint8_t>()), size_t(lt.numel())));
  for (size_t c = 0; c < caps.size(); ++c) {
    if (caps[c].appearance.point_descriptors.defined()) read("points." + std::to_string(c), caps[c].appearance.point_descriptors);
    read("body." + std::to_string(c), caps[c].appearance.body_descriptors);
    // Which rows were seen (a checkpoint of an older version: all of them, nothing is filled).
    for (auto [key, seen] : {std::pair<std::string, torch::Tensor*>{"seen_points.", &caps[c].seen_points},
                             {"seen_body.", &caps[c].seen_body}}) {
      if (!seen->defined()) continue;
      torch::Tensor v;
      if (ar.try_read(key + std::to_string(c), v) && v.sizes() == seen->sizes())
        seen->copy_(v.to(torch::kBool));
      else
        seen->fill_(true);
    }
  }
  for (auto& p : renderer->named_parameters()) read("renderer." + p.key(), p.value());
  for (auto& b : renderer->named_buffers()) read("renderer." + b.key(), b.value());
  torch::serialize::InputArchive opt;
  ar.read("adam", opt);
  adam.load(opt);
  log_info("capture-appearance: resumed from ", path, " at iteration ", it);
  return it;
}

}  // namespace

CaptureTrainResult capture_appearance(const CaptureTrainOptions& options, JobContext* ctx) {
  CaptureTrainOptions o = options;
  if (!o.session.empty()) {
    // A fit session: its capture folder first, trained on the fitted bodies and the session's code.
    if (!o.captures.empty()) throw_error("--session", "give a session or capture folders, not both");
    if (o.prior) throw_error("--session", "the renderer prior is trained on capture folders");
    if (o.out.empty()) throw_error("--out", "no output file given");
    SessionCaptureOptions so;
    so.session = o.session;
    so.out = o.session_capture.empty() ? o.out + ".capture" : o.session_capture;
    so.person_masks = o.person_masks;
    so.max_frames = o.session_frames;
    if (ctx) ctx->report(0, 1, 0.0, "capture folder from the session");
    write_session_capture(so, ctx);
    o.captures = {so.out};
    o.body_mode = "fitted";
  }
  if (o.captures.empty()) throw_error("--capture", "no capture folder given");
  if (o.out.empty()) throw_error("--out", "no output file given");
  if (!o.prior && o.captures.size() != 1) throw_error("--capture", "one capture per appearance (many only with --prior)");
  CaptureTrainConfig cfg = load_capture_train_config(o.config);
  if (o.iterations > 0) cfg.iterations = o.iterations;
  if (o.size > 0) cfg.size = o.size;
  torch::manual_seed(o.seed);
  std::mt19937_64 rng(o.seed);
  const auto t_start = clk::now();

  const std::string body_path = o.body_path.empty() ? default_body_path() : o.body_path;
  Body body(body_path);
  OutfitModel drape = load_outfit_model(o.drape_model, body_path);
  const std::string drape_fp = std::filesystem::exists(drape.source) ? body_fingerprint(drape.source) : "";

  // Renderer: the prior (or --init), else a fresh one.
  RendererConfig rcfg;
  NeuralRenderer renderer{nullptr};
  std::string init = o.init;
  if (init.empty() && !o.no_init && std::filesystem::exists(default_renderer_prior_path())) init = default_renderer_prior_path();
  if (!init.empty() && !o.no_init) {
    renderer = load_renderer(init, &rcfg);
    log_info("capture-appearance: renderer from ", init);
  } else {
    rcfg = load_renderer_config(o.renderer_config.empty() ? default_renderer_config_path() : o.renderer_config);
    renderer = NeuralRenderer(rcfg);
  }
  if (rcfg.in_channels != cfg.descriptor_dim + 2)
    throw_error(init.empty() ? "renderer config" : init, "renderer takes " + std::to_string(rcfg.in_channels) +
                                                            " input channels; descriptors need " +
                                                            std::to_string(cfg.descriptor_dim + 2));
  renderer->train();

  std::vector<TrainCapture> caps(o.captures.size());
  for (size_t c = 0; c < caps.size(); ++c) {
    TrainCapture& tc = caps[c];
    log_info("capture-appearance: preparing ", o.captures[c]);
    if (ctx) ctx->report(long(c), long(caps.size()), 0.0, "prepare " + std::filesystem::path(o.captures[c]).filename().string());
    tc.prepared = prepare_capture(o.captures[c], body, drape, o.body_mode, cfg, !o.baseline, o.seed + c, ctx);
    const Capture& cap = tc.prepared.capture;
    tc.train = split_frames(cap, {"train"});
    tc.heldout = evenly(split_frames(cap, {"heldout_camera", "heldout_pose"}), cfg.eval_frames);
    tc.rgb.resize(cap.frames.size());
    tc.person.resize(cap.frames.size());
    tc.cloth.resize(cap.frames.size());
    for (size_t f : tc.train) {
      tc.rgb[f] = image_tensor(cap.frames[f].rgb);
      tc.person[f] = mask_tensor(cap.frames[f].person);
      tc.cloth[f] = mask_tensor(cap.frames[f].cloth);
    }
    Appearance& a = tc.appearance;
    a.renderer_config = rcfg;
    a.renderer = renderer;
    a.raster = cfg.raster;
    if (!o.baseline) {
      a.point_descriptors = torch::randn({int64_t(tc.prepared.scenes[tc.train[0]].points.size() / 3), cfg.descriptor_dim})
                                .set_requires_grad(true);
      a.code = tc.prepared.code;
      tc.seen_points = torch::zeros({a.point_descriptors.size(0)}, torch::kBool);
    }
    a.body_descriptors = torch::randn({body.num_vertices(), cfg.descriptor_dim}).set_requires_grad(true);
    tc.seen_body = torch::zeros({a.body_descriptors.size(0)}, torch::kBool);
    a.betas.assign(tc.prepared.bodies[tc.train[0]].betas.begin(), tc.prepared.bodies[tc.train[0]].betas.end());
    a.body_fingerprint = body_fingerprint(body_path);
    a.body_name = std::filesystem::path(body_path).filename().string();
    a.drape_fingerprint = o.baseline ? "" : drape_fp;
    a.capture = {{"folder", std::filesystem::path(o.captures[c]).filename().string()},
                 {"frames", tc.train.size()},
                 {"width", cap.width},
                 {"height", cap.height},
                 {"body", o.body_mode},
                 {"code_mask_iou", tc.prepared.code_mask_iou}};
    {
      // The pixel scale of the training frames (render_at_captured_scale keeps renders at it).
      std::vector<double> ppm;
      for (size_t f : tc.train) ppm.push_back(scene_pixels_per_metre(tc.prepared.scenes[f], cap.frames[f].camera));
      std::nth_element(ppm.begin(), ppm.begin() + ppm.size() / 2, ppm.end());
      if (!ppm.empty() && ppm[ppm.size() / 2] > 0) a.capture["pixels_per_metre"] = ppm[ppm.size() / 2];
    }
  }

  std::vector<torch::Tensor> desc;
  for (auto& tc : caps) {
    if (tc.appearance.point_descriptors.defined()) desc.push_back(tc.appearance.point_descriptors);
    desc.push_back(tc.appearance.body_descriptors);
  }
  std::vector<torch::optim::OptimizerParamGroup> groups;
  groups.emplace_back(renderer->parameters(),
                      std::make_unique<torch::optim::AdamOptions>(
                          torch::optim::AdamOptions(cfg.lr_renderer).betas({cfg.beta1, cfg.beta2})));
  groups.emplace_back(desc, std::make_unique<torch::optim::AdamOptions>(
                                torch::optim::AdamOptions(cfg.lr_descriptors).betas({cfg.beta1, cfg.beta2})));
  torch::optim::Adam adam(groups);

  const std::string ckpt = o.out + ".ckpt";
  nlohmann::json log = nlohmann::json::array();
  double seconds_before = 0;
  int start = o.resume ? load_checkpoint(ckpt, caps, renderer, adam, seconds_before, log) : 0;
  // The iteration the checkpoint on disk holds (-1: none of this run's).
  int checkpoint_at = o.resume && std::filesystem::exists(ckpt) ? start : -1;

  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const int W = caps[0].prepared.capture.width, H = caps[0].prepared.capture.height;
  auto elapsed = [&] { return seconds_before + since(t_start); };
  double last_heldout_ssim = -1;
  auto evaluate = [&](int it, double loss) {
    renderer->eval();
    FrameScores total;
    for (auto& tc : caps) {
      if (tc.heldout.empty()) continue;
      FrameScores s = score_frames(tc.appearance, body, tc.prepared, tc.heldout);
      total.ssim += s.ssim * s.frames;
      total.ms_ssim += s.ms_ssim * s.frames;
      total.psnr += s.psnr * s.frames;
      total.frames += s.frames;
    }
    renderer->train();
    nlohmann::json e = {{"iteration", it}, {"seconds", elapsed()}, {"loss", loss}};
    if (total.frames > 0) {
      e["heldout_ssim"] = total.ssim / total.frames;
      e["heldout_ms_ssim"] = total.ms_ssim / total.frames;
      e["heldout_psnr"] = total.psnr / total.frames;
      last_heldout_ssim = total.ssim / total.frames;
      log_info("capture-appearance: iteration ", it, " (", int(elapsed()), " s): loss ", loss, ", held-out SSIM ",
               e["heldout_ssim"].get<double>(), ", MS-SSIM ", e["heldout_ms_ssim"].get<double>());
    }
    log.push_back(e);
  };

  double loss_avg = 0;
  std::vector<double> loss_curve;
  bool stopped_early = false;
  int it = start;
  for (; it < cfg.iterations; ++it) {
    if (ctx && ctx->cancelled()) {  // keep what was trained: --resume continues from here
      save_checkpoint(ckpt, it, elapsed(), caps, renderer, adam, log);
      log_info("capture-appearance: cancelled at iteration ", it, "; checkpoint ", ckpt);
      throw JobCancelled();
    }
    if (o.max_minutes > 0 && elapsed() > o.max_minutes * 60.0) {
      log_info("capture-appearance: --max-minutes reached at iteration ", it, "; checkpoint ", ckpt, " (--resume continues)");
      stopped_early = true;
      break;
    }
    std::vector<torch::Tensor> inputs, targets, persons, cloths, bgs;
    for (int b = 0; b < cfg.batch; ++b) {
      TrainCapture& tc = caps[size_t(u01(rng) * caps.size()) % caps.size()];
      const size_t f = tc.train[size_t(u01(rng) * tc.train.size()) % tc.train.size()];
      const Camera& cam = tc.prepared.capture.frames[f].camera;
      Affine aff;
      aff.theta = (2 * u01(rng) - 1) * cfg.aug_rotate_deg * M_PI / 180.0;
      aff.scale = cfg.aug_scale_min + u01(rng) * (cfg.aug_scale_max - cfg.aug_scale_min);
      aff.tx = (2 * u01(rng) - 1) * cfg.aug_translate * W;
      aff.ty = (2 * u01(rng) - 1) * cfg.aug_translate * H;
      inputs.push_back(neural_input(tc.appearance, body.faces(), tc.prepared.scenes[f], augment_camera(cam, aff)));
      auto stacked = warp_image(torch::cat({tc.rgb[f], tc.person[f], tc.cloth[f]}, 0), aff, cam.cx, cam.cy);
      auto person = stacked.narrow(0, 3, 1);
      std::array<float, 3> bg{1, 1, 1};
      if (cfg.random_background) bg = {float(u01(rng)), float(u01(rng)), float(u01(rng))};
      auto bgt = torch::tensor({bg[0], bg[1], bg[2]}).view({3, 1, 1});
      targets.push_back(person * stacked.narrow(0, 0, 3) + (1.0 - person) * bgt);
      persons.push_back(person);
      cloths.push_back(stacked.narrow(0, 4, 1));
      bgs.push_back(bgt.expand({3, H, W}));
    }
    auto x = torch::cat(inputs, 0);
    NeuralImages im = decode(caps[0].appearance, x);
    auto pred = composite(im, torch::stack(bgs, 0));
    auto target = torch::stack(targets, 0);
    auto loss = cfg.w_l1 * (pred - target).abs().mean() +
                cfg.w_ms_ssim * (1.0 - ms_ssim(pred, target, std::min(5, ms_ssim_scales(std::min(H, W))))).mean() +
                cfg.w_dice * dice_loss(im.mask.narrow(1, 0, 1), torch::stack(persons, 0)).mean();
    if (im.mask.size(1) > 1) loss = loss + cfg.w_dice * dice_loss(im.mask.narrow(1, 1, 1), torch::stack(cloths, 0)).mean();
    if (cfg.w_mask_bce > 0) {
      auto bce = [](const torch::Tensor& p, const torch::Tensor& y) {
        return torch::binary_cross_entropy(p.clamp(1e-6, 1.0 - 1e-6), y);
      };
      loss = loss + cfg.w_mask_bce * bce(im.mask.narrow(1, 0, 1), torch::stack(persons, 0));
      if (im.mask.size(1) > 1) loss = loss + cfg.w_mask_bce * bce(im.mask.narrow(1, 1, 1), torch::stack(cloths, 0));
    }
    const double lv = loss.item<double>();
    adam.zero_grad();
    if (std::isfinite(lv)) loss.backward();
    // A finite loss can still give a NaN/inf gradient: both are checked before the step, so
    // neither the weights nor a later checkpoint take a non-finite value.
    if (!std::isfinite(lv) || !gradients_finite(adam))
      throw_error("capture-appearance",
                  "the loss or its gradient is not finite (loss " + std::to_string(lv) + ") at iteration " +
                      std::to_string(it + 1) + " of " + std::to_string(cfg.iterations) +
                      ": a diverging learning rate or loss weight (the config), or NaN/inf in the capture; " +
                      (checkpoint_at >= 0 ? "the checkpoint " + ckpt + " keeps iteration " + std::to_string(checkpoint_at) +
                                                " (--resume continues from it)"
                                          : std::string("nothing is written")));
    adam.step();
    if (o.preview && o.preview_every > 0 && ((it + 1) % o.preview_every == 0 || it == start)) {
      torch::NoGradGuard ng;
      CapturePreview p;
      p.iteration = it + 1;
      p.iterations = cfg.iterations;
      p.loss = lv;
      const torch::Tensor r0 = pred.detach().narrow(0, 0, 1).clamp(0, 1), t0 = target.narrow(0, 0, 1);
      p.ssim = ssim(r0, t0).item<double>();
      p.heldout_ssim = last_heldout_ssim;
      p.render = to_image(r0);
      p.target = to_image(t0);
      o.preview->publish(std::move(p));
    }
    for (auto& tc : caps) {
      mark_seen(tc.appearance.point_descriptors, tc.seen_points);
      mark_seen(tc.appearance.body_descriptors, tc.seen_body);
    }
    loss_avg = it == start ? lv : 0.95 * loss_avg + 0.05 * lv;
    loss_curve.push_back(lv);
    if (ctx) ctx->report(it + 1, cfg.iterations, loss_avg, "capture");
    if (cfg.eval_every > 0 && (it + 1) % cfg.eval_every == 0) evaluate(it + 1, loss_avg);
    if (cfg.checkpoint_every > 0 && (it + 1) % cfg.checkpoint_every == 0 && it + 1 < cfg.iterations) {
      save_checkpoint(ckpt, it + 1, elapsed(), caps, renderer, adam, log);
      checkpoint_at = it + 1;
    }
  }
  if (log.empty() || log.back().value("iteration", -1) != it) evaluate(it, loss_avg);
  renderer->eval();

  CaptureTrainResult res;
  nlohmann::json training = {{"command", o.command},
                             {"seed", o.seed},
                             {"iterations", it},
                             {"seconds", elapsed()},
                             {"body", o.body_mode},
                             {"baseline", o.baseline},
                             {"init", init.empty() ? "" : std::filesystem::path(init).filename().string()},
                             {"config", cfg.json},
                             {"log", log}};
  for (auto& tc : caps) {
    tc.appearance.training = training;
    tc.appearance.point_descriptors = tc.appearance.point_descriptors.defined()
                                          ? tc.appearance.point_descriptors.detach().clone()
                                          : torch::Tensor();
    tc.appearance.body_descriptors = tc.appearance.body_descriptors.detach().clone();
    // Points and body vertices no training frame showed (the back of a one-photo capture) keep
    // their random start: they take the mean descriptor of their nearest seen neighbours.
    const NeuralScene& rest = tc.prepared.scenes[tc.train[0]];
    int filled_points = 0, filled_body = 0;
    if (tc.appearance.point_descriptors.defined())
      filled_points = fill_unseen_descriptors(tc.appearance.point_descriptors, rest.points, tc.seen_points, cfg.fill_neighbours);
    filled_body = fill_unseen_descriptors(tc.appearance.body_descriptors, rest.body_vertices, tc.seen_body, cfg.fill_neighbours);
    tc.appearance.capture["unseen_points"] = filled_points;
    tc.appearance.capture["unseen_body_vertices"] = filled_body;
    if (filled_points + filled_body > 0)
      log_info("capture-appearance: ", filled_points, " outfit points and ", filled_body,
               " body vertices no frame showed take their seen neighbours' descriptors");
  }
  if (o.prior) {
    save_renderer(renderer, rcfg, training, o.out);
  } else {
    save_appearance(caps[0].appearance, o.out);
  }
  if (stopped_early) {
    save_checkpoint(ckpt, it, elapsed(), caps, renderer, adam, log);
  } else {
    std::filesystem::remove(ckpt);
  }
  log_info("capture-appearance: wrote ", o.out, " (", it, " iterations, ", int(elapsed()), " s)");
  res.appearance = caps.back().appearance;
  res.log = log;
  res.prepared = std::move(caps.back().prepared);
  res.loss_curve = std::move(loss_curve);
  return res;
}

}  // namespace pd
