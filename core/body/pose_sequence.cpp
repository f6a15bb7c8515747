#include "core/body/pose_sequence.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>

#include "core/io/npz.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {
namespace {

// ---- unit quaternions (w, x, y, z) for interpolating and turning joint rotations -------------

using Quat = std::array<double, 4>;

Quat quat_from_axis_angle(const float* aa) {
  const double x = aa[0], y = aa[1], z = aa[2];
  const double t = std::sqrt(x * x + y * y + z * z);
  if (t < 1e-12) return {1, 0.5 * x, 0.5 * y, 0.5 * z};  // sin(t/2)/t -> 1/2
  const double s = std::sin(0.5 * t) / t;
  return {std::cos(0.5 * t), s * x, s * y, s * z};
}

// Axis-angle with the angle in [0, pi] (q and -q are the same rotation).
void quat_to_axis_angle(Quat q, float* aa) {
  if (q[0] < 0)
    for (double& c : q) c = -c;
  const double v = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double t = 2.0 * std::atan2(v, q[0]);
  const double k = v < 1e-12 ? 2.0 / std::max(q[0], 1e-300) : t / v;
  for (int i = 0; i < 3; ++i) aa[i] = static_cast<float>(k * q[i + 1]);
}

Quat quat_mul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

Quat quat_slerp(const Quat& a, Quat b, double u) {
  double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (d < 0) {  // the shorter of the two arcs
    for (double& c : b) c = -c;
    d = -d;
  }
  double wa = 1 - u, wb = u;
  if (d < 0.9995) {
    const double th = std::acos(std::min(d, 1.0));
    wa = std::sin((1 - u) * th) / std::sin(th);
    wb = std::sin(u * th) / std::sin(th);
  }
  Quat q{};
  double n = 0;
  for (int i = 0; i < 4; ++i) {
    q[i] = wa * a[i] + wb * b[i];
    n += q[i] * q[i];
  }
  n = std::sqrt(n);
  for (double& c : q) c /= n;
  return q;
}

// ---- .npz (AMASS) ----------------------------------------------------------------------------

const NpyArray* find_key(const NpzArchive& a, const char* key) {
  auto it = a.find(key);
  return it == a.end() ? nullptr : &it->second;
}

// The array's values as floats, every one finite; `what` names file and key.
std::vector<float> finite_floats(const NpyArray& a, const std::string& what) {
  if (a.dtype != "<f4" && a.dtype != "<f8")
    throw_error(what, "expected float32 or float64 values, got dtype '" + a.dtype + "'");
  std::vector<float> v = a.to_floats();
  for (size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw_error(what, "value " + std::to_string(i) + " is NaN or infinite (or beyond float range)");
  return v;
}

// A 2-D (rows, cols) array with cols one of `allowed`.
void check_matrix(const NpyArray& a, const std::string& what, std::initializer_list<int64_t> allowed,
                  const std::string& expected) {
  const bool ok = a.shape.size() == 2 && std::find(allowed.begin(), allowed.end(), a.shape[1]) != allowed.end();
  if (!ok) throw_error(what, "expected shape " + expected + ", got " + a.shape_string());
}

void check_frame_count(int64_t n, const std::string& what) {
  if (n < 1) throw_error(what, "no frames (expected at least one)");
  if (n > kMaxPoseSequenceFrames)
    throw_error(what, std::to_string(n) + " frames, more than the " + std::to_string(kMaxPoseSequenceFrames) +
                          " a pose sequence may hold (subsample it first)");
}

// AMASS's world is Z-up; the app's is Y-up: the turn of -90 degrees about X, (x, y, z) -> (x, z, -y).
void z_up_to_y_up(BodyParams& p) {
  const double h = std::sqrt(0.5);
  const Quat turn{h, -h, 0, 0};
  quat_to_axis_angle(quat_mul(turn, quat_from_axis_angle(p.pose.data())), p.pose.data());
  const float y = p.trans[1], z = p.trans[2];
  p.trans[1] = z;
  p.trans[2] = -y;
}

PoseSequence load_npz_sequence(const std::string& path, const std::string& bytes) {
  const NpzArchive a = parse_npz(bytes, path);
  auto key = [&](const char* k) { return path + ": key '" + k + "'"; };
  PoseSequence seq;
  int64_t n = 0;
  std::vector<float> pose;  // n*72
  if (const NpyArray* poses = find_key(a, "poses")) {
    check_matrix(*poses, key("poses"), {66, 72, 156, 165},
                 "(N, 156) SMPL+H, (N, 165) SMPL-X, (N, 72) SMPL or (N, 66) body joints");
    n = poses->shape[0];
    check_frame_count(n, key("poses"));
    const std::vector<float> v = finite_floats(*poses, key("poses"));
    const int64_t cols = poses->shape[1], used = cols == 72 ? 72 : 66;
    pose.assign(static_cast<size_t>(n) * 72, 0.0f);
    for (int64_t f = 0; f < n; ++f) std::copy_n(v.begin() + f * cols, used, pose.begin() + f * 72);
  } else if (const NpyArray* root = find_key(a, "root_orient")) {
    const NpyArray* body = find_key(a, "pose_body");
    if (!body) throw_error(path, "has 'root_orient' but no 'pose_body' (expected (N, 63) body joint rotations)");
    check_matrix(*root, key("root_orient"), {3}, "(N, 3)");
    check_matrix(*body, key("pose_body"), {63}, "(N, 63)");
    n = root->shape[0];
    check_frame_count(n, key("root_orient"));
    if (body->shape[0] != n)
      throw_error(key("pose_body"), std::to_string(body->shape[0]) + " frames, 'root_orient' has " + std::to_string(n));
    const std::vector<float> r = finite_floats(*root, key("root_orient")), b = finite_floats(*body, key("pose_body"));
    pose.assign(static_cast<size_t>(n) * 72, 0.0f);
    for (int64_t f = 0; f < n; ++f) {
      std::copy_n(r.begin() + f * 3, 3, pose.begin() + f * 72);
      std::copy_n(b.begin() + f * 63, 63, pose.begin() + f * 72 + 3);
    }
  } else {
    throw_error(path, "no key 'poses' (expected an SMPL-style .npz as AMASS writes it: poses (N, 156 or 72), "
                      "trans (N, 3), betas, mocap_framerate)");
  }
  std::vector<float> trans(static_cast<size_t>(n) * 3, 0.0f);
  if (const NpyArray* t = find_key(a, "trans")) {
    check_matrix(*t, key("trans"), {3}, "(N, 3)");
    if (t->shape[0] != n)
      throw_error(key("trans"), std::to_string(t->shape[0]) + " frames, the poses have " + std::to_string(n));
    trans = finite_floats(*t, key("trans"));
  }
  std::array<float, 10> betas{};
  if (const NpyArray* b = find_key(a, "betas")) {
    const bool ok = (b->shape.size() == 1 && b->shape[0] >= 1) || (b->shape.size() == 2 && b->shape[0] == 1 && b->shape[1] >= 1);
    if (!ok) throw_error(key("betas"), "expected shape (K) or (1, K) with K >= 1, got " + b->shape_string());
    const std::vector<float> v = finite_floats(*b, key("betas"));
    std::copy_n(v.begin(), std::min<size_t>(10, v.size()), betas.begin());
  }
  for (const char* k : {"mocap_framerate", "mocap_frame_rate"}) {
    const NpyArray* r = find_key(a, k);
    if (!r) continue;
    if (r->numel() != 1 || r->shape.size() > 1) throw_error(key(k), "expected one number, got shape " + r->shape_string());
    const double fps = r->as_double(0);
    if (!std::isfinite(fps) || fps <= 0 || fps > 10000)
      throw_error(key(k), "expected a frame rate in (0, 10000] frames per second, got " + std::to_string(fps));
    seq.fps = fps;
    break;
  }
  seq.frames.resize(static_cast<size_t>(n));
  for (int64_t f = 0; f < n; ++f) {
    BodyParams& p = seq.frames[f];
    std::copy_n(pose.begin() + f * 72, 72, p.pose.begin());
    std::copy_n(trans.begin() + f * 3, 3, p.trans.begin());
    p.betas = betas;
    z_up_to_y_up(p);
  }
  return seq;
}

// ---- JSON ------------------------------------------------------------------------------------

// j (an array of numbers, min_n..max_n of them, each a finite float) -> floats.
std::vector<float> json_floats(const nlohmann::json& j, const std::string& what, size_t min_n, size_t max_n) {
  if (!j.is_array() || j.size() < min_n || j.size() > max_n)
    throw_error(what, min_n == max_n ? "expected an array of " + std::to_string(min_n) + " numbers"
                                     : "expected an array of " + std::to_string(min_n) + " to " +
                                           std::to_string(max_n) + " numbers");
  std::vector<float> v;
  for (const auto& x : j) {
    if (!x.is_number()) throw_error(what, "value " + std::to_string(v.size()) + " is not a number (" + x.dump() + ")");
    v.push_back(x.get<float>());
    if (!std::isfinite(v.back()))
      throw_error(what, "value " + std::to_string(v.size() - 1) + " is not a finite float (" + x.dump() + ")");
  }
  return v;
}

PoseSequence load_json_sequence(const std::string& path, const std::string& text) {
  const nlohmann::json j = parse_json(text, path);
  check_config_version(j, path);
  PoseSequence seq;
  if (j.contains("fps")) {
    const auto& f = j["fps"];
    if (!f.is_number() || !std::isfinite(f.get<double>()) || f.get<double>() <= 0 || f.get<double>() > 10000)
      throw_error(path + ": key 'fps'", "expected a frame rate in (0, 10000], got " + f.dump());
    seq.fps = f.get<double>();
  }
  std::array<float, 10> betas{};
  if (j.contains("betas")) {
    const auto b = json_floats(j["betas"], path + ": key 'betas'", 0, 10);
    std::copy(b.begin(), b.end(), betas.begin());
  }
  if (!j.contains("frames") || !j["frames"].is_array())
    throw_error(path, "expected a \"frames\" array of {\"pose\": [72], \"trans\": [3]} objects");
  const auto& frames = j["frames"];
  check_frame_count(static_cast<int64_t>(frames.size()), path + ": key 'frames'");
  seq.frames.reserve(frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto& fr = frames[i];
    const std::string where = path + ": frames[" + std::to_string(i) + "]";
    if (!fr.is_object() || !fr.contains("pose")) throw_error(where, "expected an object with a \"pose\" array of 72 numbers");
    BodyParams p;
    const auto pose = json_floats(fr["pose"], where + ".pose", 72, 72);
    std::copy(pose.begin(), pose.end(), p.pose.begin());
    if (fr.contains("trans")) {
      const auto t = json_floats(fr["trans"], where + ".trans", 3, 3);
      std::copy(t.begin(), t.end(), p.trans.begin());
    }
    p.betas = betas;
    if (fr.contains("betas")) {
      const auto b = json_floats(fr["betas"], where + ".betas", 0, 10);
      p.betas.fill(0.0f);
      std::copy(b.begin(), b.end(), p.betas.begin());
    }
    seq.frames.push_back(p);
  }
  return seq;
}

// A float as the shortest decimal that reads back as the same float, as a JSON number.
nlohmann::json short_float(float v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return nlohmann::json::parse(std::string(buf, r.ptr));
}

template <size_t N>
nlohmann::json float_array(const std::array<float, N>& a, size_t n = N) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t i = 0; i < n; ++i) out.push_back(short_float(a[i]));
  return out;
}

void check_savable(const PoseSequence& seq, const std::string& where) {
  check_frame_count(static_cast<int64_t>(seq.frames.size()), where);
  if (!std::isfinite(seq.fps) || seq.fps <= 0 || seq.fps > 10000)
    throw_error(where + ": fps", "expected a frame rate in (0, 10000], got " + std::to_string(seq.fps));
  for (size_t i = 0; i < seq.frames.size(); ++i) {
    const BodyParams& p = seq.frames[i];
    auto finite = [](const float* v, size_t n) { return std::all_of(v, v + n, [](float x) { return std::isfinite(x); }); };
    if (!finite(p.pose.data(), 72) || !finite(p.trans.data(), 3) || !finite(p.betas.data(), 10))
      throw_error(where + ": frame " + std::to_string(i), "holds a NaN or infinite value");
  }
}

}  // namespace

PoseSequence load_pose_sequence(const std::string& path) {
  const std::string bytes = read_file(path);
  if (bytes.compare(0, 4, "PK\x03\x04") == 0 || bytes.compare(0, 4, "PK\x05\x06") == 0)
    return load_npz_sequence(path, bytes);
  return load_json_sequence(path, bytes);
}

std::string pose_sequence_json(const PoseSequence& seq) {
  check_savable(seq, "pose sequence");
  nlohmann::json j;
  j["version"] = kConfigVersion;
  j["fps"] = seq.fps;
  const auto& betas0 = seq.frames.front().betas;
  j["betas"] = float_array(betas0);
  nlohmann::json frames = nlohmann::json::array();
  for (const BodyParams& p : seq.frames) {
    nlohmann::json f;
    f["pose"] = float_array(p.pose);
    f["trans"] = float_array(p.trans);
    if (p.betas != betas0) f["betas"] = float_array(p.betas);
    frames.push_back(std::move(f));
  }
  j["frames"] = std::move(frames);
  // One frame per line: readable, and diffs of edited sequences stay small.
  std::string out = "{\"version\": 1, \"fps\": " + j["fps"].dump() + ", \"betas\": " + j["betas"].dump() +
                    ",\n \"frames\": [\n";
  for (size_t i = 0; i < j["frames"].size(); ++i)
    out += "  " + j["frames"][i].dump() + (i + 1 < j["frames"].size() ? ",\n" : "\n");
  return out + " ]}\n";
}

void save_pose_sequence(const std::string& path, const PoseSequence& seq) {
  check_savable(seq, path);
  write_file_atomic(path, pose_sequence_json(seq));
}

PoseSequence pose_sequence_preset(const std::vector<std::string>& names, int frames, double fps) {
  if (names.empty()) throw_error("pose sequence presets", "expected at least one preset name");
  if (frames < 1 || frames > kMaxPoseSequenceFrames)
    throw_error("pose sequence presets", "frames must be in 1.." + std::to_string(kMaxPoseSequenceFrames) + ", got " +
                                             std::to_string(frames));
  if (!std::isfinite(fps) || fps <= 0 || fps > 10000)
    throw_error("pose sequence presets", "fps must be in (0, 10000], got " + std::to_string(fps));
  std::vector<BodyParams> keys;
  for (const auto& n : names) keys.push_back(pose_preset(n));
  PoseSequence seq;
  seq.fps = fps;
  const size_t k = keys.size();
  for (int f = 0; f < frames; ++f) {
    const double u = double(f) * k / frames;  // position along the loop, in transitions
    const size_t i = std::min(static_cast<size_t>(u), k - 1);
    const double w = u - i;
    const BodyParams &a = keys[i], &b = keys[(i + 1) % k];
    BodyParams p = a;
    for (int jt = 0; jt < kNumJoints; ++jt)
      quat_to_axis_angle(quat_slerp(quat_from_axis_angle(&a.pose[3 * jt]), quat_from_axis_angle(&b.pose[3 * jt]), w),
                         &p.pose[3 * jt]);
    for (int c = 0; c < 3; ++c) p.trans[c] = static_cast<float>((1 - w) * a.trans[c] + w * b.trans[c]);
    seq.frames.push_back(p);
  }
  return seq;
}

PoseSequence subsample(const PoseSequence& seq, int stride) {
  if (stride < 1) throw_error("pose sequence stride", "expected >= 1, got " + std::to_string(stride));
  PoseSequence out;
  out.fps = seq.fps / stride;
  for (size_t i = 0; i < seq.frames.size(); i += static_cast<size_t>(stride)) out.frames.push_back(seq.frames[i]);
  return out;
}

}  // namespace pd
