#include "core/eval/photo_set.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

#include "core/appearance/session_capture.h"
#include "core/body/body.h"
#include "core/fit/fit_pipeline.h"
#include "core/fit/limb_torso.h"
#include "core/io/image.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/json.h"
#include "core/util/log.h"

namespace pd {

namespace fs = std::filesystem;

namespace {

struct Photo {
  std::string name, image, keypoints, cloth_mask, person_mask, view;
};

std::vector<Photo> read_photo_set(const std::string& dir) {
  const std::string path = (fs::path(dir) / "photo_set.json").string();
  const nlohmann::json j = parse_json(read_file(path), path);
  if (!j.is_object() || j.value("format", std::string()) != "pointdrape-photo-set")
    throw_error(path, "expected a JSON object with \"format\": \"pointdrape-photo-set\" (assets/devset/make_devset.py writes it)");
  if (!j.contains("version") || !j.at("version").is_number_integer() || j.at("version").get<long long>() != 1)
    throw_error(path + ": key 'version'", "expected 1 (the photo-set format this build reads)");
  if (!j.contains("photos") || !j.at("photos").is_array() || j.at("photos").empty())
    throw_error(path + ": key 'photos'", "expected a non-empty array");
  std::vector<Photo> photos;
  std::set<std::string> names;
  for (size_t i = 0; i < j.at("photos").size(); ++i) {
    const nlohmann::json& e = j.at("photos")[i];
    const std::string where = path + ": photos[" + std::to_string(i) + "]";
    auto field = [&](const char* key, bool required) {
      if (!e.contains(key) || e.at(key).is_null()) {
        if (required) throw_error(where, std::string("key '") + key + "' missing");
        return std::string();
      }
      if (!e.at(key).is_string()) throw_error(where + ": key '" + key + "'", "expected a string");
      return e.at(key).get<std::string>();
    };
    Photo p;
    p.name = field("name", true);
    if (!names.insert(p.name).second) throw_error(where + ": key 'name'", "'" + p.name + "' appears twice");
    auto in_dir = [&](const std::string& rel) { return rel.empty() ? rel : (fs::path(dir) / rel).string(); };
    p.image = in_dir(field("image", true));
    p.keypoints = in_dir(field("keypoints", true));
    p.cloth_mask = in_dir(field("cloth_mask", false));
    p.person_mask = in_dir(field("person_mask", false));
    p.view = field("view", false);
    photos.push_back(p);
  }
  return photos;
}

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

}  // namespace

nlohmann::json bench_photo_set(const PhotoSetOptions& o, JobContext* ctx) {
  std::vector<Photo> photos = read_photo_set(o.set_dir);
  if (!o.only.empty()) {
    std::set<std::string> want;
    std::stringstream ss(o.only);
    for (std::string n; std::getline(ss, n, ',');)
      if (!n.empty()) want.insert(n);
    std::vector<Photo> kept;
    for (const Photo& p : photos)
      if (want.erase(p.name)) kept.push_back(p);
    if (!want.empty()) throw_error("--only", "no photo named '" + *want.begin() + "' in the set");
    photos = kept;
  }
  if (!o.overlays.empty()) fs::create_directories(o.overlays);
  nlohmann::json rows = nlohmann::json::array();
  std::vector<double> iou, outside, kp_crop, kp_image, secs, limb_torso, body_person, body_outside;
  std::string worst;
  double worst_iou = 2;
  int failed = 0;
  for (size_t i = 0; i < photos.size(); ++i) {
    const Photo& p = photos[i];
    if (ctx) {
      ctx->report(long(i), long(photos.size()), 0.0, p.name);
      ctx->check_cancelled();
    }
    FitRequest r;
    r.image = p.image;
    r.keypoints = p.keypoints;
    r.mask = p.cloth_mask;
    r.mask_options.format = MaskFormat::Binary;
    if (o.person_masks) r.person_mask = p.person_mask;
    r.fit_outfit = !p.cloth_mask.empty();
    r.body_config = o.body_config;
    r.outfit_config = o.outfit_config;
    nlohmann::json row = {{"name", p.name}, {"view", p.view}, {"has_mask", r.fit_outfit},
                          {"person_mask", !r.person_mask.empty()}};
    try {
      const FitInputs in = load_fit_inputs(r);
      const FitSession s = run_fit(r, in);
      row["keypoint_error_crop_px"] = s.reproj_px_crop;
      row["keypoint_error_image_px"] = s.reproj_px;
      row["crop_px"] = s.camera.width;
      row["seconds"] = s.seconds;
      // Arms through the torso (core/fit/limb_torso.h): the deepest arm point inside its core.
      const Body body(s.body_path);
      row["limb_torso_m"] = limb_torso_penetration_m(body, s.body);
      if (!p.person_mask.empty()) {
        // The fitted body's silhouette against the person mask, in the fit's crop (a diagnostic,
        // also when the fit was not given the mask): how well the body alone covers the person,
        // and the share of its pixels outside the person (a body fitted off the person).
        Mask person = in.person_mask;  // loaded for the fit when it uses it
        if (person.data.empty()) {
          MaskOptions po;
          po.format = MaskFormat::Binary;
          person = load_cloth_mask(p.person_mask, po, s.image_width, s.image_height);
        }
        person = crop_mask(person, s.crop);
        const Mask sil = body_silhouette(body, s.body, s.camera);
        body_person.push_back(mask_iou(sil, person));
        body_outside.push_back(mask_outside_fraction(sil, person));
        row["body_person_iou"] = body_person.back();
        row["body_outside_person"] = body_outside.back();
      }
      limb_torso.push_back(row["limb_torso_m"].get<double>());
      kp_crop.push_back(s.reproj_px_crop);
      kp_image.push_back(s.reproj_px);
      secs.push_back(s.seconds);
      if (r.fit_outfit) {
        row["mask_iou"] = s.mask_iou;
        row["outside_mask"] = s.outside_mask;
        iou.push_back(s.mask_iou);
        outside.push_back(s.outside_mask);
        if (s.mask_iou < worst_iou) {
          worst_iou = s.mask_iou;
          worst = p.name;
        }
      }
      if (!o.overlays.empty() && !s.overlay.data.empty())
        save_image((fs::path(o.overlays) / (p.name + "_overlay.png")).string(), s.overlay);
      log_info("photo-set: ", p.name, ": keypoint error ", s.reproj_px_crop, " px (crop)",
               r.fit_outfit ? cat(", mask IoU ", s.mask_iou, ", outside ", s.outside_mask) : std::string());
    } catch (const JobCancelled&) {
      throw;
    } catch (const std::exception& e) {
      row["error"] = e.what();
      ++failed;
      log_warning("photo-set: ", p.name, ": ", e.what());
    }
    rows.push_back(row);
  }
  nlohmann::json out = {{"bench", "photo-set"}, {"set", o.set_dir}, {"photos", photos.size()}, {"failed", failed},
                        {"person_masks", o.person_masks}, {"per_photo", rows}};
  out["mean_mask_iou"] = mean_of(iou);
  out["min_mask_iou"] = iou.empty() ? 0.0 : *std::min_element(iou.begin(), iou.end());
  out["worst_photo"] = worst;
  out["mean_outside_mask"] = mean_of(outside);
  out["mean_body_person_iou"] = mean_of(body_person);  // photos with a person mask
  out["mean_body_outside_person"] = mean_of(body_outside);
  out["mean_keypoint_error_crop_px"] = mean_of(kp_crop);
  out["max_keypoint_error_crop_px"] = kp_crop.empty() ? 0.0 : *std::max_element(kp_crop.begin(), kp_crop.end());
  out["mean_keypoint_error_image_px"] = mean_of(kp_image);
  out["max_limb_torso_m"] = limb_torso.empty() ? 0.0 : *std::max_element(limb_torso.begin(), limb_torso.end());
  out["photos_with_masks"] = iou.size();
  out["mean_seconds"] = mean_of(secs);
  out["targets"] = "issue 20: mean mask IoU >= 0.85, none below 0.75; keypoint error <= 8 px on a 512 crop";
  return out;
}

}  // namespace pd
