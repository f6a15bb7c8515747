// Capture folder loading (see capture.h and docs/FORMATS.md "Capture folder").
#include "core/appearance/capture.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {
namespace fs = std::filesystem;

namespace {

constexpr const char* kCaptureKind = "pointdrape-capture";

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

// A frame name is a relative path inside the folder ("train/0000"): no absolute path, no "..".
void check_frame_name(const std::string& name, const std::string& where) {
  const fs::path p(name);
  bool ok = !name.empty() && p.is_relative();
  for (const auto& part : p) ok = ok && part != "..";
  if (!ok) throw_error(where, "expected a relative frame name inside the capture folder, got '" + name + "'");
}

// Indices of `n` items, at most `m` of them evenly spaced (first one kept); m <= 0: all.
std::vector<size_t> evenly_spaced(size_t n, int m) {
  std::vector<size_t> idx;
  if (m <= 0 || size_t(m) >= n) {
    for (size_t i = 0; i < n; ++i) idx.push_back(i);
    return idx;
  }
  for (int i = 0; i < m; ++i) idx.push_back(size_t(i) * n / size_t(m));
  return idx;
}

template <size_t N>
std::array<float, N> float_array(const nlohmann::json& j, const char* key, const std::string& where) {
  const std::string field = where + ": key '" + key + "'";
  if (!j.contains(key) || !j.at(key).is_array() || j.at(key).size() != N)
    throw_error(field, "expected an array of " + std::to_string(N) + " numbers");
  std::array<float, N> a{};
  for (size_t i = 0; i < N; ++i) {
    const nlohmann::json& v = j.at(key)[i];
    if (!v.is_number()) throw_error(field, "expected numbers, got " + v.dump());
    a[i] = v.get<float>();
    if (!std::isfinite(a[i])) throw_error(field, "expected finite numbers");
  }
  return a;
}

Mask load_frame_mask(const std::string& path, int width, int height, bool must_cover) {
  if (!fs::exists(path))
    throw_error(path, "missing (every frame of a capture needs its cloth and person masks)");
  MaskOptions mo;
  mo.format = MaskFormat::Binary;
  mo.allow_empty = true;
  Mask m = load_cloth_mask(path, mo, width, height);
  if (must_cover && m.count() == 0) throw_error(path, "the person mask covers nothing");
  return m;
}

}  // namespace

std::vector<const CaptureFrame*> Capture::split(const std::string& name) const {
  std::vector<const CaptureFrame*> out;
  for (const CaptureFrame& f : frames)
    if (f.split == name) out.push_back(&f);
  return out;
}

Capture load_capture(const std::string& dir, const CaptureLoadOptions& options) {
  const std::string info_path = (fs::path(dir) / "capture.json").string();
  if (!fs::is_directory(dir)) throw_error(dir, "not a folder (expected a capture folder with capture.json)");
  if (!fs::exists(info_path))
    throw_error(info_path, "missing: not a capture folder (docs/FORMATS.md \"Capture folder\")");
  Capture cap;
  cap.dir = dir;
  cap.info = parse_json(read_file(info_path), info_path);
  const nlohmann::json& info = cap.info;
  check_config_version(info, info_path);
  if (info.value("kind", std::string()) != kCaptureKind)
    throw_error(info_path + ": key 'kind'", std::string("expected \"") + kCaptureKind + "\"");
  int W = 0, H = 0;
  read_opt(info, "width", W, info_path);
  read_opt(info, "height", H, info_path);
  if (W <= 0 || H <= 0) throw_error(info_path + ": keys 'width', 'height'", "expected positive frame sizes");
  if (!info.contains("frames") || !info.at("frames").is_array() || info.at("frames").empty())
    throw_error(info_path + ": key 'frames'", "expected a non-empty array of {\"name\", \"split\"}");

  // The frames to load: split filter, then at most max_frames per split (evenly spaced).
  struct Listed {
    std::string name, split;
  };
  std::vector<Listed> listed;
  std::map<std::string, std::vector<size_t>> by_split;  // split -> indices into listed
  std::map<std::string, bool> all_names;
  for (size_t i = 0; i < info.at("frames").size(); ++i) {
    const nlohmann::json& f = info.at("frames")[i];
    const std::string where = info_path + ": frames[" + std::to_string(i) + "]";
    if (!f.is_object() || !f.contains("name") || !f.at("name").is_string() || !f.contains("split") ||
        !f.at("split").is_string())
      throw_error(where, "expected {\"name\": string, \"split\": string}");
    Listed l{f.at("name").get<std::string>(), f.at("split").get<std::string>()};
    check_frame_name(l.name, where);
    if (all_names.count(l.name)) throw_error(where, "frame '" + l.name + "' is listed twice");
    all_names[l.name] = true;
    if (!options.splits.empty() &&
        std::find(options.splits.begin(), options.splits.end(), l.split) == options.splits.end())
      continue;
    by_split[l.split].push_back(listed.size());
    listed.push_back(l);
  }
  std::vector<bool> keep(listed.size(), false);
  for (const auto& [split, idx] : by_split)
    for (size_t k : evenly_spaced(idx.size(), options.max_frames)) keep[idx[k]] = true;

  // Resizing: u' = s u + (s - 1) / 2 maps pixel centres the way area / bilinear resampling does.
  const bool resize = options.width > 0 && options.width != W;
  const int W2 = resize ? options.width : W;
  const int H2 = resize ? std::max(1, int(std::lround(double(H) * W2 / W))) : H;
  const double sx = double(W2) / W, sy = double(H2) / H;
  const double dx = 0.5 * (sx - 1), dy = 0.5 * (sy - 1);
  cap.width = W2;
  cap.height = H2;

  for (size_t i = 0; i < listed.size(); ++i) {
    if (!keep[i]) continue;
    CaptureFrame fr;
    fr.name = listed[i].name;
    fr.split = listed[i].split;
    const std::string base = (fs::path(dir) / fr.name).string();
    const std::string rgb_path = base + ".png";
    if (!fs::exists(rgb_path)) throw_error(rgb_path, "missing (listed in " + info_path + ")");
    fr.rgb = load_image(rgb_path);
    if (fr.rgb.width != W || fr.rgb.height != H)
      throw_error(rgb_path, "frame size " + size_text(fr.rgb.width, fr.rgb.height) + " differs from the " +
                                size_text(W, H) + " of capture.json (every frame must have the same size)");
    fr.cloth = load_frame_mask(base + "_cloth.png", W, H, false);
    fr.person = load_frame_mask(base + "_person.png", W, H, true);
    const std::string kp_path = base + "_keypoints.json";
    if (fs::exists(kp_path)) {
      fr.keypoints = read_openpose(kp_path);
      fr.has_keypoints = true;
    }
    if (resize) {
      fr.rgb = resize_image(fr.rgb, W2, H2);
      fr.cloth = resize_mask(fr.cloth, W2, H2, /*area=*/true);
      fr.person = resize_mask(fr.person, W2, H2, /*area=*/true);
      if (fr.person.count() == 0)
        throw_error(base + "_person.png", "the person mask covers nothing at the loading size " + size_text(W2, H2));
      for (Keypoint& k : fr.keypoints.points) {
        k.x = float(sx * k.x + dx);
        k.y = float(sy * k.y + dy);
      }
    }
    cap.frames.push_back(std::move(fr));
  }

  // Truth: the body and camera of every frame (synthetic captures).
  const std::string truth_path = (fs::path(dir) / options.bodies_file).string();
  if (options.truth && fs::exists(truth_path)) {
    const nlohmann::json truth = parse_json(read_file(truth_path), truth_path);
    check_config_version(truth, truth_path);
    const std::array<float, 10> betas = float_array<10>(truth, "betas", truth_path);
    cap.betas.assign(betas.begin(), betas.end());
    if (!truth.contains("frames") || !truth.at("frames").is_object())
      throw_error(truth_path + ": key 'frames'", "expected an object {\"<frame name>\": {pose, trans, camera}}");
    const nlohmann::json& tf = truth.at("frames");
    for (const auto& item : tf.items())
      if (!all_names.count(item.key()))
        throw_error(truth_path + ": frames." + item.key(), "names a frame that capture.json does not list");
    for (CaptureFrame& fr : cap.frames) {
      const std::string where = truth_path + ": frames." + fr.name;
      if (!tf.contains(fr.name)) throw_error(where, "missing (" + options.bodies_file + " must cover every frame)");
      const nlohmann::json& e = tf.at(fr.name);
      if (!e.is_object()) throw_error(where, "expected {pose, trans, camera}");
      fr.body.pose = float_array<72>(e, "pose", where);
      fr.body.trans = float_array<3>(e, "trans", where);
      fr.body.betas = betas;
      if (!e.contains("camera")) throw_error(where + ": key 'camera'", "missing");
      Camera cam = camera_from_json(e.at("camera"), where + ": key 'camera'");
      if (cam.width != W || cam.height != H)
        throw_error(where + ": key 'camera'", "camera size " + size_text(cam.width, cam.height) + " differs from the " +
                                           size_text(W, H) + " frames");
      if (resize) {
        // One scale per axis: transformed() scales x; y gets its own (H2/H may differ from W2/W).
        Camera c = cam.transformed(sx, dx, dy, W2, H2);
        c.fy = cam.fy * sy;
        c.cy = sy * cam.cy + dy;
        cam = c;
      }
      fr.camera = cam;
      fr.has_truth = true;
    }
  }
  return cap;
}

}  // namespace pd
