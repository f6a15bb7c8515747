#include "core/body/body.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <mutex>

#include "core/body/body_model.h"
#include "core/body/posing.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {

struct Body::Impl {
  BodyModel model;
  std::string path;
  std::vector<unsigned> faces;
  std::vector<int> parts;
  PosingData posing;
  std::vector<int32_t> drape_a, drape_b;  // 8192 vertex pairs
};

Body::Body(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->model = load_body_model(path);
  impl_->path = path;
  const BodyModel& m = impl_->model;
  torch::Tensor f = m.faces.to(torch::kInt64).contiguous();
  auto fa = f.data_ptr<int64_t>();
  impl_->faces.assign(fa, fa + f.numel());
  torch::Tensor p = m.parts.to(torch::kInt64).contiguous();
  auto pa = p.data_ptr<int64_t>();
  impl_->parts.assign(pa, pa + p.numel());
  impl_->posing = make_posing_data(m);
  torch::Tensor sel = m.drape_pairs.index_select(0, m.drape_indices).to(torch::kInt64).contiguous();
  auto sa = sel.accessor<int64_t, 2>();
  for (int64_t i = 0; i < sel.size(0); ++i) {
    impl_->drape_a.push_back(static_cast<int32_t>(sa[i][0]));
    impl_->drape_b.push_back(static_cast<int32_t>(sa[i][1]));
  }
}

Body::~Body() = default;
Body::Body(Body&&) noexcept = default;
Body& Body::operator=(Body&&) noexcept = default;

int Body::num_vertices() const { return impl_->model.num_vertices(); }
int Body::num_betas() const { return impl_->model.num_betas(); }
const std::vector<unsigned>& Body::faces() const { return impl_->faces; }
const std::vector<int>& Body::parts() const { return impl_->parts; }
const std::string& Body::path() const { return impl_->path; }
const BodyModel& Body::model() const { return impl_->model; }

PosedBody Body::pose(const BodyParams& params) const {
  PosedBody out;
  pose_fast(impl_->posing, params, out.vertices, out.joints);
  vertex_normals(out.vertices, impl_->faces, out.normals);
  return out;
}

std::vector<int> Body::drape_point_parts() const {
  const BodyModel& m = model();
  const std::vector<int>& parts = this->parts();
  std::vector<int> out;
  if (!m.drape_pairs.defined() || !m.drape_indices.defined()) return out;
  auto pairs = m.drape_pairs.to(torch::kLong).contiguous();
  auto idx = m.drape_indices.to(torch::kLong).contiguous();
  const int64_t* p = pairs.data_ptr<int64_t>();
  const int64_t* ix = idx.data_ptr<int64_t>();
  out.resize(static_cast<size_t>(idx.numel()));
  for (size_t k = 0; k < out.size(); ++k) {
    const int64_t v = p[ix[k] * 2];
    out[k] = (v >= 0 && v < static_cast<int64_t>(parts.size())) ? parts[static_cast<size_t>(v)] : 0;
  }
  return out;
}

std::vector<float> Body::drape_points(const PosedBody& posed) const {
  const size_t n = impl_->drape_a.size();
  std::vector<float> out(n * 3);
  const float* v = posed.vertices.data();
  for (size_t i = 0; i < n; ++i) {
    const float* a = v + 3 * static_cast<size_t>(impl_->drape_a[i]);
    const float* b = v + 3 * static_cast<size_t>(impl_->drape_b[i]);
    for (int k = 0; k < 3; ++k) out[3 * i + k] = 0.5f * (a[k] + b[k]);
  }
  return out;
}

// ---- pose presets ----------------------------------------------------------

namespace {

struct PresetTable {
  std::vector<std::string> names;
  std::vector<BodyParams> params;
};

PresetTable parse_presets(const std::string& path) {
  PresetTable t;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw_error(path, std::string("invalid JSON: ") + e.what());
  }
  check_config_version(j, path);
  if (!j.contains("presets") || !j["presets"].is_array()) throw_error(path, "expected a \"presets\" array");
  for (const auto& p : j["presets"]) {
    if (!p.contains("name") || !p["name"].is_string()) throw_error(path, "every preset needs a \"name\" string");
    std::string name = p["name"];
    BodyParams bp;
    if (p.contains("joints")) {
      if (!p["joints"].is_object()) throw_error(path + ": preset '" + name + "'", "\"joints\" must be an object");
      for (const auto& [joint, aa] : p["joints"].items()) {
        int idx = -1;
        for (int k = 0; k < kNumJoints; ++k)
          if (joint == kSmplJointNames[k]) idx = k;
        if (idx < 0) throw_error(path + ": preset '" + name + "'", "unknown joint '" + joint + "'");
        if (!aa.is_array() || aa.size() != 3)
          throw_error(path + ": preset '" + name + "': joint '" + joint + "'", "expected [x, y, z] axis-angle in degrees");
        for (int k = 0; k < 3; ++k) bp.pose[3 * idx + k] = static_cast<float>(aa[k].get<double>() * M_PI / 180.0);
      }
    }
    if (p.contains("trans")) {
      for (int k = 0; k < 3; ++k) bp.trans[k] = p["trans"].at(k).get<float>();
    }
    t.names.push_back(name);
    t.params.push_back(bp);
  }
  return t;
}

const PresetTable& presets() {
  static std::once_flag once;
  static PresetTable table;
  static std::string error;
  std::call_once(once, [] {
    try {
      table = parse_presets(asset_path("poses/presets.json"));
    } catch (const std::exception& e) {
      error = e.what();
    }
  });
  if (!error.empty()) throw Error(error);
  return table;
}

}  // namespace

std::vector<std::string> pose_preset_names() { return presets().names; }

BodyParams pose_preset(const std::string& name) {
  const PresetTable& t = presets();
  for (size_t i = 0; i < t.names.size(); ++i)
    if (t.names[i] == name) return t.params[i];
  std::string known;
  for (const auto& n : t.names) known += (known.empty() ? "" : ", ") + n;
  throw_error("pose preset '" + name + "'", "unknown (known presets: " + known + ")");
}

BodyParams load_pose_file(const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw_error(path, std::string("invalid JSON: ") + e.what());
  }
  auto numbers = [&](const char* key, size_t min_n, size_t max_n) {
    const auto& a = j[key];
    if (!a.is_array() || a.size() < min_n || a.size() > max_n)
      throw_error(path + ": " + key, min_n == max_n ? "expected " + std::to_string(min_n) + " numbers"
                                                    : "expected at most " + std::to_string(max_n) + " numbers");
    std::vector<float> v;
    for (const auto& x : a) {
      if (!x.is_number()) throw_error(path + ": " + key, "expected numbers");
      v.push_back(x.get<float>());
      if (!std::isfinite(v.back()))
        throw_error(path + ": " + key, "value " + std::to_string(v.size() - 1) + " is not a finite float (" + x.dump() + ")");
    }
    return v;
  };
  if (!j.is_object() || !j.contains("pose")) throw_error(path, "expected an object with a \"pose\" array of 72 numbers");
  BodyParams p;
  auto pose = numbers("pose", 72, 72);
  std::copy(pose.begin(), pose.end(), p.pose.begin());
  if (j.contains("trans")) {
    auto t = numbers("trans", 3, 3);
    std::copy(t.begin(), t.end(), p.trans.begin());
  }
  if (j.contains("betas")) {
    auto b = numbers("betas", 0, 10);
    std::copy(b.begin(), b.end(), p.betas.begin());
  }
  return p;
}

}  // namespace pd
