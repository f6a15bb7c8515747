#include "core/fit/wardrobe.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <random>

#include <nlohmann/json.hpp>

#include "core/body/body.h"
#include "core/drape/drape.h"
#include "core/drape/outfit_sliders.h"
#include "core/fit/fit_overlay.h"
#include "core/geom/camera.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"
#include "core/util/log.h"

namespace pd {

namespace fs = std::filesystem;

namespace {

std::string utc_now_iso() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

constexpr const char* kItemFile = "outfit.json";
constexpr const char* kThumbnail = "thumbnail.png";
constexpr const char* kAppearance = "appearance.pt";

}  // namespace

void check_wardrobe_name(const std::string& name) {
  if (name.empty() || name.size() > 64)
    throw_error("wardrobe outfit name '" + name + "'", "expected 1-64 characters");
  if (name[0] == '.' || name[0] == ' ')
    throw_error("wardrobe outfit name '" + name + "'", "must not start with '.' or a space");
  for (unsigned char c : name)
    if (!(std::isalnum(c) || c == ' ' || c == '_' || c == '-' || c == '.'))
      throw_error("wardrobe outfit name '" + name + "'", "only letters, digits, spaces, '_', '-' and '.' are allowed");
}

std::string save_wardrobe_item(const std::string& wardrobe, WardrobeItem item, const ImageU8& thumbnail,
                               const std::string& appearance_file) {
  check_wardrobe_name(item.name);
  if (item.code.empty()) throw_error("wardrobe outfit '" + item.name + "'", "the outfit code is empty");
  for (float v : item.code)
    if (!std::isfinite(v)) throw_error("wardrobe outfit '" + item.name + "'", "the outfit code has NaN or infinite values");
  std::error_code ec;
  fs::create_directories(wardrobe, ec);
  if (ec) throw_error(wardrobe, "cannot create the wardrobe folder: " + ec.message());
  const fs::path final_dir = fs::path(wardrobe) / item.name;
  std::random_device rd;
  const fs::path staging = fs::path(wardrobe) / (".staging-" + item.name + "-" + std::to_string(rd()));
  fs::create_directories(staging, ec);
  if (ec) throw_error(staging.string(), "cannot create a staging folder: " + ec.message());
  try {
    if (item.created.empty()) item.created = utc_now_iso();
    item.appearance.clear();
    if (!appearance_file.empty()) {
      fs::copy_file(appearance_file, staging / kAppearance, fs::copy_options::overwrite_existing, ec);
      if (ec) throw_error(appearance_file, "cannot copy the appearance into the wardrobe: " + ec.message());
      item.appearance = kAppearance;
    }
    if (thumbnail.width > 0) save_image((staging / kThumbnail).string(), thumbnail);
    nlohmann::json j;
    j["version"] = 1;
    j["name"] = item.name;
    j["code"] = item.code;
    j["class"] = item.outfit_class;
    j["model_codes"] = item.model_codes;
    j["source"] = item.source;
    j["created"] = item.created;
    if (!item.appearance.empty()) j["appearance"] = item.appearance;
    write_file_atomic((staging / kItemFile).string(), j.dump(1) + "\n");
    // Swap: the old item moves aside, the new one in, then the old one goes.
    fs::path old_dir;
    if (fs::exists(final_dir)) {
      old_dir = fs::path(wardrobe) / (".old-" + item.name + "-" + std::to_string(rd()));
      fs::rename(final_dir, old_dir);
    }
    fs::rename(staging, final_dir, ec);
    if (ec) {
      if (!old_dir.empty()) fs::rename(old_dir, final_dir);
      throw_error(final_dir.string(), "cannot move the outfit into place: " + ec.message());
    }
    if (!old_dir.empty()) fs::remove_all(old_dir, ec);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  return final_dir.string();
}

WardrobeItem load_wardrobe_item(const std::string& item_folder) {
  const std::string file = (fs::path(item_folder) / kItemFile).string();
  const nlohmann::json j = parse_json(read_file(file), file);
  check_config_version(j, file);
  WardrobeItem it;
  try {
    it.name = j.at("name").get<std::string>();
    it.code = j.at("code").get<std::vector<float>>();
  } catch (const nlohmann::json::exception&) {
    throw_error(file, "expected \"name\" (string) and \"code\" (array of numbers)");
  }
  read_opt(j, "class", it.outfit_class, file);
  read_opt(j, "model_codes", it.model_codes, file);
  read_opt(j, "source", it.source, file);
  read_opt(j, "created", it.created, file);
  read_opt(j, "appearance", it.appearance, file);
  if (it.code.empty() || it.code.size() > 64) throw_error(file + ": code", "expected 1-64 numbers");
  for (float v : it.code)
    if (!std::isfinite(v)) throw_error(file + ": code", "contains NaN or infinite values");
  if (!it.appearance.empty()) {
    if (it.appearance.find('/') != std::string::npos || it.appearance.find("..") != std::string::npos)
      throw_error(file + ": appearance", "expected a file name inside the outfit folder");
    if (!fs::is_regular_file(fs::path(item_folder) / it.appearance))
      throw_error(file + ": appearance", "names '" + it.appearance + "', which is missing");
  }
  it.folder = fs::absolute(item_folder).string();
  return it;
}

std::vector<WardrobeItem> list_wardrobe(const std::string& wardrobe) {
  std::vector<WardrobeItem> out;
  std::error_code ec;
  if (!fs::is_directory(wardrobe, ec)) return out;
  for (const auto& e : fs::directory_iterator(wardrobe, ec)) {
    const std::string n = e.path().filename().string();
    if (n.empty() || n[0] == '.' || !e.is_directory()) continue;
    try {
      out.push_back(load_wardrobe_item(e.path().string()));
    } catch (const std::exception& ex) {
      log_warning("wardrobe: skipping ", e.path().string(), ": ", ex.what());
    }
  }
  std::sort(out.begin(), out.end(), [](const WardrobeItem& a, const WardrobeItem& b) { return a.name < b.name; });
  return out;
}

void remove_wardrobe_item(const std::string& wardrobe, const std::string& name) {
  check_wardrobe_name(name);
  const fs::path dir = fs::path(wardrobe) / name;
  if (!fs::is_directory(dir)) throw_error(dir.string(), "no such outfit in the wardrobe");
  std::error_code ec;
  fs::remove_all(dir, ec);
  if (ec) throw_error(dir.string(), "cannot remove: " + ec.message());
}

std::vector<float> blend_outfit_codes(const std::vector<float>& a, const std::vector<float>& b, double t) {
  if (a.size() != b.size() || a.empty())
    throw_error("blend outfits", "the codes have " + std::to_string(a.size()) + " and " + std::to_string(b.size()) +
                                     " numbers (expected the same, non-zero)");
  if (!std::isfinite(t)) throw_error("blend outfits", "the blend weight must be finite");
  std::vector<float> z(a.size());
  for (size_t k = 0; k < a.size(); ++k) z[k] = static_cast<float>((1.0 - t) * a[k] + t * b[k]);
  return project_to_unit_ball(std::move(z));
}

std::vector<float> combine_top_and_bottom(const std::vector<float>& top, const std::vector<float>& bottom,
                                          const std::vector<float>& posed_joints) {
  if (posed_joints.size() < 13 * 3) throw_error("combine outfits", "expected the 24 posed joints");
  if (top.size() % 3 || bottom.size() % 3) throw_error("combine outfits", "point arrays must be N*3");
  // Up axis of the torso: pelvis (joint 0) -> neck (joint 12); the split at spine1 (joint 3).
  const float* p = &posed_joints[0];
  const float* w = &posed_joints[3 * 3];
  const float* n = &posed_joints[12 * 3];
  double up[3] = {n[0] - p[0], n[1] - p[1], n[2] - p[2]};
  const double len = std::sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
  if (!(len > 1e-6)) throw_error("combine outfits", "degenerate torso (pelvis and neck coincide)");
  for (double& v : up) v /= len;
  auto height = [&](const float* q) { return (q[0] - w[0]) * up[0] + (q[1] - w[1]) * up[1] + (q[2] - w[2]) * up[2]; };
  std::vector<float> out;
  out.reserve(top.size() + bottom.size());
  for (size_t i = 0; i < top.size(); i += 3)
    if (height(&top[i]) >= 0) out.insert(out.end(), top.begin() + i, top.begin() + i + 3);
  for (size_t i = 0; i < bottom.size(); i += 3)
    if (height(&bottom[i]) < 0) out.insert(out.end(), bottom.begin() + i, bottom.begin() + i + 3);
  return out;
}

ImageU8 wardrobe_thumbnail(const Body& body, const Draper& draper, const std::vector<float>& code, int size) {
  if (size < 16 || size > 2048) throw_error("wardrobe thumbnail", "size must be 16-2048 pixels");
  const BodyParams rest{};
  const PosedBody posed = body.pose(rest);
  const std::vector<float> pts = draper.drape(code, body.drape_points(posed), {0.f, 0.f, 0.f});
  for (float v : pts)
    if (!std::isfinite(v)) throw_error("wardrobe thumbnail", "the draping network produced NaN or infinite points");
  // Frame the body and the outfit: centre of their bounding box, extent = the larger side.
  float lo[3] = {1e9f, 1e9f, 1e9f}, hi[3] = {-1e9f, -1e9f, -1e9f};
  for (const std::vector<float>* v : {&posed.vertices, &pts})
    for (size_t i = 0; i < v->size(); i += 3)
      for (int k = 0; k < 3; ++k) {
        lo[k] = std::min(lo[k], (*v)[i + k]);
        hi[k] = std::max(hi[k], (*v)[i + k]);
      }
  const std::array<double, 3> centre = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
  const double extent = std::max(hi[0] - lo[0], hi[1] - lo[1]);
  const Camera cam = Camera::orbit_view(size, size, centre, extent, 0.0, 0.0, 0.92);
  const std::vector<uint8_t> visible(pts.size() / 3, 1);
  return render_fit_overlay(body, rest, cam, pts, visible, nullptr);
}

WardrobeItem add_to_wardrobe(const std::string& wardrobe, const std::string& name, const std::vector<float>& code,
                             const Body& body, const Draper& draper, const std::string& source,
                             const std::string& appearance_file) {
  check_wardrobe_name(name);
  if (static_cast<int>(code.size()) != draper.code_dim())
    throw_error("wardrobe outfit '" + name + "'", "the code has " + std::to_string(code.size()) +
                                                      " numbers; the draping model's codes have " +
                                                      std::to_string(draper.code_dim()));
  WardrobeItem it;
  it.name = name;
  it.code = code;
  it.source = source;
  if (draper.num_training_codes() > 0) {
    const std::vector<float> codes = draper.training_codes();
    it.outfit_class = nearest_outfit_class(codes, draper.training_classes(), code);
    it.model_codes = outfit_codes_fingerprint(codes);
  }
  const std::string folder = save_wardrobe_item(wardrobe, it, wardrobe_thumbnail(body, draper, code), appearance_file);
  return load_wardrobe_item(folder);
}

std::string default_wardrobe_path() {
  if (const char* w = std::getenv("POINTDRAPE_WARDROBE"); w && *w) return w;
  if (const char* x = std::getenv("XDG_DATA_HOME"); x && *x) return (fs::path(x) / "pointdrape" / "wardrobe").string();
  if (const char* h = std::getenv("HOME"); h && *h)
    return (fs::path(h) / ".local" / "share" / "pointdrape" / "wardrobe").string();
  return (fs::current_path() / "pointdrape-wardrobe").string();
}

}  // namespace pd
