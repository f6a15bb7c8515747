#include "core/fit/fit_session.h"

#include <chrono>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/body/body_model.h"
#include "core/fit/outfit_drape.h"
#include "core/fit/soft_render.h"
#include "core/fit/visibility.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"
#include "core/util/json.h"

namespace fs = std::filesystem;

namespace pd {

namespace {

std::string absolute(const std::string& p) { return p.empty() ? p : fs::absolute(p).lexically_normal().string(); }

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::vector<unsigned> faces_of(const Body& body) { return body.faces(); }

}  // namespace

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

ImageU8 render_fit_overlay(const Body& body, const BodyParams& params, const Camera& camera,
                           const std::vector<float>& points, const std::vector<uint8_t>& visible,
                           const ImageU8* background) {
  PosedBody posed = body.pose(params);
  std::vector<unsigned> faces = faces_of(body);
  SoftMesh mesh;
  mesh.vertices = &posed.vertices;
  mesh.faces = &faces;
  mesh.color = {0.55f, 0.75f, 1.0f};
  mesh.opacity = 0.55f;
  SoftPoints pts;
  pts.points = &points;
  pts.visible = visible;
  pts.radius_px = float(std::max(1.0, 1.2 * camera.width / 256.0));
  pts.depth_test = false;
  std::vector<SoftPoints> plist;
  if (!points.empty()) plist.push_back(pts);
  return soft_render(camera, {mesh}, plist, background, {90, 90, 90}).rgb;
}

FitSession run_fit(const FitRequest& req, JobContext* ctx, Snapshot<BodyFitState>* body_snap,
                   Snapshot<OutfitFitState>* outfit_snap) {
  auto t0 = std::chrono::steady_clock::now();
  FitSession s;
  s.inputs = req;
  s.inputs.image = absolute(req.image);
  s.inputs.mask = absolute(req.mask);
  s.inputs.keypoints = absolute(req.keypoints);
  s.inputs.person_mask = absolute(req.person_mask);
  if (req.image.empty()) throw_error("fit", "no image given");
  if (req.keypoints.empty()) throw_error("fit", "no keypoints given (OpenPose JSON)");
  if (req.fit_outfit && req.mask.empty()) throw_error("fit", "no cloth mask given");
  ImageU8 image = is_video_file(req.image) ? read_video_frame(req.image, req.frame) : load_image(req.image);
  s.image_width = image.width;
  s.image_height = image.height;
  PersonKeypoints kp = read_openpose(req.keypoints, req.person);
  Mask mask;
  if (!req.mask.empty()) mask = load_cloth_mask(req.mask, req.mask_options, image.width, image.height);
  Mask person_mask;
  if (!req.person_mask.empty()) {
    MaskOptions po;
    po.format = MaskFormat::Binary;
    person_mask = load_cloth_mask(req.person_mask, po, image.width, image.height);
  }
  const int S = req.crop_size;
  s.crop = working_crop(&kp, mask.data.empty() ? nullptr : &mask, S, req.crop_margin);
  s.keypoints_crop = kp;
  for (auto& p : s.keypoints_crop.points) {
    auto c = s.crop.to_crop(p.x, p.y);
    p.x = float(c[0]);
    p.y = float(c[1]);
  }
  ImageU8 crop_image = apply_crop(image, s.crop);
  Mask person_crop_mask;
  if (!person_mask.data.empty()) person_crop_mask = crop_mask(person_mask, s.crop);

  s.body_path = req.body_path.empty() ? default_body_path() : absolute(req.body_path);
  Body body(s.body_path);
  BodyFitOptions bopt = load_body_fit_options(req.body_config);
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
    OutfitModel model = load_outfit_model(req.model_path);
    oopt.start_candidates = model.codes;
    s.model_source = model.source;
    const int So = oopt.image_size;
    s.outfit_image_size = So;
    CropTransform crop_o = s.crop;
    crop_o.scale *= double(So) / S;
    crop_o.dx *= double(So) / S;
    crop_o.dy *= double(So) / S;
    crop_o.size = So;
    Mask mask_o = crop_mask(mask, crop_o);
    if (mask_o.count() == 0) throw_error(req.mask, "the cloth mask is empty inside the person crop");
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
    log_info("outfit fit: mask IoU ", of.mask_iou, ", loss ", of.loss, ", ", of.iterations, " iterations, ",
             s.seconds_outfit, " s");
  }
  // Overlay at the body-fit crop: visibility recomputed at that resolution.
  std::vector<uint8_t> vis_crop;
  if (!s.points.empty()) {
    PosedBody posed = body.pose(s.body);
    DepthMap depth = rasterize_depth(posed.vertices, faces_of(body), s.camera);
    vis_crop = visible_points(s.points, depth, s.camera, 2.5e-3);
  }
  s.overlay = render_fit_overlay(body, s.body, s.camera, s.points, vis_crop, &crop_image);
  s.seconds = seconds_since(t0);
  return s;
}

// ---------------------------------------------------------------- PLY

void write_points_ply(const std::string& path, const std::vector<float>& points, const std::vector<uint8_t>& rgb) {
  const size_t n = points.size() / 3;
  bool color = !rgb.empty();
  if (color && rgb.size() != 3 * n) throw_error(path, "PLY colours must be N*3");
  std::string h = "ply\nformat binary_little_endian 1.0\ncomment PointDrape outfit points (metres, body world frame)\n";
  h += "element vertex " + std::to_string(n) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (color) h += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  h += "end_header\n";
  std::string out = h;
  out.reserve(h.size() + n * (12 + (color ? 3 : 0)));
  for (size_t i = 0; i < n; ++i) {
    out.append(reinterpret_cast<const char*>(&points[3 * i]), 12);
    if (color) out.append(reinterpret_cast<const char*>(&rgb[3 * i]), 3);
  }
  write_file_atomic(path, out);
}

std::vector<float> read_points_ply(const std::string& path) {
  std::string data = read_file(path);
  size_t end = data.find("end_header\n");
  if (data.rfind("ply\n", 0) != 0 || end == std::string::npos) throw_error(path, "not a PLY file");
  std::string header = data.substr(0, end);
  if (header.find("format binary_little_endian") == std::string::npos)
    throw_error(path, "only binary little-endian PLY is supported");
  size_t pos = header.find("element vertex ");
  if (pos == std::string::npos) throw_error(path, "PLY without 'element vertex'");
  size_t n = std::stoul(header.substr(pos + 15));
  size_t stride = 12;
  // Count properties after the vertex element: x y z floats first, optional uchar colours.
  if (header.find("property uchar red") != std::string::npos) stride += 3;
  size_t body = end + 11;
  if (data.size() < body + n * stride) throw_error(path, "PLY data truncated");
  std::vector<float> pts(3 * n);
  for (size_t i = 0; i < n; ++i) std::memcpy(&pts[3 * i], data.data() + body + i * stride, 12);
  return pts;
}

// ---------------------------------------------------------------- session I/O

void save_session(const std::string& dir, const FitSession& s) {
  fs::create_directories(dir);
  nlohmann::json j;
  j["format"] = "pointdrape-fit-session";
  j["version"] = 1;
  const auto& in = s.inputs;
  j["inputs"] = {{"image", in.image},
                 {"frame", in.frame},
                 {"mask", in.mask},
                 {"mask_format", mask_format_name(in.mask_options.format)},
                 {"mask_classes", in.mask_options.classes},
                 {"keypoints", in.keypoints},
                 {"person", in.person},
                 {"person_mask", in.person_mask},
                 {"crop_size", in.crop_size},
                 {"crop_margin", in.crop_margin}};
  j["image_size"] = {s.image_width, s.image_height};
  j["crop"] = {{"scale", s.crop.scale}, {"dx", s.crop.dx}, {"dy", s.crop.dy}, {"size", s.crop.size},
               {"convention", "u_crop = scale * u_image + dx"}};
  j["camera"] = camera_to_json(s.camera);
  j["camera_original"] = camera_to_json(s.camera_original);
  j["body"] = {{"model", s.body_path},
               {"pose", s.body.pose},
               {"betas", s.body.betas},
               {"trans", s.body.trans}};
  j["outfit"] = {{"model", s.model_source}, {"code", s.code}, {"points", s.points.empty() ? "" : "outfit.ply"},
                 {"image_size", s.outfit_image_size}};
  j["metrics"] = {{"reproj_px", s.reproj_px},         {"reproj_px_crop", s.reproj_px_crop},
                  {"mask_iou", s.mask_iou},           {"seconds_body", s.seconds_body},
                  {"seconds_outfit", s.seconds_outfit}, {"seconds", s.seconds}};
  if (!s.points.empty()) {
    std::vector<uint8_t> rgb(s.points.size());
    for (size_t i = 0; i < s.points.size() / 3; ++i) {
      bool v = s.visible.empty() || s.visible[i];
      rgb[3 * i] = v ? 255 : 120;
      rgb[3 * i + 1] = v ? 140 : 120;
      rgb[3 * i + 2] = v ? 30 : 160;
    }
    write_points_ply(dir + "/outfit.ply", s.points, rgb);
  }
  write_openpose(dir + "/keypoints.json", {s.keypoints_crop});
  if (!s.overlay.empty()) save_image(dir + "/overlay.png", s.overlay);
  write_file_atomic(dir + "/session.json", j.dump(1) + "\n");
}

FitSession load_session(const std::string& dir) {
  std::string path = dir + "/session.json";
  nlohmann::json j = parse_json(read_file(path), path);
  FitSession s;
  std::string field;
  try {
    field = "format";
    if (j.at("format").get<std::string>() != "pointdrape-fit-session") throw_error(path, "not a fit session");
    field = "inputs";
    const auto& in = j.at("inputs");
    s.inputs.image = in.at("image").get<std::string>();
    s.inputs.frame = in.value("frame", 0);
    s.inputs.mask = in.value("mask", std::string());
    s.inputs.mask_options.format = parse_mask_format(in.value("mask_format", std::string("auto")));
    s.inputs.mask_options.classes = in.value("mask_classes", s.inputs.mask_options.classes);
    s.inputs.keypoints = in.value("keypoints", std::string());
    s.inputs.person = in.value("person", -1);
    s.inputs.person_mask = in.value("person_mask", std::string());
    s.inputs.crop_size = in.value("crop_size", 512);
    s.inputs.crop_margin = in.value("crop_margin", 1.2);
    field = "image_size";
    s.image_width = j.at("image_size").at(0).get<int>();
    s.image_height = j.at("image_size").at(1).get<int>();
    field = "crop";
    s.crop.scale = j.at("crop").at("scale").get<double>();
    s.crop.dx = j.at("crop").at("dx").get<double>();
    s.crop.dy = j.at("crop").at("dy").get<double>();
    s.crop.size = j.at("crop").at("size").get<int>();
    field = "camera";
    s.camera = camera_from_json(j.at("camera"), path + ": camera");
    s.camera_original = camera_from_json(j.at("camera_original"), path + ": camera_original");
    field = "body";
    s.body_path = j.at("body").at("model").get<std::string>();
    s.body.pose = j.at("body").at("pose").get<std::array<float, 72>>();
    s.body.betas = j.at("body").at("betas").get<std::array<float, 10>>();
    s.body.trans = j.at("body").at("trans").get<std::array<float, 3>>();
    field = "outfit";
    s.model_source = j.at("outfit").value("model", std::string());
    s.code = j.at("outfit").value("code", std::vector<float>());
    s.outfit_image_size = j.at("outfit").value("image_size", 256);
    std::string ply = j.at("outfit").value("points", std::string());
    field = "metrics";
    const auto& m = j.at("metrics");
    s.reproj_px = m.value("reproj_px", 0.0);
    s.reproj_px_crop = m.value("reproj_px_crop", 0.0);
    s.mask_iou = m.value("mask_iou", 0.0);
    s.seconds_body = m.value("seconds_body", 0.0);
    s.seconds_outfit = m.value("seconds_outfit", 0.0);
    s.seconds = m.value("seconds", 0.0);
    if (!ply.empty()) s.points = read_points_ply(dir + "/" + ply);
  } catch (const nlohmann::json::exception& e) {
    throw_error(path + ": " + field, std::string("missing or wrong type: ") + e.what());
  }
  if (fs::exists(dir + "/keypoints.json")) s.keypoints_crop = read_openpose(dir + "/keypoints.json", 0);
  return s;
}

std::vector<float> retarget_outfit(const FitSession& s, const BodyParams& params, const std::string& model_path) {
  if (s.code.empty()) throw_error("retarget", "the session has no fitted outfit code");
  Body body(s.body_path.empty() ? default_body_path() : s.body_path);
  std::string mp = model_path;
  if (mp.empty() && s.model_source.rfind("untrained:", 0) == 0) mp = s.model_source.substr(10);
  else if (mp.empty()) mp = s.model_source;
  OutfitModel model = load_outfit_model(mp);
  return drape_outfit(model, body, params, s.code);
}

void write_retarget(const FitSession& s, const BodyParams& params, const std::string& out, const std::string& model_path) {
  std::vector<float> pts = retarget_outfit(s, params, model_path);
  std::string ext = fs::path(out).extension().string();
  if (ext == ".ply") {
    write_points_ply(out, pts);
  } else if (ext == ".png" || ext == ".jpg") {
    Body body(s.body_path.empty() ? default_body_path() : s.body_path);
    PosedBody posed = body.pose(params);
    std::vector<unsigned> faces = faces_of(body);
    SoftMesh mesh;
    mesh.vertices = &posed.vertices;
    mesh.faces = &faces;
    mesh.color = {0.75f, 0.75f, 0.78f};
    SoftPoints sp;
    sp.points = &pts;
    sp.radius_px = float(std::max(1.0, 1.2 * s.camera.width / 256.0));
    save_image(out, soft_render(s.camera, {mesh}, {sp}, nullptr, {40, 40, 48}).rgb);
  } else {
    throw_error(out, "output must end in .png, .jpg or .ply");
  }
}

}  // namespace pd
