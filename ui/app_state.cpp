#include "ui/app_state.h"

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

#include "core/geom/rotation.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "render/body_view.h"

namespace pd::ui {

// ---------------------------------------------------------------- log
void LogBuffer::add(LogLevel level, const std::string& text) {
  std::lock_guard<std::mutex> lock(mutex_);
  lines_.push_back({level, text});
  ++total_;
  while (lines_.size() > 1000) lines_.pop_front();
}
std::vector<LogLine> LogBuffer::lines() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return {lines_.begin(), lines_.end()};
}
LogLine LogBuffer::last() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return lines_.empty() ? LogLine{LogLevel::Info, ""} : lines_.back();
}
size_t LogBuffer::count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return total_;
}
void LogBuffer::clear() {
  std::lock_guard<std::mutex> lock(mutex_);
  lines_.clear();
}

void report_error(AppState& s, const std::string& action, const std::string& what) {
  s.modal_title = action + " failed";
  s.modal_message = what;
  log_error(action, ": ", what);
}

// ---------------------------------------------------------------- pose math
namespace {
glm::mat3 rot_x(float a) { return glm::mat3(1, 0, 0, 0, std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a)); }
glm::mat3 rot_y(float a) { return glm::mat3(std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a)); }
glm::mat3 rot_z(float a) { return glm::mat3(std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1); }

glm::mat3 axis_angle_matrix(const std::array<float, 3>& aa) {
  const std::array<double, 9> R = axis_angle_to_matrix(aa.data());  // row-major; glm is [column][row]
  return glm::mat3(R[0], R[3], R[6], R[1], R[4], R[7], R[2], R[5], R[8]);
}
}  // namespace

std::array<float, 3> axis_angle_to_euler_deg(const std::array<float, 3>& aa) {
  const glm::mat3 m = axis_angle_matrix(aa);
  // glm is column-major: m[col][row]. R = Rx(a) Ry(b) Rz(c): R02 = sin b, R12 = -sin a cos b,
  // R22 = cos a cos b, R01 = -cos b sin c, R00 = cos b cos c.
  const float r02 = m[2][0], r12 = m[2][1], r22 = m[2][2], r01 = m[1][0], r00 = m[0][0];
  const float b = std::asin(std::clamp(r02, -1.0f, 1.0f));
  float a, c;
  if (std::abs(r02) < 0.99999f) {
    a = std::atan2(-r12, r22);
    c = std::atan2(-r01, r00);
  } else {  // gimbal lock: put everything into a
    a = std::atan2(m[1][2], m[1][1]);
    c = 0.0f;
  }
  return {glm::degrees(a), glm::degrees(b), glm::degrees(c)};
}

std::array<float, 3> euler_deg_to_axis_angle(const std::array<float, 3>& e) {
  const glm::mat3 m = rot_x(glm::radians(e[0])) * rot_y(glm::radians(e[1])) * rot_z(glm::radians(e[2]));
  glm::quat q = glm::normalize(glm::quat_cast(m));
  if (q.w < 0) q = -q;
  const float s = std::sqrt(std::max(0.0f, 1.0f - q.w * q.w));
  const float angle = 2.0f * std::acos(std::clamp(q.w, -1.0f, 1.0f));
  if (s < 1e-7f) return {0.0f, 0.0f, 0.0f};
  return {q.x / s * angle, q.y / s * angle, q.z / s * angle};
}

void sync_euler_from_params(AppState& s) {
  for (int j = 0; j < 24; ++j) {
    auto e = axis_angle_to_euler_deg({s.params.pose[j * 3], s.params.pose[j * 3 + 1], s.params.pose[j * 3 + 2]});
    for (int k = 0; k < 3; ++k) s.pose_euler_deg[j * 3 + k] = e[k];
  }
}

void set_joint_euler(AppState& s, int joint, const std::array<float, 3>& euler_deg) {
  if (joint < 0 || joint >= 24) throw_error("pose", "joint index " + std::to_string(joint) + " out of range 0..23");
  const auto aa = euler_deg_to_axis_angle(euler_deg);
  for (int k = 0; k < 3; ++k) {
    s.pose_euler_deg[joint * 3 + k] = euler_deg[k];
    s.params.pose[joint * 3 + k] = aa[k];
  }
  s.pose_dirty = true;
}

void apply_preset(AppState& s, const std::string& name) {
  const BodyParams p = pose_preset(name);
  s.params.pose = p.pose;
  s.params.trans = p.trans;
  s.preset = name;
  sync_euler_from_params(s);
  s.pose_dirty = true;
}

void reset_pose(AppState& s) {
  s.params.pose.fill(0.0f);
  s.params.trans.fill(0.0f);
  s.preset = "t-pose";
  sync_euler_from_params(s);
  s.pose_dirty = true;
}

// ---------------------------------------------------------------- body
void request_body(AppState& s, const std::string& path) {
  if (s.body_job.running()) throw_error("load body", "a body is already being loaded");
  const std::string file = path.empty() ? asset_path("body/default.npz") : path;  // = pd::default_body_path()
  s.steps["Body"] = StepState::Running;
  log_info("loading body model ", file);
  Snapshot<std::shared_ptr<const Body>>* slot = &s.body_slot;
  s.body_job_reported = false;
  s.body_job.start("load body", [file, slot](JobContext&) {
    auto body = std::make_shared<const Body>(file);
    slot->publish(body);
  });
  s.body_path = path;
}

void update_body(AppState& s) {
  std::shared_ptr<const Body> fresh;
  if (s.body_slot.take_if_newer(s.body_generation, fresh) && fresh) {
    s.body = fresh;
    s.loaded_body_path = s.body->path();
    s.drape_parts = render::drape_point_parts(*s.body);
    s.pose_dirty = true;
    s.frame_camera = true;
    s.steps["Body"] = StepState::Done;
    s.steps["Pose & Shape"] = StepState::Done;
    log_info("body model ", s.loaded_body_path, ": ", s.body->num_vertices(), " vertices, ",
             s.body->faces().size() / 3, " faces, ", s.body->num_betas(), " betas");
  }
  if (!s.body_job_reported && s.body_job.state() == Job::State::Failed) {
    s.body_job_reported = true;
    s.steps["Body"] = s.body ? StepState::Done : StepState::NotStarted;
    report_error(s, "Loading the body model", s.body_job.error());
  } else if (!s.body_job_reported && s.body_job.state() == Job::State::Done) {
    s.body_job_reported = true;
  }
  if (s.body && s.pose_dirty) {
    s.posed = s.body->pose(s.params);
    s.drape_points = s.body->drape_points(s.posed);
    s.pose_dirty = false;
    ++s.pose_version;
  }
}

// ---------------------------------------------------------------- persistence
namespace {
using nlohmann::json;

template <class T>
void read_key(const json& j, const char* key, T& out, std::vector<std::string>& bad) {
  if (!j.contains(key)) return;
  try {
    out = j.at(key).get<T>();
  } catch (const std::exception&) {
    bad.push_back(key);
  }
}
}  // namespace

std::string state_to_json(const AppState& s) {
  json j;
  j["version"] = 1;
  j["window"] = {{"width", s.window_width}, {"height", s.window_height}};
  j["body_path"] = s.body_path;
  j["pose"] = s.params.pose;
  j["betas"] = s.params.betas;
  j["trans"] = s.params.trans;
  j["preset"] = s.preset;
  j["current_step"] = s.current_step;
  j["log_open"] = s.log_open;
  const ViewOptions& v = s.view;
  j["view"] = {{"show_body", v.show_body},
               {"show_points", v.show_points},
               {"show_skeleton", v.show_skeleton},
               {"color_body_by_part", v.color_body_by_part},
               {"point_coloring", static_cast<int>(v.point_coloring)},
               {"point_size_px", v.point_size_px},
               {"background", v.background},
               {"show_outfit", v.show_outfit},
               {"image_view", v.image_view}};
  j["outfit"] = {{"code", s.outfit.code}, {"model_path", s.outfit.model_path}, {"random_seed", s.outfit.random_seed}};
  j["dataset"] = {{"folder", s.dataset.folder},
                  {"outfit", s.dataset.outfit},
                  {"pose", s.dataset.pose},
                  {"show_garment", s.dataset.show_garment},
                  {"show_points", s.dataset.show_points}};
  j["fit"] = {{"image", s.fit.image}, {"mask", s.fit.mask}, {"keypoints", s.fit.keypoints}, {"out_dir", s.fit.out_dir}};
  j["session"] = {{"show_mask", s.session.show_mask},
                  {"mask_alpha", s.session.mask_alpha},
                  {"show_keypoints", s.session.show_keypoints}};
  const render::OrbitCamera& c = s.camera;
  j["camera"] = {{"target", {c.target.x, c.target.y, c.target.z}},
                 {"yaw_deg", c.yaw_deg},
                 {"pitch_deg", c.pitch_deg},
                 {"distance", c.distance},
                 {"fov_y_deg", c.fov_y_deg}};
  return j.dump(2);
}

void state_from_json(AppState& s, const std::string& text) {
  json j = json::parse(text);  // throws on malformed text
  if (!j.is_object()) throw_error("UI state", "expected a JSON object");
  std::vector<std::string> bad;
  if (j.contains("window") && j["window"].is_object()) {
    read_key(j["window"], "width", s.window_width, bad);
    read_key(j["window"], "height", s.window_height, bad);
    s.window_width = std::clamp(s.window_width, 640, 8192);
    s.window_height = std::clamp(s.window_height, 480, 8192);
  }
  read_key(j, "body_path", s.body_path, bad);
  read_key(j, "pose", s.params.pose, bad);
  read_key(j, "betas", s.params.betas, bad);
  read_key(j, "trans", s.params.trans, bad);
  read_key(j, "preset", s.preset, bad);
  read_key(j, "current_step", s.current_step, bad);
  read_key(j, "log_open", s.log_open, bad);
  for (float& b : s.params.betas)
    if (!std::isfinite(b)) b = 0.0f;
  for (float& p : s.params.pose)
    if (!std::isfinite(p)) p = 0.0f;
  if (j.contains("view") && j["view"].is_object()) {
    const json& v = j["view"];
    ViewOptions& o = s.view;
    read_key(v, "show_body", o.show_body, bad);
    read_key(v, "show_points", o.show_points, bad);
    read_key(v, "show_skeleton", o.show_skeleton, bad);
    read_key(v, "color_body_by_part", o.color_body_by_part, bad);
    int coloring = static_cast<int>(o.point_coloring);
    read_key(v, "point_coloring", coloring, bad);
    o.point_coloring = static_cast<render::PointColoring>(std::clamp(coloring, 0, 2));
    read_key(v, "point_size_px", o.point_size_px, bad);
    o.point_size_px = std::clamp(o.point_size_px, 1.0f, 32.0f);
    read_key(v, "background", o.background, bad);
    read_key(v, "show_outfit", o.show_outfit, bad);
    read_key(v, "image_view", o.image_view, bad);
  }
  if (j.contains("outfit") && j["outfit"].is_object()) {
    const json& o = j["outfit"];
    read_key(o, "code", s.outfit.code, bad);
    read_key(o, "model_path", s.outfit.model_path, bad);
    read_key(o, "random_seed", s.outfit.random_seed, bad);
    for (float& c : s.outfit.code)
      if (!std::isfinite(c)) c = 0.0f;
  }
  if (j.contains("dataset") && j["dataset"].is_object()) {
    const json& d = j["dataset"];
    read_key(d, "folder", s.dataset.folder, bad);
    read_key(d, "outfit", s.dataset.outfit, bad);
    read_key(d, "pose", s.dataset.pose, bad);
    read_key(d, "show_garment", s.dataset.show_garment, bad);
    read_key(d, "show_points", s.dataset.show_points, bad);
    s.dataset.folder_input = s.dataset.folder;
  }
  if (j.contains("fit") && j["fit"].is_object()) {
    const json& f = j["fit"];
    read_key(f, "image", s.fit.image, bad);
    read_key(f, "mask", s.fit.mask, bad);
    read_key(f, "keypoints", s.fit.keypoints, bad);
    read_key(f, "out_dir", s.fit.out_dir, bad);
  }
  if (j.contains("session") && j["session"].is_object()) {
    const json& d = j["session"];
    read_key(d, "show_mask", s.session.show_mask, bad);
    read_key(d, "mask_alpha", s.session.mask_alpha, bad);
    read_key(d, "show_keypoints", s.session.show_keypoints, bad);
    s.session.mask_alpha = std::clamp(s.session.mask_alpha, 0.0f, 1.0f);
  }
  if (j.contains("camera") && j["camera"].is_object()) {
    const json& c = j["camera"];
    std::array<float, 3> target{s.camera.target.x, s.camera.target.y, s.camera.target.z};
    read_key(c, "target", target, bad);
    s.camera.target = {target[0], target[1], target[2]};
    read_key(c, "yaw_deg", s.camera.yaw_deg, bad);
    read_key(c, "pitch_deg", s.camera.pitch_deg, bad);
    read_key(c, "distance", s.camera.distance, bad);
    read_key(c, "fov_y_deg", s.camera.fov_y_deg, bad);
    s.camera.distance = std::clamp(s.camera.distance, 0.1f, 100.0f);
    s.camera.fov_y_deg = std::clamp(s.camera.fov_y_deg, 5.0f, 120.0f);
    s.frame_camera = false;
  }
  if (!bad.empty()) {
    std::string keys;
    for (const auto& k : bad) keys += (keys.empty() ? "" : ", ") + k;
    log_warning("UI state: ignored malformed keys: ", keys);
  }
  sync_euler_from_params(s);
  s.pose_dirty = true;
}

std::string default_state_file() { return (std::filesystem::path(state_dir()) / "ui_state.json").string(); }

void save_state(const AppState& s) {
  if (s.state_file.empty()) return;
  write_file_atomic(s.state_file, state_to_json(s));
}

void load_state(AppState& s) {
  if (s.state_file.empty() || !std::filesystem::exists(s.state_file)) return;
  try {
    state_from_json(s, read_file(s.state_file));
    log_debug("UI state loaded from ", s.state_file);
  } catch (const std::exception& e) {
    log_warning("UI state ", s.state_file, " is unreadable (", e.what(), "); using defaults");
  }
}

}  // namespace pd::ui
