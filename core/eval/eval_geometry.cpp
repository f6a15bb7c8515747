#include "core/eval/eval_geometry.h"

#include <chrono>
#include <cmath>
#include <map>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/drape/losses.h"
#include "core/fit/body_fit.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/outfit_fit.h"
#include "core/fit/soft_render.h"
#include "core/fit/visibility.h"
#include "core/garment/dataset_io.h"
#include "core/geom/cloud_surface.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/log.h"

namespace pd {

namespace {

BodyParams params_of(const PoseSampleData& s) {
  BodyParams p;
  p.pose = s.pose;
  p.betas = s.betas;
  p.trans = s.trans;
  return p;
}

torch::Tensor as_cloud(const std::vector<float>& v) {
  return torch::tensor(v).view({1, -1, 3});
}

double chamfer_m2(const std::vector<float>& a, const std::vector<float>& b) {
  return chamfer_squared(as_cloud(a), as_cloud(b)).item<double>();
}

// Posed body drape points (1,P,3) and their unit normals (1,P,3), differentiable-free.
std::pair<torch::Tensor, torch::Tensor> body_points_normals(const Body& body, const BodyParams& p) {
  PosedBody posed = body.pose(p);
  const BodyModel& m = body.model();
  auto V = torch::tensor(posed.vertices).view({1, -1, 3});
  auto N = torch::tensor(posed.normals).view({1, -1, 3});
  auto pts = drape_points(m, V);
  auto nrm = drape_points(m, N);
  nrm = nrm / nrm.norm(2, -1, true).clamp_min(1e-8);
  return {pts, nrm};
}

// Body-offset baseline: the points of the body that project into the (dilated) mask, each
// pushed along its normal by a non-negative offset fitted with the 2D Chamfer.
struct OffsetBaseline {
  torch::Tensor selected;  // (S) int64 rows of the body drape points
  torch::Tensor offsets;   // (S) metres
};

OffsetBaseline fit_offset_baseline(const Body& body, const BodyParams& p, const Camera& cam, const Mask& mask,
                                   const DepthMap& depth, int iterations, double smooth) {
  auto [pts, nrm] = body_points_normals(body, p);
  const int64_t P = pts.size(1);
  // Select points inside the mask dilated by 3 px.
  std::vector<int64_t> sel;
  auto pa = pts[0].contiguous();
  for (int64_t i = 0; i < P; ++i) {
    const float* x = pa.data_ptr<float>() + 3 * i;
    auto uv = cam.project({x[0], x[1], x[2]});
    int u = int(std::lround(uv[0])), v = int(std::lround(uv[1]));
    bool in = false;
    for (int dy = -3; dy <= 3 && !in; ++dy)
      for (int dx = -3; dx <= 3 && !in; ++dx) {
        int xx = u + dx, yy = v + dy;
        in = xx >= 0 && yy >= 0 && xx < mask.width && yy < mask.height && mask.at(xx, yy);
      }
    if (in) sel.push_back(i);
  }
  OffsetBaseline b;
  if (sel.empty()) sel.push_back(0);
  b.selected = torch::tensor(sel, torch::kLong);
  auto base = pts[0].index_select(0, b.selected);
  auto n = nrm[0].index_select(0, b.selected);
  // k-NN graph on the selected points for the smoothness term (k = 6).
  auto d = torch::cdist(base, base);
  auto knn = std::get<1>(d.topk(7, 1, /*largest=*/false)).slice(1, 1);  // (S,6)
  auto a = torch::full({base.size(0)}, -4.0f).set_requires_grad(true);  // softplus(-4) ~ 1.8 cm
  torch::optim::Adam adam({a}, torch::optim::AdamOptions(0.05));
  MaskChamfer ch(mask);
  auto R = torch::tensor(std::vector<float>(cam.R.begin(), cam.R.end())).view({3, 3});
  auto t = torch::tensor({float(cam.t[0]), float(cam.t[1]), float(cam.t[2])});
  for (int it = 0; it < iterations; ++it) {
    adam.zero_grad();
    auto o = torch::nn::functional::softplus(a);
    auto X = base + o.unsqueeze(1) * n;
    auto Xc = torch::matmul(X, R.t()) + t;
    auto z = Xc.select(1, 2).clamp_min(1e-4);
    auto uv = torch::stack({Xc.select(1, 0) / z * float(cam.fx) + float(cam.cx),
                            Xc.select(1, 1) / z * float(cam.fy) + float(cam.cy)}, 1);
    std::vector<uint8_t> vis(X.size(0), 1);
    {
      auto zd = z.detach().contiguous();
      auto uvd = uv.detach().contiguous();
      const float* zp = zd.data_ptr<float>();
      const float* up = uvd.data_ptr<float>();
      for (int64_t i = 0; i < X.size(0); ++i) {
        int x = int(std::lround(up[2 * i])), y = int(std::lround(up[2 * i + 1]));
        if (x < 0 || y < 0 || x >= depth.width || y >= depth.height) continue;
        float dd = depth.at(x, y);
        if (std::isfinite(dd) && zp[i] > dd + 2.5e-3) vis[i] = 0;
      }
    }
    auto l = ch(uv, vis) + smooth * (o.unsqueeze(1) - o.index_select(0, knn.reshape(-1)).view({-1, 6})).pow(2).mean();
    l.backward();
    adam.step();
  }
  b.offsets = torch::nn::functional::softplus(a.detach());
  return b;
}

std::vector<float> apply_offset_baseline(const Body& body, const BodyParams& p, const OffsetBaseline& b) {
  auto [pts, nrm] = body_points_normals(body, p);
  auto X = pts[0].index_select(0, b.selected) + b.offsets.unsqueeze(1) * nrm[0].index_select(0, b.selected);
  X = X.contiguous();
  return std::vector<float>(X.data_ptr<float>(), X.data_ptr<float>() + X.numel());
}

}  // namespace

nlohmann::json eval_geometry(const EvalGeometryOptions& o, JobContext* ctx) {
  auto t0 = std::chrono::steady_clock::now();
  torch::NoGradGuard outer_ng;
  DatasetInfo info = read_dataset_info(o.data);
  if (info.outfit_ids.empty()) throw_error(o.data, "no outfits in the dataset");
  size_t n_outfits = o.max_outfits > 0 ? std::min<size_t>(o.max_outfits, info.outfit_ids.size()) : info.outfit_ids.size();
  Body body(default_body_path());
  OutfitModel model = load_outfit_model(o.model, default_body_path());
  OutfitFitOptions oopt = load_outfit_fit_options(o.outfit_config);
  oopt.start_candidates = model.codes;
  BodyFitOptions bopt = load_body_fit_options();
  std::vector<unsigned> body_faces = body.faces();

  struct Acc {
    double ours = 0, base = 0;
    double ours_sharp = 0;                          // the prediction projected onto its local planes
    double thick_ours = 0, thick_sharp = 0, thick_true = 0;  // cloud thickness (cloud_surface.h), m
    double iou = 0, true_iou = 0;  // per outfit: the fit's mask IoU, and the true garment's (the metric's ceiling)
    int samples = 0, outfits = 0;
  };
  double sharpen_seconds = 0;
  std::map<std::string, Acc> per_class;
  Acc all;
  nlohmann::json outfits = nlohmann::json::array();
  for (size_t k = 0; k < n_outfits; ++k) {
    if (ctx) {
      ctx->report(long(k), long(n_outfits), all.samples ? all.ours / all.samples : 0.0, info.outfit_ids[k]);
      ctx->check_cancelled();
    }
    OutfitData od = read_outfit(o.data, info.outfit_ids[k], /*with_points=*/true, /*with_vertices=*/true);
    if (od.samples.size() < 2) continue;
    const PoseSampleData& s0 = od.samples[0];
    BodyParams p0 = params_of(s0);
    // Scene camera: front view framing the body of the fitting image at 1.2x.
    PosedBody posed0 = body.pose(p0);
    float y0 = 1e9f, y1 = -1e9f, xm = 0, zm = 0;
    for (size_t i = 0; i < posed0.vertices.size(); i += 3) {
      y0 = std::min(y0, posed0.vertices[i + 1]);
      y1 = std::max(y1, posed0.vertices[i + 1]);
      xm += posed0.vertices[i];
      zm += posed0.vertices[i + 2];
    }
    xm /= posed0.vertices.size() / 3;
    zm /= posed0.vertices.size() / 3;
    const int S = o.image_size;
    double depth_m = bopt.focal * (y1 - y0) * 1.2 / S;
    Camera cam = Camera::front_view(S, S, bopt.focal, depth_m);
    cam.t = {-xm, 0.5 * (y0 + y1), depth_m + zm};
    // Render: body (id 0) and garment (id 1); the cloth mask is where the garment is in front.
    std::vector<unsigned> gfaces(od.rest.faces.begin(), od.rest.faces.end());
    SoftMesh bm, gm;
    bm.vertices = &posed0.vertices;
    bm.faces = &body_faces;
    gm.vertices = &s0.vertices;
    gm.faces = &gfaces;
    SoftFrame fr = soft_render(cam, {bm, gm}, {});
    Mask mask;
    mask.width = mask.height = S;
    mask.data.resize(size_t(S) * S);
    for (size_t i = 0; i < mask.data.size(); ++i) mask.data[i] = fr.id[i] == 1;
    if (mask.count() < 20) {
      log_warning("eval-geometry: outfit ", od.id, " is hardly visible; skipped");
      continue;
    }
    // Body: fitted from the projected keypoints (or the truth).
    BodyParams pf = p0;
    Camera camf = cam;
    if (o.fit_body) {
      auto proj = project_body_keypoints(body, p0, cam);
      PersonKeypoints kp;
      for (int q = 0; q < kBody25Count; ++q)
        if (std::isfinite(proj[q][0])) kp.points[q] = {float(proj[q][0]), float(proj[q][1]), 1.0f};
      torch::AutoGradMode g(true);
      BodyFitResult bf = fit_body(body, kp, S, S, bopt);
      pf = bf.params;
      camf = bf.camera;
    }
    const int So = oopt.image_size;
    Camera cam_o = camf.transformed(double(So) / S, 0, 0, So, So);
    Mask mask_o = resize_mask(mask, So, So);
    PosedBody posedf = body.pose(pf);
    DepthMap depth = rasterize_depth(posedf.vertices, body_faces, cam_o);
    // The IoU's own ceiling: the true garment's points on the true body, seen by the true camera,
    // splatted and scored as the fit's are.
    const Camera cam_true = cam.transformed(double(So) / S, 0, 0, So, So);
    const DepthMap depth_true = rasterize_depth(posed0.vertices, body_faces, cam_true);
    const double true_iou =
        mask_iou(splat_points_mask(s0.points, visible_points(s0.points, depth_true, cam_true, oopt.visibility_tolerance),
                                   cam_true, oopt.splat_radius_px * So / 256.0),
                 mask_o);
    OutfitFitResult of;
    OffsetBaseline base;
    {
      torch::AutoGradMode g(true);
      of = fit_outfit_code(make_drape_function(model, body, pf), model.code_dim, cam_o, mask_o, depth, oopt);
      base = fit_offset_baseline(body, pf, cam_o, mask_o, depth, o.baseline_iterations, o.baseline_smoothness);
    }
    // Unseen poses: the true bodies of the other samples.
    size_t last = o.max_poses > 0 ? std::min(od.samples.size(), size_t(o.max_poses) + 1) : od.samples.size();
    double ours = 0, bl = 0, sharp = 0, th_ours = 0, th_sharp = 0, th_true = 0;
    int n = 0;
    for (size_t j = 1; j < last; ++j) {
      BodyParams pj = params_of(od.samples[j]);
      const std::vector<float> pred = drape_outfit(model, body, pj, of.code);
      ours += chamfer_m2(pred, od.samples[j].points);
      bl += chamfer_m2(apply_offset_baseline(body, pj, base), od.samples[j].points);
      const auto ts = std::chrono::steady_clock::now();
      const std::vector<float> sharpened = project_to_local_surfaces(pred, o.sharpen_neighbours, o.sharpen_strength);
      sharpen_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - ts).count();
      sharp += chamfer_m2(sharpened, od.samples[j].points);
      th_ours += cloud_thickness(pred, o.thickness_neighbours);
      th_sharp += cloud_thickness(sharpened, o.thickness_neighbours);
      th_true += cloud_thickness(od.samples[j].points, o.thickness_neighbours);
      ++n;
    }
    if (n == 0) continue;
    Acc& c = per_class[od.garment_class];
    for (Acc* a : {&c, &all}) {
      a->ours += ours;
      a->base += bl;
      a->ours_sharp += sharp;
      a->thick_ours += th_ours;
      a->thick_sharp += th_sharp;
      a->thick_true += th_true;
      a->iou += of.mask_iou;
      a->true_iou += true_iou;
      a->samples += n;
      a->outfits += 1;
    }
    outfits.push_back({{"id", od.id}, {"class", od.garment_class}, {"chamfer_m2", ours / n},
                       {"baseline_chamfer_m2", bl / n}, {"mask_iou", of.mask_iou}, {"true_points_mask_iou", true_iou},
                       {"outside_mask", of.outside_mask}, {"thickness_m", th_ours / n},
                       {"true_thickness_m", th_true / n}, {"poses", n}});
    log_info("eval-geometry: ", od.id, " (", od.garment_class, ") chamfer ", ours / n, " m^2, baseline ", bl / n,
             " m^2, IoU ", of.mask_iou, " (the true garment's ", true_iou, ")");
  }
  if (all.samples == 0) throw_error(o.data, "no outfit with at least two samples to evaluate");
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [name, c] : per_class)
    classes[name] = {{"chamfer_m2", c.ours / c.samples}, {"baseline_chamfer_m2", c.base / c.samples},
                     {"sharpened_chamfer_m2", c.ours_sharp / c.samples}, {"thickness_m", c.thick_ours / c.samples},
                     {"sharpened_thickness_m", c.thick_sharp / c.samples}, {"true_thickness_m", c.thick_true / c.samples},
                     {"mask_iou", c.iou / c.outfits}, {"true_points_mask_iou", c.true_iou / c.outfits},
                     {"outfits", c.outfits}, {"samples", c.samples}};
  double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {{"chamfer_m2", all.ours / all.samples},
          {"baseline_chamfer_m2", all.base / all.samples},
          {"sharpened_chamfer_m2", all.ours_sharp / all.samples},
          {"thickness_m", all.thick_ours / all.samples},
          {"sharpened_thickness_m", all.thick_sharp / all.samples},
          {"true_thickness_m", all.thick_true / all.samples},
          {"mask_iou", all.iou / all.outfits},
          {"true_points_mask_iou", all.true_iou / all.outfits},
          {"mask_iou_note", "the fit's visible points splatted vs the cloth mask, mean over outfits; true_points_mask_iou: "
                            "the true garment on the true body scored the same way (the metric's ceiling)"},
          {"thickness", cat("median over points of the RMS distance of each point's ", o.thickness_neighbours,
                            " nearest points to their best-fit plane, mean over samples; sharpened: the prediction "
                            "moved by sharpen_strength of its distance to the quadric surface of its ", o.sharpen_neighbours,
                            " nearest points (project_to_local_surfaces)")},
          {"sharpen_strength", o.sharpen_strength},
          {"sharpen_ms", 1000.0 * sharpen_seconds / all.samples},
          {"per_class", classes},
          {"outfits", all.outfits},
          {"samples", all.samples},
          {"model", model.source},
          {"fit_body", o.fit_body},
          {"convention", "squared Chamfer, m^2: mean_i min_j |a-b|^2 + mean_j min_i |a-b|^2 (directions summed), mean over samples"},
          {"seconds", secs},
          {"per_outfit", outfits}};
}

}  // namespace pd
