// The single-image fitting pipeline (see fit_pipeline.h).
#include "core/fit/fit_pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>

#include "core/body/body_model.h"
#include "core/fit/fit_overlay.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/visibility.h"
#include "core/util/error.h"
#include "core/util/log.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

std::string absolute(const std::string& p) { return p.empty() ? p : fs::absolute(p).lexically_normal().string(); }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<unsigned> faces_of(const Body& body) { return body.faces(); }

}  // namespace

void check_keypoints_in_image(const PersonKeypoints& kp, const std::string& where, int width, int height) {
  int inside = 0, detected = 0;
  for (const auto& p : kp.points) {
    if (!(p.confidence > 0.1f)) continue;
    ++detected;
    if (!std::isfinite(p.x) || !std::isfinite(p.y))
      throw_error(where, "a detected keypoint has a non-finite position");
    if (p.x >= -0.5f && p.y >= -0.5f && p.x <= width - 0.5f && p.y <= height - 0.5f) ++inside;
  }
  if (inside < kMinKeypointsInImage)
    throw_error(where, std::to_string(inside) + " of " + std::to_string(detected) +
                           " detected keypoints (confidence > 0.1) lie inside the " + std::to_string(width) + "x" +
                           std::to_string(height) + " image, expected at least " +
                           std::to_string(kMinKeypointsInImage) + ": keypoints of another image?");
}

CropTransform scaled_crop(const CropTransform& crop, int size) {
  const double f = double(size) / crop.size;
  CropTransform o = crop;
  o.scale *= f;
  o.dx *= f;
  o.dy *= f;
  o.size = size;
  return o;
}

PersonKeypoints keypoints_in_crop(const PersonKeypoints& keypoints, const CropTransform& crop) {
  PersonKeypoints out = keypoints;
  for (auto& p : out.points) {
    const auto c = crop.to_crop(p.x, p.y);
    p.x = float(c[0]);
    p.y = float(c[1]);
  }
  return out;
}

CropTransform working_crop(const PersonKeypoints* kp, const Mask* mask, int size, double margin) {
  std::array<double, 4> box{1e30, 1e30, -1e30, -1e30};
  auto add = [&](double x0, double y0, double x1, double y1) {
    box[0] = std::min(box[0], x0);
    box[1] = std::min(box[1], y0);
    box[2] = std::max(box[2], x1);
    box[3] = std::max(box[3], y1);
  };
  if (kp && kp->num_detected(0.1f) > 0) {
    auto b = kp->bbox(0.1f);
    // Keypoints stop at the eyes/ears: the top of the head is ~8% of the height above them.
    add(b[0], b[1] - 0.08 * (b[3] - b[1]), b[2], b[3]);
  }
  if (mask && mask->count() > 0) {
    auto b = mask->bbox();
    add(b[0], b[1], b[2], b[3]);
  }
  if (box[2] < box[0]) throw_error("working crop", "no keypoints and no mask pixels to place the person box");
  return person_crop(box, size, margin);
}

FitInputs load_fit_inputs(const FitRequest& req, FitInputs in) {
  if (!in.image_source.given() && req.image.empty()) throw_error("fit", "no image given");
  if (!in.keypoints_source.given() && req.keypoints.empty()) throw_error("fit", "no keypoints given (OpenPose JSON)");
  if (req.fit_outfit && !in.mask_source.given() && req.mask.empty()) throw_error("fit", "no cloth mask given");
  if (!in.image_source.given()) {
    in.image = is_video_file(req.image) ? read_video_frame(req.image, req.frame) : load_image(req.image);
    in.image_source.path = absolute(req.image);
  }
  if (!in.keypoints_source.given()) {
    in.keypoints = read_openpose(req.keypoints, req.person);
    in.keypoints_source.path = absolute(req.keypoints);
  }
  if (!in.mask_source.given() && !req.mask.empty()) {
    in.mask = load_cloth_mask(req.mask, req.mask_options, in.image.width, in.image.height);
    in.mask_source.path = absolute(req.mask);
  }
  if (!in.person_mask_source.given() && !req.person_mask.empty()) {
    MaskOptions po;
    po.format = MaskFormat::Binary;
    in.person_mask = load_cloth_mask(req.person_mask, po, in.image.width, in.image.height);
    in.person_mask_source.path = absolute(req.person_mask);
  }
  return in;
}

FitInputs resize_fit_inputs(const FitInputs& in, int new_width, int new_height) {
  FitInputs out = in;
  const int W = in.image.width, H = in.image.height;
  out.image = resize_image(in.image, new_width, new_height);
  for (auto [from, to] : {std::pair<const Mask*, Mask*>{&in.mask, &out.mask}, {&in.person_mask, &out.person_mask}})
    if (!from->data.empty()) *to = resize_mask(*from, new_width, new_height, /*area=*/true);
  const double fx = double(new_width) / W, fy = double(new_height) / H;
  for (auto& p : out.keypoints.points) {
    p.x = float((p.x + 0.5) * fx - 0.5);
    p.y = float((p.y + 0.5) * fy - 0.5);
  }
  return out;
}

namespace {

// A fit of `in` downscaled so that its longest side is kMaxFitImageSide, its session mapped back
// to the photo's own pixels (crop, camera_original, image size, reprojection error, the edited
// inputs as given).
FitSession run_fit_downscaled(const FitRequest& req, const FitInputs& in, JobContext* ctx,
                              Snapshot<BodyFitState>* body_snap, Snapshot<OutfitFitState>* outfit_snap) {
  const int W = in.image.width, H = in.image.height;
  const double f = double(kMaxFitImageSide) / std::max(W, H);
  const int w = std::max(1, int(std::lround(W * f))), h = std::max(1, int(std::lround(H * f)));
  log_warning(in.image_source.describe(), ": the photo is ", W, "x", H, ", above ", kMaxFitImageSide,
              " px on its longest side: the photo, mask", in.person_mask.data.empty() ? "" : "s",
              " and keypoints are fitted downscaled to ", w, "x", h);
  FitSession s = run_fit(req, resize_fit_inputs(in, w, h), ctx, body_snap, outfit_snap);
  // small px = (x + 0.5) * fx - 0.5, so crop px = scale * small + d = (scale fx) x + d + scale (fx/2 - 1/2)
  // (one scale for both axes: w/W and h/H differ by under half a pixel over the photo).
  const double fx = double(w) / W, fy = double(h) / H;
  CropTransform c = s.crop;
  s.crop.scale = c.scale * fx;
  s.crop.dx = c.dx + c.scale * (0.5 * fx - 0.5);
  s.crop.dy = c.dy + c.scale * (0.5 * fy - 0.5);
  s.image_width = W;
  s.image_height = H;
  s.camera_original = s.camera.transformed(1.0 / s.crop.scale, -s.crop.dx / s.crop.scale, -s.crop.dy / s.crop.scale, W, H);
  s.reproj_px = s.reproj_px_crop / s.crop.scale;
  if (in.mask_source.edited) s.edited_mask = in.mask;
  if (in.keypoints_source.edited) s.edited_keypoints = in.keypoints;
  return s;
}

}  // namespace

FitSession run_fit(const FitRequest& req, JobContext* ctx, Snapshot<BodyFitState>* body_snap,
                   Snapshot<OutfitFitState>* outfit_snap) {
  return run_fit(req, load_fit_inputs(req), ctx, body_snap, outfit_snap);
}

FitSession run_fit(const FitRequest& req, const FitInputs& in, JobContext* ctx, Snapshot<BodyFitState>* body_snap,
                   Snapshot<OutfitFitState>* outfit_snap) {
  auto t0 = std::chrono::steady_clock::now();
  if (in.image.empty()) throw_error("fit", "no image given");
  if (in.image.width < kMinFitImageSide || in.image.height < kMinFitImageSide)
    throw_error(in.image_source.describe(), "image is " + std::to_string(in.image.width) + "x" +
                                                std::to_string(in.image.height) + ", expected at least " +
                                                std::to_string(kMinFitImageSide) + " px on each side to fit a person");
  if (req.fit_outfit && in.mask.data.empty()) throw_error("fit", "no cloth mask given");
  for (const auto& [m, src] : {std::pair<const Mask*, const InputSource*>{&in.mask, &in.mask_source},
                               {&in.person_mask, &in.person_mask_source}})
    if (!m->data.empty() && (m->width != in.image.width || m->height != in.image.height))
      throw_error(src->describe(), "mask is " + std::to_string(m->width) + "x" + std::to_string(m->height) +
                                       ", expected the image's " + std::to_string(in.image.width) + "x" +
                                       std::to_string(in.image.height));
  if (std::max(in.image.width, in.image.height) > kMaxFitImageSide)
    return run_fit_downscaled(req, in, ctx, body_snap, outfit_snap);
  FitSession s;
  s.inputs = req;
  // The request's paths become the inputs' sources (absolute; "" for an edited input).
  s.inputs.image = absolute(in.image_source.path);
  s.inputs.mask = absolute(in.mask_source.path);
  s.inputs.keypoints = absolute(in.keypoints_source.path);
  s.inputs.person_mask = absolute(in.person_mask_source.path);
  s.image_source = in.image_source;
  s.mask_source = in.mask_source;
  s.keypoints_source = in.keypoints_source;
  s.person_mask_source = in.person_mask_source;
  if (in.mask_source.edited) s.edited_mask = in.mask;
  if (in.keypoints_source.edited) s.edited_keypoints = in.keypoints;
  const ImageU8& image = in.image;
  const PersonKeypoints& kp = in.keypoints;
  const Mask& mask = in.mask;
  const Mask& person_mask = in.person_mask;
  s.image_width = image.width;
  s.image_height = image.height;
  check_keypoints_in_image(kp, in.keypoints_source.describe(), image.width, image.height);
  BodyFitOptions bopt = load_body_fit_options(req.body_config);
  const int S = req.crop_size > 0 ? req.crop_size : bopt.crop_size;
  const double margin = req.crop_margin > 0 ? req.crop_margin : bopt.crop_margin;
  s.inputs.crop_size = S;
  s.inputs.crop_margin = margin;
  s.crop = working_crop(&kp, mask.data.empty() ? nullptr : &mask, S, margin);
  s.keypoints_crop = keypoints_in_crop(kp, s.crop);
  ImageU8 crop_image = apply_crop(image, s.crop);
  Mask person_crop_mask;
  if (!person_mask.data.empty()) person_crop_mask = crop_mask(person_mask, s.crop);

  s.body_path = req.body_path.empty() ? default_body_path() : absolute(req.body_path);
  Body body(s.body_path);
  auto tb = std::chrono::steady_clock::now();
  BodyFitResult bf = fit_body(body, s.keypoints_crop, S, S, bopt, ctx, body_snap,
                              person_crop_mask.data.empty() ? nullptr : &person_crop_mask);
  s.seconds_body = seconds_since(tb);
  s.body = bf.params;
  s.camera = bf.camera;
  s.camera_original = s.camera.transformed(1.0 / s.crop.scale, -s.crop.dx / s.crop.scale, -s.crop.dy / s.crop.scale,
                                           image.width, image.height);
  s.reproj_px_crop = bf.reproj_px;
  s.reproj_px = bf.reproj_px / s.crop.scale;
  log_info("body fit: ", bf.reproj_px, " px mean reprojection error in the ", S, " px crop (", s.reproj_px,
           " px in the image), ", s.seconds_body, " s");

  if (req.fit_outfit) {
    OutfitFitOptions oopt = load_outfit_fit_options(req.outfit_config);
    OutfitModel model = load_outfit_model(req.model_path, s.body_path);
    oopt.start_candidates = model.codes;
    s.model_source = model.source;
    const int So = oopt.image_size;
    s.outfit_image_size = So;
    Mask mask_o = crop_mask(mask, scaled_crop(s.crop, So));
    if (mask_o.count() == 0) throw_error(in.mask_source.describe(), "the cloth mask is empty inside the person crop");
    Camera cam_o = s.camera.transformed(double(So) / S, 0, 0, So, So);
    PosedBody posed = body.pose(s.body);
    DepthMap depth = rasterize_depth(posed.vertices, faces_of(body), cam_o);
    auto to = std::chrono::steady_clock::now();
    OutfitFitResult of = fit_outfit_code(make_drape_function(model, body, s.body), model.code_dim, cam_o, mask_o,
                                         depth, oopt, ctx, outfit_snap);
    s.seconds_outfit = seconds_since(to);
    s.code = of.code;
    s.points = of.points;
    s.visible = of.visible;
    s.mask_iou = of.mask_iou;
    s.outside_mask = of.outside_mask;
    log_info("outfit fit: mask IoU ", of.mask_iou, ", outside the mask ", of.outside_mask, ", loss ", of.loss, ", ", of.iterations, " iterations, ",
             s.seconds_outfit, " s");
  }
  // Overlay at the body-fit crop: visibility recomputed at that resolution.
  s.overlay = render_fit_overlay(body, s.body, s.camera, s.points, &crop_image);
  s.seconds = seconds_since(t0);
  return s;
}

}  // namespace pd
