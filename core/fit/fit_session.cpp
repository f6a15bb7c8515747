// The fit session folder <-> FitSession (see fit_session.h).
#include "core/fit/fit_session.h"

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "core/fit/body_params_check.h"
#include "core/fit/video_fit.h"
#include "core/io/session_io.h"
#include "core/util/error.h"

namespace fs = std::filesystem;

namespace pd {

void save_session(const std::string& dir, const FitSession& s) {
  nlohmann::json j;
  j["format"] = kSessionFormat;
  j["version"] = kSessionVersion;
  SessionFolder f;
  // An input edited in the app is saved into the folder and named by its file there.
  FitRequest in = s.inputs;
  if (s.mask_source.edited) {
    in.mask = kSessionEditedMask;
    in.mask_options.format = MaskFormat::Binary;
    f.edited_mask = s.edited_mask;
  }
  if (s.keypoints_source.edited) {
    in.keypoints = kSessionEditedKeypoints;
    in.person = 0;
    f.edited_keypoints = {s.edited_keypoints};
  }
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
  // Where each input came from: its file, or kEditedInApp (a session without "sources" is older:
  // every input was its file).
  const auto source = [](const InputSource& src, const std::string& path) { return src.given() ? src.describe() : path; };
  j["inputs"]["sources"] = {{"image", source(s.image_source, s.inputs.image)},
                            {"mask", source(s.mask_source, s.inputs.mask)},
                            {"keypoints", source(s.keypoints_source, s.inputs.keypoints)},
                            {"person_mask", source(s.person_mask_source, s.inputs.person_mask)}};
  j["image_size"] = {s.image_width, s.image_height};
  j["crop"] = {{"scale", s.crop.scale}, {"dx", s.crop.dx}, {"dy", s.crop.dy}, {"size", s.crop.size},
               {"convention", "u_crop = scale * u_image + dx"}};
  j["camera"] = camera_to_json(s.camera);
  j["camera_original"] = camera_to_json(s.camera_original);
  j["body"] = {{"model", s.body_path},
               {"pose", s.body.pose},
               {"betas", s.body.betas},
               {"trans", s.body.trans}};
  j["outfit"] = {{"model", s.model_source}, {"code", s.code}, {"points", s.points.empty() ? "" : kSessionPoints},
                 {"image_size", s.outfit_image_size}};
  j["metrics"] = {{"reproj_px", s.reproj_px},         {"reproj_px_crop", s.reproj_px_crop},
                  {"mask_iou", s.mask_iou},           {"outside_mask", s.outside_mask},
                  {"seconds_body", s.seconds_body},
                  {"seconds_outfit", s.seconds_outfit}, {"seconds", s.seconds}};
  f.doc = j;
  f.points = s.points;
  if (!s.points.empty()) {
    std::vector<uint8_t>& rgb = f.point_rgb;
    rgb.resize(s.points.size());
    for (size_t i = 0; i < s.points.size() / 3; ++i) {
      bool v = s.visible.empty() || s.visible[i];
      rgb[3 * i] = v ? 255 : 120;
      rgb[3 * i + 1] = v ? 140 : 120;
      rgb[3 * i + 2] = v ? 30 : 160;
    }
  }
  f.keypoints = s.keypoints_crop;
  f.overlay = s.overlay;
  f.video = s.video;
  write_session_folder(dir, f);
}

FitSession load_session(const std::string& dir) {
  const std::string path = dir + "/session.json";
  SessionFolder f = read_session_folder(dir);
  const nlohmann::json& j = f.doc;
  FitSession s;
  std::string field;
  try {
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
    field = "inputs.sources";
    const nlohmann::json sources = in.value("sources", nlohmann::json::object());
    s.image_source = input_source_from(sources.value("image", s.inputs.image));
    s.mask_source = input_source_from(sources.value("mask", s.inputs.mask));
    s.keypoints_source = input_source_from(sources.value("keypoints", s.inputs.keypoints));
    s.person_mask_source = input_source_from(sources.value("person_mask", s.inputs.person_mask));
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
    field = "metrics";
    const auto& m = j.at("metrics");
    s.reproj_px = m.value("reproj_px", 0.0);
    s.reproj_px_crop = m.value("reproj_px_crop", 0.0);
    s.mask_iou = m.value("mask_iou", 0.0);
    s.outside_mask = m.value("outside_mask", 0.0);
    s.seconds_body = m.value("seconds_body", 0.0);
    s.seconds_outfit = m.value("seconds_outfit", 0.0);
    s.seconds = m.value("seconds", 0.0);
  } catch (const nlohmann::json::exception& e) {
    throw_error(path + ": " + field, std::string("missing or wrong type: ") + e.what());
  }
  // Values the fit could not have written: a crop that maps every keypoint to one pixel (scale 0),
  // non-finite or absurd body parameters, a non-finite code.
  if (!(s.image_width > 0 && s.image_height > 0)) throw_error(path + ": image_size", "expected a positive width and height");
  if (!std::isfinite(s.crop.scale) || !(s.crop.scale > 0) || !std::isfinite(s.crop.dx) || !std::isfinite(s.crop.dy))
    throw_error(path + ": crop", "expected a finite scale > 0 and finite dx, dy, got scale " + std::to_string(s.crop.scale));
  if (s.crop.size <= 0) throw_error(path + ": crop.size", "expected a positive crop size");
  check_body_params(s.body, path + ": body");
  for (size_t i = 0; i < s.code.size(); ++i)
    if (!std::isfinite(s.code[i])) throw_error(path + ": outfit.code[" + std::to_string(i) + "]", "expected a finite number");
  for (float v : f.points)
    if (!std::isfinite(v)) throw_error(dir + "/" + kSessionPoints, "expected finite point coordinates");
  s.points = std::move(f.points);
  if (f.has_keypoints) s.keypoints_crop = f.keypoints;
  // The edited inputs are files of this folder (named relative to it).
  const std::string folder = fs::absolute(dir).lexically_normal().string();
  if (s.mask_source.edited && !s.inputs.mask.empty()) {
    s.inputs.mask = (fs::path(folder) / s.inputs.mask).string();
    if (fs::exists(s.inputs.mask)) s.edited_mask = load_cloth_mask(s.inputs.mask, s.inputs.mask_options);
  }
  if (s.keypoints_source.edited && !s.inputs.keypoints.empty()) {
    s.inputs.keypoints = (fs::path(folder) / s.inputs.keypoints).string();
    if (fs::exists(s.inputs.keypoints)) s.edited_keypoints = read_openpose(s.inputs.keypoints, s.inputs.person);
  }
  // A video's fit: checked whole here, so a malformed video.json is an error on opening.
  if (!f.video.is_null()) {
    (void)video_fit_from_json(f.video, dir + "/" + kSessionVideo);
    s.video = std::move(f.video);
  }
  return s;
}

}  // namespace pd
