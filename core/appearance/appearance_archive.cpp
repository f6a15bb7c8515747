// The archive layer of appearance files and renderer priors (see appearance_archive.h and
// docs/FORMATS.md "Appearance file"), independent of the renderer's implementation.
#include "core/appearance/appearance_archive.h"

#include <algorithm>
#include "core/drape/model_file.h"
#include "core/io/torch_archive.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {
namespace {

// float32, contiguous, detached, finite (a NaN from training is never saved).
torch::Tensor stored_float(const torch::Tensor& t, const std::string& name) {
  torch::Tensor c = t.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  if (!torch::isfinite(c).all().item<bool>())
    throw_error("appearance: " + name, "contains NaN or infinite values; not saved");
  return c;
}

torch::Tensor vector_tensor(const std::vector<float>& v) {
  return torch::tensor(v.empty() ? std::vector<float>{} : v, torch::kFloat32).reshape({int64_t(v.size())});
}

std::vector<float> tensor_vector(const torch::Tensor& t) {
  torch::Tensor c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

nlohmann::json raster_json(const PointRasterSettings& s) {
  return {{"radius_px", s.radius_px},
          {"max_per_pixel", s.max_per_pixel},
          {"opacity", s.opacity},
          {"occlusion_eps", s.occlusion_eps}};
}

PointRasterSettings raster_from_json(const nlohmann::json& j, const std::string& where) {
  PointRasterSettings s;
  if (!j.is_object()) throw_error(where, "expected an object");
  read_opt(j, "radius_px", s.radius_px, where);
  read_opt(j, "max_per_pixel", s.max_per_pixel, where);
  read_opt(j, "opacity", s.opacity, where);
  read_opt(j, "occlusion_eps", s.occlusion_eps, where);
  if (!(s.radius_px > 0) || s.max_per_pixel < 1 || !(s.opacity > 0 && s.opacity <= 1) || !(s.occlusion_eps >= 0))
    throw_error(where, "expected radius_px > 0, max_per_pixel >= 1, opacity in (0,1], occlusion_eps >= 0");
  return s;
}

// Meta of either kind: checked kind (one of `kinds`) and version.
nlohmann::json read_meta(torch::serialize::InputArchive& ar, const std::string& path,
                         const std::vector<std::string>& kinds, const std::string& what) {
  torch::Tensor mt;
  nlohmann::json meta;
  try {
    if (!ar.try_read("meta", mt)) throw_error(path, "not a PointDrape " + what + " (no meta tensor)");
    meta = nlohmann::json::parse(tensor_string(mt));
  } catch (const pd::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw_error(path, "not a PointDrape " + what + " (unreadable meta): " + e.what());
  }
  const std::string kind = meta.is_object() ? meta.value("kind", std::string()) : std::string();
  if (std::find(kinds.begin(), kinds.end(), kind) == kinds.end()) {
    std::string found = kind.empty() ? (meta.is_object() && meta.contains("format")
                                            ? "a file of format '" + meta.value("format", std::string("?")) + "'"
                                            : std::string("no kind"))
                                     : "kind '" + kind + "'";
    throw_error(path, "not a PointDrape " + what + " (meta has " + found + ", expected kind '" + kinds.front() + "')");
  }
  if (!meta.contains("version")) throw_error(path + ": meta", "no 'version'");
  check_config_version(meta, path + ": meta");
  return meta;
}

torch::Tensor read_float(torch::serialize::InputArchive& ar, const std::string& key, const std::string& path) {
  torch::Tensor t;
  bool found = false;
  try {
    found = ar.try_read(key, t);
  } catch (const std::exception& e) {
    throw_error(path + ": tensor '" + key + "'", std::string("unreadable: ") + e.what());
  }
  if (!found) throw_error(path + ": tensor '" + key + "'", "missing");
  if (t.scalar_type() != torch::kFloat32)
    throw_error(path + ": tensor '" + key + "'", std::string("expected float32, got ") + c10::toString(t.scalar_type()));
  return t.contiguous();
}

}  // namespace

void save_module_tensors(torch::serialize::OutputArchive& archive, const std::string& prefix,
                         const torch::nn::Module& module) {
  for (const auto& p : module.named_parameters(true)) {
    torch::Tensor t = p.value().detach().to(torch::kCPU).contiguous();
    if (t.is_floating_point() && !torch::isfinite(t).all().item<bool>())
      throw_error("renderer: parameter '" + p.key() + "'", "contains NaN or infinite values; not saved");
    archive.write(prefix + p.key(), t);
  }
  for (const auto& b : module.named_buffers(true))
    archive.write(prefix + b.key(), b.value().detach().to(torch::kCPU).contiguous(), /*is_buffer=*/true);
}

void load_module_tensors(torch::serialize::InputArchive& archive, const std::string& prefix,
                         torch::nn::Module& module, const std::string& path) {
  torch::NoGradGuard no_grad;
  auto copy = [&](const std::string& name, torch::Tensor& target, bool is_buffer) {
    const std::string where = path + ": tensor '" + prefix + name + "'";
    torch::Tensor t;
    bool found = false;
    try {
      found = archive.try_read(prefix + name, t, is_buffer);
    } catch (const std::exception& e) {
      throw_error(where, std::string("unreadable: ") + e.what());
    }
    if (!found) throw_error(where, "missing (the file's renderer differs from its config)");
    if (t.sizes() != target.sizes() || t.scalar_type() != target.scalar_type())
      throw_error(where, "expected shape " + c10::str(target.sizes()) + " " + c10::toString(target.scalar_type()) +
                             ", got " + c10::str(t.sizes()) + " " + c10::toString(t.scalar_type()));
    target.copy_(t);
  };
  for (auto& p : module.named_parameters(true)) copy(p.key(), p.value(), false);
  for (auto& b : module.named_buffers(true)) copy(b.key(), b.value(), true);
}

nlohmann::json renderer_config_json(const RendererConfig& c) {
  nlohmann::json j = c.json.is_object() ? c.json : nlohmann::json::object();
  if (!j.contains("version")) j["version"] = kConfigVersion;
  j["in_channels"] = c.in_channels;
  j["filters"] = c.filters;
  j["block"] = c.block;
  j["convs_per_block"] = c.convs_per_block;
  if (!c.convs_per_level.empty()) j["convs_per_level"] = c.convs_per_level;
  j["mask_channels"] = c.mask_channels;
  return j;
}

void write_appearance_archive(const Appearance& a, const torch::nn::Module& renderer,
                              const nlohmann::json& renderer_config, const std::string& path) {
  if (!a.body_descriptors.defined() || a.body_descriptors.dim() != 2)
    throw_error(path, "appearance: body_descriptors must be (V,p)");
  const int64_t p = a.body_descriptors.size(1);
  const bool has_points = a.point_descriptors.defined();
  if (has_points && (a.point_descriptors.dim() != 2 || a.point_descriptors.size(1) != p))
    throw_error(path, "appearance: point_descriptors must be (N," + std::to_string(p) + "), got " +
                          c10::str(a.point_descriptors.sizes()));
  if (a.betas.size() != 10) throw_error(path, "appearance: expected 10 betas, got " + std::to_string(a.betas.size()));
  nlohmann::json meta;
  meta["kind"] = kAppearanceKind;
  meta["version"] = kAppearanceFileVersion;
  meta["body_fingerprint"] = a.body_fingerprint;
  meta["body_name"] = a.body_name;
  meta["drape_fingerprint"] = a.drape_fingerprint;
  meta["raster"] = raster_json(a.raster);
  meta["renderer"] = renderer_config;
  meta["capture"] = a.capture;
  meta["training"] = a.training;
  meta["descriptor_channels"] = p;
  meta["point_descriptors"] = has_points;
  torch::serialize::OutputArchive ar;
  ar.write("meta", string_tensor(meta.dump()));
  if (has_points) ar.write("point_descriptors", stored_float(a.point_descriptors, "point_descriptors"));
  ar.write("body_descriptors", stored_float(a.body_descriptors, "body_descriptors"));
  ar.write("code", stored_float(vector_tensor(a.code), "code"));
  ar.write("betas", stored_float(vector_tensor(a.betas), "betas"));
  save_module_tensors(ar, "renderer.", renderer);
  save_archive_atomic(ar, path);
}

Appearance read_appearance_archive(const std::string& path, const std::string& body_path,
                                   torch::serialize::InputArchive& ar, nlohmann::json* renderer_config) {
  load_archive(ar, path, "appearance file");
  const nlohmann::json meta = read_meta(ar, path, {kAppearanceKind}, "appearance file");
  Appearance a;
  try {
    a.body_fingerprint = meta.value("body_fingerprint", std::string());
    a.body_name = meta.value("body_name", std::string());
    a.drape_fingerprint = meta.value("drape_fingerprint", std::string());
    a.capture = meta.value("capture", nlohmann::json::object());
    a.training = meta.value("training", nlohmann::json::object());
  } catch (const std::exception& e) {
    throw_error(path + ": meta", std::string("malformed: ") + e.what());
  }
  if (!meta.contains("raster")) throw_error(path + ": meta.raster", "missing");
  a.raster = raster_from_json(meta.at("raster"), path + ": meta.raster");
  if (!meta.contains("renderer") || !meta.at("renderer").is_object())
    throw_error(path + ": meta.renderer", "missing (expected the renderer config)");
  if (renderer_config) *renderer_config = meta.at("renderer");

  a.body_descriptors = read_float(ar, "body_descriptors", path);
  if (a.body_descriptors.dim() != 2 || a.body_descriptors.size(1) < 1)
    throw_error(path + ": tensor 'body_descriptors'", "expected (V,p), got " + c10::str(a.body_descriptors.sizes()));
  const int64_t p = a.body_descriptors.size(1);
  if (meta.value("descriptor_channels", int64_t(-1)) != p)
    throw_error(path + ": tensor 'body_descriptors'", "expected " + meta.value("descriptor_channels", nlohmann::json()).dump() +
                                                          " channels (meta.descriptor_channels), got " + c10::str(a.body_descriptors.sizes()));
  if (meta.value("point_descriptors", false)) {
    a.point_descriptors = read_float(ar, "point_descriptors", path);
    if (a.point_descriptors.dim() != 2 || a.point_descriptors.size(1) != p)
      throw_error(path + ": tensor 'point_descriptors'",
                  "expected (N," + std::to_string(p) + "), got " + c10::str(a.point_descriptors.sizes()));
  }
  torch::Tensor code = read_float(ar, "code", path), betas = read_float(ar, "betas", path);
  if (code.dim() != 1) throw_error(path + ": tensor 'code'", "expected (d), got " + c10::str(code.sizes()));
  if (betas.dim() != 1 || betas.size(0) != 10)
    throw_error(path + ": tensor 'betas'", "expected (10), got " + c10::str(betas.sizes()));
  a.code = tensor_vector(code);
  a.betas = tensor_vector(betas);
  if (!body_path.empty())
    check_body_fingerprint(path, "appearance was captured", a.body_fingerprint, a.body_name, body_path,
                           "capture the appearance again for this body model");
  return a;
}

void write_renderer_archive(const torch::nn::Module& renderer, const nlohmann::json& renderer_config,
                            const nlohmann::json& training, const std::string& path) {
  nlohmann::json meta;
  meta["kind"] = kRendererKind;
  meta["version"] = kAppearanceFileVersion;
  meta["renderer"] = renderer_config;
  meta["training"] = training.is_null() ? nlohmann::json::object() : training;
  torch::serialize::OutputArchive ar;
  ar.write("meta", string_tensor(meta.dump()));
  save_module_tensors(ar, "renderer.", renderer);
  save_archive_atomic(ar, path);
}

nlohmann::json read_renderer_archive(const std::string& path, torch::serialize::InputArchive& ar) {
  load_archive(ar, path, "renderer file");
  const nlohmann::json meta = read_meta(ar, path, {kRendererKind, kAppearanceKind}, "renderer file");
  if (!meta.contains("renderer") || !meta.at("renderer").is_object())
    throw_error(path + ": meta.renderer", "missing (expected the renderer config)");
  return meta.at("renderer");
}

// In this file, not appearance_file.cpp: it needs no renderer.
std::string default_renderer_prior_path() { return asset_path("models/renderer_prior.pt"); }

}  // namespace pd
