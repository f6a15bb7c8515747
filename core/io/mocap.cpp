#include "core/io/mocap.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "core/geom/rotation.h"
#include "core/io/npz.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"

namespace pd {

const std::array<int, 7> kMocapUnmeasuredJoints = {10, 11, 13, 14, 15, 22, 23};

namespace {

using V3 = std::array<double, 3>;
using M3 = std::array<double, 9>;  // row-major

constexpr double kPi = 3.14159265358979323846;
// SMPL's parents (core/body/body.h kSmplParents; pd_io sits below pd_body).
constexpr int kParents[24] = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};

M3 mul(const M3& a, const M3& b) {
  M3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
  return r;
}
M3 transpose(const M3& a) { return {a[0], a[3], a[6], a[1], a[4], a[7], a[2], a[5], a[8]}; }
V3 mulv(const M3& a, const V3& v) {
  return {a[0] * v[0] + a[1] * v[1] + a[2] * v[2], a[3] * v[0] + a[4] * v[1] + a[5] * v[2],
          a[6] * v[0] + a[7] * v[1] + a[8] * v[2]};
}
constexpr M3 kIdentity{1, 0, 0, 0, 1, 0, 0, 0, 1};
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
V3 add(const V3& a, const V3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
V3 scale(const V3& a, double s) { return {a[0] * s, a[1] * s, a[2] * s}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3& a, const V3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double norm(const V3& a) { return std::sqrt(dot(a, a)); }
V3 unit(const V3& a) {
  double n = norm(a);
  return n > 1e-12 ? scale(a, 1.0 / n) : V3{0, 0, 0};
}

M3 axis_rotation(int axis, double degrees) {
  const double t = degrees * kPi / 180.0, c = std::cos(t), s = std::sin(t);
  if (axis == 0) return {1, 0, 0, 0, c, -s, 0, s, c};
  if (axis == 1) return {c, 0, s, 0, 1, 0, -s, 0, c};
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}

// Rotation -> axis-angle (radians), robust near 0 and pi.
V3 matrix_to_axis_angle(const M3& R) {
  const double tr = R[0] + R[4] + R[8];
  const double c = std::clamp(0.5 * (tr - 1.0), -1.0, 1.0);
  const double angle = std::acos(c);
  V3 w{R[7] - R[5], R[2] - R[6], R[3] - R[1]};  // 2 sin(angle) * axis
  if (angle < 1e-6) return scale(w, 0.5);
  if (angle < kPi - 1e-3) return scale(w, angle / (2.0 * std::sin(angle)));
  // Near pi: axis from the diagonal of (R + I) / 2 = a a^T.
  V3 a{std::sqrt(std::max(0.0, 0.5 * (R[0] + 1))), std::sqrt(std::max(0.0, 0.5 * (R[4] + 1))),
       std::sqrt(std::max(0.0, 0.5 * (R[8] + 1)))};
  int k = int(std::max_element(a.begin(), a.end()) - a.begin());
  if (k == 0) {
    a[1] = std::copysign(a[1], R[1] + R[3]);
    a[2] = std::copysign(a[2], R[2] + R[6]);
  } else if (k == 1) {
    a[0] = std::copysign(a[0], R[1] + R[3]);
    a[2] = std::copysign(a[2], R[5] + R[7]);
  } else {
    a[0] = std::copysign(a[0], R[2] + R[6]);
    a[1] = std::copysign(a[1], R[5] + R[7]);
  }
  a = unit(a);
  if (dot(a, w) < 0) a = scale(a, -1.0);
  return scale(a, angle);
}

// Orthonormal frame (columns e1, e2, e3) from a primary and a secondary direction.
M3 frame(const V3& primary, const V3& secondary) {
  V3 e1 = unit(primary);
  V3 e2 = unit(sub(secondary, scale(e1, dot(secondary, e1))));
  V3 e3 = cross(e1, e2);
  return {e1[0], e2[0], e3[0], e1[1], e2[1], e3[1], e1[2], e2[2], e3[2]};
}

// Shortest rotation taking unit a onto unit b.
M3 swing(const V3& a, const V3& b) {
  V3 v = cross(a, b);
  double c = dot(a, b), s = norm(v);
  if (s < 1e-12) {
    if (c > 0) return kIdentity;
    V3 p = std::abs(a[0]) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
    V3 ax = unit(cross(a, p));
    return axis_angle_to_matrix(ax[0] * kPi, ax[1] * kPi, ax[2] * kPi);
  }
  double t = std::atan2(s, c);
  V3 ax = scale(v, t / s);
  return axis_angle_to_matrix(ax[0], ax[1], ax[2]);
}

double smoothstep(double e0, double e1, double x) {
  double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

std::string lower(std::string s) {
  for (auto& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// ---- BVH text ------------------------------------------------------------------------------------

struct Tokens {
  const std::string& s;
  size_t p = 0;
  bool next(std::string* out) {
    while (p < s.size() && std::isspace(static_cast<unsigned char>(s[p]))) ++p;
    if (p >= s.size()) return false;
    size_t b = p;
    while (p < s.size() && !std::isspace(static_cast<unsigned char>(s[p]))) ++p;
    *out = s.substr(b, p - b);
    return true;
  }
};

double parse_number(const std::string& t, const std::string& where, const char* what) {
  char* end = nullptr;
  double v = std::strtod(t.c_str(), &end);
  if (t.empty() || end != t.c_str() + t.size()) throw_error(where, std::string("expected a number for ") + what + ", got '" + t + "'");
  return v;
}

int channel_code(const std::string& name) {
  static const std::map<std::string, int> codes = {{"xposition", 0}, {"yposition", 1}, {"zposition", 2},
                                                   {"xrotation", 3}, {"yrotation", 4}, {"zrotation", 5}};
  auto it = codes.find(lower(name));
  return it == codes.end() ? -1 : it->second;
}

}  // namespace

BvhMotion parse_bvh(const std::string& text, const std::string& where) {
  BvhMotion m;
  Tokens tk{text};
  std::string t;
  auto need = [&](const char* what) {
    if (!tk.next(&t)) throw_error(where, std::string("unexpected end of file, expected ") + what);
    return t;
  };
  if (need("HIERARCHY") != "HIERARCHY") throw_error(where, "expected 'HIERARCHY' first, got '" + t + "'");
  std::vector<int> stack;  // open joints
  bool seen_root = false;
  std::vector<char> got_offset;  // per joint
  for (;;) {
    need("a joint, '}' or MOTION");
    if (t == "MOTION") break;
    if (t == "ROOT" || t == "JOINT") {
      if (t == "ROOT" ? (!stack.empty()) : stack.empty()) throw_error(where, "'" + t + "' outside its place in the hierarchy");
      if (t == "ROOT") {
        if (seen_root) throw_error(where, "more than one ROOT");
        seen_root = true;
      }
      BvhJoint j;
      j.name = need("a joint name");
      j.parent = stack.empty() ? -1 : stack.back();
      if (need("'{'") != "{") throw_error(where, "expected '{' after joint '" + j.name + "', got '" + t + "'");
      m.joints.push_back(j);
      got_offset.push_back(0);
      stack.push_back(int(m.joints.size()) - 1);
    } else if (t == "End") {
      if (stack.empty()) throw_error(where, "'End Site' outside a joint");
      need("'Site'");
      BvhJoint j;
      j.name = m.joints[stack.back()].name + "_end";
      j.parent = stack.back();
      j.end_site = true;
      if (need("'{'") != "{") throw_error(where, "expected '{' after End Site, got '" + t + "'");
      m.joints.push_back(j);
      got_offset.push_back(0);
      stack.push_back(int(m.joints.size()) - 1);
    } else if (t == "OFFSET") {
      if (stack.empty()) throw_error(where, "OFFSET outside a joint");
      auto& j = m.joints[stack.back()];
      for (int a = 0; a < 3; ++a) j.offset[a] = parse_number(need("an offset"), where, "OFFSET");
      for (double v : j.offset)
        if (!std::isfinite(v)) throw_error(where, "joint '" + j.name + "': OFFSET is not finite");
      got_offset[stack.back()] = 1;
    } else if (t == "CHANNELS") {
      if (stack.empty()) throw_error(where, "CHANNELS outside a joint");
      auto& j = m.joints[stack.back()];
      if (j.end_site) throw_error(where, "CHANNELS in an End Site");
      double n = parse_number(need("a channel count"), where, "CHANNELS");
      if (!(n >= 0 && n <= 6) || n != std::floor(n)) throw_error(where, "joint '" + j.name + "': expected 0..6 channels");
      j.first_channel = m.num_channels;
      for (int c = 0; c < int(n); ++c) {
        int code = channel_code(need("a channel name"));
        if (code < 0) throw_error(where, "joint '" + j.name + "': unknown channel '" + t + "'");
        j.channels.push_back(code);
      }
      m.num_channels += int(n);
    } else if (t == "}") {
      if (stack.empty()) throw_error(where, "unbalanced '}'");
      if (!got_offset[stack.back()]) throw_error(where, "joint '" + m.joints[stack.back()].name + "' has no OFFSET");
      stack.pop_back();
    } else {
      throw_error(where, "unexpected '" + t + "' in the hierarchy");
    }
  }
  if (!stack.empty()) throw_error(where, "unclosed joint '" + m.joints[stack.back()].name + "' before MOTION");
  if (m.joints.empty()) throw_error(where, "no joints before MOTION");
  if (lower(need("'Frames:'")) != "frames:") throw_error(where, "expected 'Frames:', got '" + t + "'");
  double frames = parse_number(need("a frame count"), where, "Frames");
  if (!(frames >= 1) || frames != std::floor(frames) || frames > 1e8) throw_error(where, "expected a frame count >= 1");
  if (lower(need("'Frame'")) != "frame" || lower(need("'Time:'")) != "time:")
    throw_error(where, "expected 'Frame Time:', got '" + t + "'");
  m.frame_time = parse_number(need("a frame time"), where, "Frame Time");
  if (!std::isfinite(m.frame_time) || !(m.frame_time > 0)) throw_error(where, "expected a frame time > 0 s");
  m.frames = int(frames);
  const long long count = (long long)m.frames * m.num_channels;
  if (count > kMaxBvhValues) throw_error(where, "motion too large (" + std::to_string(count) + " values)");
  // Each value takes at least two characters (digit + separator): check before allocating.
  if (count > (long long)(text.size() - tk.p + 1) / 2)
    throw_error(where, "declares " + std::to_string(m.frames) + " frames of " + std::to_string(m.num_channels) +
                           " channels, the file is too short for them");
  m.values.resize(size_t(count));
  const char* p = text.c_str() + tk.p;
  const char* end = text.c_str() + text.size();
  for (long long i = 0; i < count; ++i) {
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) ++p;
    if (p >= end)
      throw_error(where, "expected " + std::to_string(count) + " motion values, got " + std::to_string(i));
    char* q = nullptr;
    double v = std::strtod(p, &q);
    if (q == p) throw_error(where, "motion value " + std::to_string(i) + " is not a number");
    if (!std::isfinite(v)) throw_error(where, "motion value " + std::to_string(i) + " is not finite");
    m.values[size_t(i)] = float(v);
    p = q;
  }
  return m;
}

BvhMotion load_bvh(const std::string& path) { return parse_bvh(read_file(path), path); }

void bvh_pose(const BvhMotion& m, int frame, std::vector<double>* positions, std::vector<std::array<double, 9>>* rotations) {
  if (frame < 0 || frame >= m.frames) throw_error("bvh_pose", "frame out of range");
  const float* v = m.values.data() + size_t(frame) * m.num_channels;
  std::vector<M3> G(m.joints.size());
  positions->assign(m.joints.size() * 3, 0.0);
  for (size_t i = 0; i < m.joints.size(); ++i) {
    const BvhJoint& j = m.joints[i];
    M3 R = kIdentity;
    V3 t = j.offset;
    for (size_t c = 0; c < j.channels.size(); ++c) {
      double x = v[j.first_channel + int(c)];
      int code = j.channels[c];
      if (code < 3) t[code] += x;
      else R = mul(R, axis_rotation(code - 3, x));
    }
    V3 p = t;
    if (j.parent >= 0) {
      G[i] = mul(G[j.parent], R);
      V3 pp{(*positions)[3 * j.parent], (*positions)[3 * j.parent + 1], (*positions)[3 * j.parent + 2]};
      p = add(pp, mulv(G[j.parent], t));
    } else {
      G[i] = R;
    }
    for (int a = 0; a < 3; ++a) (*positions)[3 * i + a] = p[a];
  }
  if (rotations) *rotations = G;
}

namespace {

// Roles: the capture points the retargeting reads.
enum Role { kPelvis, kLHip, kRHip, kLKnee, kRKnee, kLAnkle, kRAnkle, kLToe, kRToe, kNeck, kHead,
            kLShoulder, kRShoulder, kLElbow, kRElbow, kLWrist, kRWrist, kLHandEnd, kRHandEnd, kNumRoles };

struct RoleNames {
  const char* what;
  std::vector<const char*> names;
};

const RoleNames kRoles[kNumRoles] = {
    {"pelvis", {"Hips", "CC_Base_Hip", "Hip", "Pelvis", "Root"}},
    {"left hip", {"LeftUpLeg", "CC_Base_L_Thigh", "LeftHip", "LeftThigh", "lfemur"}},
    {"right hip", {"RightUpLeg", "CC_Base_R_Thigh", "RightHip", "RightThigh", "rfemur"}},
    {"left knee", {"LeftLeg", "CC_Base_L_Calf", "LeftKnee", "LeftShin", "ltibia"}},
    {"right knee", {"RightLeg", "CC_Base_R_Calf", "RightKnee", "RightShin", "rtibia"}},
    {"left ankle", {"LeftFoot", "CC_Base_L_Foot", "LeftAnkle", "lfoot"}},
    {"right ankle", {"RightFoot", "CC_Base_R_Foot", "RightAnkle", "rfoot"}},
    {"left toe", {"LeftToeBase", "CC_Base_L_ToeBase", "LeftToe", "ltoes", "LeftFoot_end"}},
    {"right toe", {"RightToeBase", "CC_Base_R_ToeBase", "RightToe", "rtoes", "RightFoot_end"}},
    {"neck", {"Neck", "CC_Base_NeckTwist01", "lowerneck", "Neck1"}},
    {"head", {"Head", "CC_Base_Head", "head"}},
    {"left shoulder", {"LeftArm", "CC_Base_L_Upperarm", "LeftUpArm", "LeftShoulder_end", "lhumerus"}},
    {"right shoulder", {"RightArm", "CC_Base_R_Upperarm", "RightUpArm", "RightShoulder_end", "rhumerus"}},
    {"left elbow", {"LeftForeArm", "CC_Base_L_Forearm", "LeftElbow", "LeftLowArm", "lradius"}},
    {"right elbow", {"RightForeArm", "CC_Base_R_Forearm", "RightElbow", "RightLowArm", "rradius"}},
    {"left wrist", {"LeftHand", "CC_Base_L_Hand", "LeftWrist", "lhand"}},
    {"right wrist", {"RightHand", "CC_Base_R_Hand", "RightWrist", "rhand"}},
    {"left hand end", {"LeftHandIndex1", "CC_Base_L_Mid1", "LeftHandMiddle1", "LeftHand_end", "lfingers"}},
    {"right hand end", {"RightHandIndex1", "CC_Base_R_Mid1", "RightHandMiddle1", "RightHand_end", "rfingers"}},
};

std::string base_name(const std::string& n) {
  size_t c = n.rfind(':');
  return lower(c == std::string::npos ? n : n.substr(c + 1));
}

std::array<int, kNumRoles> find_roles(const BvhMotion& m, const std::string& where) {
  std::map<std::string, int> by_name;
  for (size_t i = 0; i < m.joints.size(); ++i) by_name.emplace(base_name(m.joints[i].name), int(i));
  std::array<int, kNumRoles> idx{};
  for (int r = 0; r < kNumRoles; ++r) {
    idx[r] = -1;
    for (const char* n : kRoles[r].names) {
      auto it = by_name.find(lower(n));
      if (it != by_name.end()) {
        idx[r] = it->second;
        break;
      }
    }
    if (idx[r] < 0) {
      std::string list;
      for (const char* n : kRoles[r].names) list += (list.empty() ? "" : ", ") + std::string(n);
      throw_error(where, std::string("no joint for the ") + kRoles[r].what + " (tried " + list + ")");
    }
  }
  return idx;
}

V3 at(const std::vector<double>& P, int i) { return {P[3 * i], P[3 * i + 1], P[3 * i + 2]}; }

// A point at arc-length fraction f along a polyline.
V3 along(const std::vector<V3>& pts, double f) {
  double total = 0;
  for (size_t i = 1; i < pts.size(); ++i) total += norm(sub(pts[i], pts[i - 1]));
  if (total <= 0) return pts.front();
  double target = f * total, acc = 0;
  for (size_t i = 1; i < pts.size(); ++i) {
    double l = norm(sub(pts[i], pts[i - 1]));
    if (acc + l >= target && l > 0) return add(pts[i - 1], scale(sub(pts[i], pts[i - 1]), (target - acc) / l));
    acc += l;
  }
  return pts.back();
}

// The 24 body-joint stand-ins in the capture (the spine joints 3/6/9 placed along the capture's
// spine chain at the body's arc-length fractions), plus the two toe points and hand ends.
struct Points {
  std::array<V3, 24> j{};
  V3 ltoe{}, rtoe{};
};

}  // namespace

MocapPoses retarget_bvh(const BvhMotion& m, const std::array<double, 72>& rest, const MocapRetargetOptions& opt,
                        const std::string& where) {
  if (opt.stride < 1) throw_error(where, "stride must be >= 1");
  if (opt.first_frame < 0) throw_error(where, "first frame must be >= 0");
  const auto role = find_roles(m, where);
  // Capture spine chain: the neck's ancestors up to the pelvis.
  std::vector<int> chain{role[kNeck]};
  while (chain.back() != role[kPelvis]) {
    int p = m.joints[chain.back()].parent;
    if (p < 0) throw_error(where, "the neck joint '" + m.joints[role[kNeck]].name + "' does not descend from the pelvis joint '" +
                                      m.joints[role[kPelvis]].name + "'");
    chain.push_back(p);
  }
  std::reverse(chain.begin(), chain.end());  // pelvis ... neck
  // Body spine fractions.
  std::array<V3, 24> J;
  for (int i = 0; i < 24; ++i) J[i] = {rest[3 * i], rest[3 * i + 1], rest[3 * i + 2]};
  const int spine[5] = {0, 3, 6, 9, 12};
  double spine_len[5] = {0, 0, 0, 0, 0};
  for (int k = 1; k < 5; ++k) spine_len[k] = spine_len[k - 1] + norm(sub(J[spine[k]], J[spine[k - 1]]));
  if (!(spine_len[4] > 0)) throw_error(where, "body rest joints: zero spine length");

  auto points = [&](const std::vector<double>& P) {
    Points q;
    auto& j = q.j;
    j[0] = at(P, role[kPelvis]);
    j[1] = at(P, role[kLHip]);
    j[2] = at(P, role[kRHip]);
    j[4] = at(P, role[kLKnee]);
    j[5] = at(P, role[kRKnee]);
    j[7] = at(P, role[kLAnkle]);
    j[8] = at(P, role[kRAnkle]);
    j[12] = at(P, role[kNeck]);
    j[15] = at(P, role[kHead]);
    j[16] = at(P, role[kLShoulder]);
    j[17] = at(P, role[kRShoulder]);
    j[18] = at(P, role[kLElbow]);
    j[19] = at(P, role[kRElbow]);
    j[20] = at(P, role[kLWrist]);
    j[21] = at(P, role[kRWrist]);
    j[22] = at(P, role[kLHandEnd]);
    j[23] = at(P, role[kRHandEnd]);
    q.ltoe = at(P, role[kLToe]);
    q.rtoe = at(P, role[kRToe]);
    std::vector<V3> poly;
    for (int c : chain) poly.push_back(at(P, c));
    for (int k = 1; k < 4; ++k) j[spine[k]] = along(poly, spine_len[k] / spine_len[4]);
    j[10] = q.ltoe;
    j[11] = q.rtoe;
    j[13] = j[12];
    j[14] = j[12];
    return q;
  };

  // Two-direction frames of the measured joints, for a set of points. `parent_global` is needed by
  // the arms' straight-elbow fallback (the chest frame carried by the shortest swing).
  struct Dirs {
    std::array<V3, 24> primary{}, secondary{};
  };
  auto leg_lateral = [](const V3& knee, const V3& ankle, const V3& toe) {
    return unit(cross(sub(toe, ankle), sub(ankle, knee)));
  };
  // Rest directions (body).
  Dirs rest_dirs;
  std::array<M3, 24> rest_frames{};
  {
    const V3 hips = sub(J[1], J[2]), shoulders = sub(J[16], J[17]);
    auto& p = rest_dirs.primary;
    auto& s = rest_dirs.secondary;
    p[0] = sub(J[3], J[0]);   s[0] = hips;
    p[3] = sub(J[6], J[3]);   s[3] = hips;
    p[6] = sub(J[9], J[6]);   s[6] = hips;
    p[9] = sub(J[12], J[9]);  s[9] = shoulders;
    p[12] = sub(J[15], J[12]); s[12] = shoulders;
    for (int side = 0; side < 2; ++side) {
      int hip = 1 + side, knee = 4 + side, ankle = 7 + side, foot = 10 + side;
      V3 lat = leg_lateral(J[knee], J[ankle], J[foot]);
      p[hip] = sub(J[knee], J[hip]);     s[hip] = lat;
      p[knee] = sub(J[ankle], J[knee]);  s[knee] = lat;
      p[ankle] = sub(J[foot], J[ankle]); s[ankle] = lat;
      int sh = 16 + side, el = 18 + side, wr = 20 + side, hd = 22 + side;
      V3 hinge = unit(cross(sub(J[el], J[sh]), V3{0, 0, 1}));  // the elbow bends the forearm forward
      p[sh] = sub(J[el], J[sh]); s[sh] = hinge;
      p[el] = sub(J[wr], J[el]); s[el] = hinge;
      p[wr] = sub(J[hd], J[wr]); s[wr] = hinge;
    }
    for (int i = 0; i < 24; ++i)
      if (norm(p[i]) > 0) rest_frames[i] = frame(p[i], s[i]);
  }
  const bool measured[24] = {true, true, true, true, true, true, true, true, true, true, false, false,
                             true, false, false, false, true, true, true, true, true, true, false, false};

  MocapPoses out;
  out.fps = 1.0 / (m.frame_time * opt.stride);
  std::vector<double> P;
  // Scale: the body's leg length over the capture's, from the first used frame.
  double leg_scale = 0;
  for (int f = opt.first_frame; f < m.frames; f += opt.stride) {
    bvh_pose(m, f, &P);
    Points q = points(P);
    const auto& j = q.j;
    if (leg_scale == 0) {
      double body_leg = norm(sub(J[4], J[1])) + norm(sub(J[7], J[4])) + norm(sub(J[5], J[2])) + norm(sub(J[8], J[5]));
      double cap_leg = norm(sub(j[4], j[1])) + norm(sub(j[7], j[4])) + norm(sub(j[5], j[2])) + norm(sub(j[8], j[5]));
      if (!(cap_leg > 0)) throw_error(where, "frame " + std::to_string(f) + ": the legs have zero length");
      leg_scale = body_leg / cap_leg;
    }
    std::array<M3, 24> G;
    const V3 hips = sub(j[1], j[2]), shoulders = sub(j[16], j[17]);
    auto blend = [&](double w) { return add(scale(unit(hips), 1 - w), scale(unit(shoulders), w)); };
    auto set = [&](int i, const V3& p, const V3& s) { G[i] = mul(frame(p, s), transpose(rest_frames[i])); };
    set(0, sub(j[3], j[0]), hips);
    set(3, sub(j[6], j[3]), blend(spine_len[1] / spine_len[4]));
    set(6, sub(j[9], j[6]), blend(spine_len[2] / spine_len[4]));
    set(9, sub(j[12], j[9]), shoulders);
    set(12, sub(j[15], j[12]), shoulders);
    for (int side = 0; side < 2; ++side) {
      int hip = 1 + side, knee = 4 + side, ankle = 7 + side;
      const V3& toe = side == 0 ? q.ltoe : q.rtoe;
      V3 lat = leg_lateral(j[knee], j[ankle], toe);
      // Knee hinge: thigh x shin where the knee is bent (signed like the foot's lateral axis, so
      // a knee bent backwards stays a negative angle), the foot's lateral axis where it is straight.
      V3 thigh = unit(sub(j[knee], j[hip])), shin = unit(sub(j[ankle], j[knee]));
      V3 kbent = cross(thigh, shin);
      double kangle = std::atan2(norm(kbent), dot(thigh, shin));
      if (dot(kbent, lat) < 0) kbent = scale(kbent, -1.0);
      double kw = smoothstep(10 * kPi / 180, 25 * kPi / 180, kangle);
      V3 khinge = add(scale(lat, 1 - kw), scale(unit(kbent), kw));
      set(hip, sub(j[knee], j[hip]), khinge);
      set(knee, sub(j[ankle], j[knee]), khinge);
      set(ankle, sub(toe, j[ankle]), lat);
      int sh = 16 + side, el = 18 + side, wr = 20 + side, hd = 22 + side;
      V3 upper = unit(sub(j[el], j[sh])), fore = unit(sub(j[wr], j[el]));
      // Straight-elbow fallback: the rest hinge carried by the chest (spine3) and the shortest
      // swing of the rest upper-arm direction onto the captured one.
      V3 rest_up_world = unit(mulv(G[9], unit(rest_dirs.primary[sh])));
      V3 carried = mulv(swing(rest_up_world, upper), mulv(G[9], rest_dirs.secondary[sh]));
      V3 bent = cross(upper, fore);
      double bend = std::atan2(norm(bent), dot(upper, fore));  // elbow angle, radians
      double w = smoothstep(10 * kPi / 180, 25 * kPi / 180, bend);
      V3 hinge = add(scale(unit(carried), 1 - w), scale(unit(bent), w));
      set(sh, sub(j[el], j[sh]), hinge);
      set(el, sub(j[wr], j[el]), hinge);
      set(wr, sub(j[hd], j[wr]), hinge);
    }
    // Unmeasured joints follow their parent.
    for (int i = 1; i < 24; ++i)
      if (!measured[i]) G[i] = G[kParents[i]];
    std::array<float, 72> pose{};
    for (int i = 0; i < 24; ++i) {
      M3 local = i == 0 ? G[0] : mul(transpose(G[kParents[i]]), G[i]);
      V3 aa = measured[i] ? matrix_to_axis_angle(local) : V3{0, 0, 0};
      for (int a = 0; a < 3; ++a) pose[3 * i + a] = float(aa[a]);
    }
    std::array<float, 3> tr{};
    for (int a = 0; a < 3; ++a) tr[a] = float(leg_scale * j[0][a] - J[0][a]);
    out.poses.push_back(pose);
    out.trans.push_back(tr);
    out.clip.push_back(0);
  }
  return out;
}

int calibrate_torso(const MocapPoses& raw, MocapPoses* poses) {
  const int torso[4] = {3, 6, 9, 12};
  std::array<V3, 4> mean{};
  double pitch = 0;
  int used = 0;
  const double cos_max = std::cos(15 * kPi / 180);
  const V3 down{0, -1, 0};
  for (const auto& p : raw.poses) {
    // Standing: both thighs and both shins within 15 degrees of the world's down (the legs' world
    // directions come straight from the capture, whatever the pelvis frame's bias).
    const M3 g0 = axis_angle_to_matrix(p.data());
    bool standing = true;
    for (int side = 0; side < 2 && standing; ++side) {
      const M3 g1 = mul(g0, axis_angle_to_matrix(p.data() + 3 * (1 + side)));
      const M3 g4 = mul(g1, axis_angle_to_matrix(p.data() + 3 * (4 + side)));
      standing = dot(mulv(g1, down), down) > cos_max && dot(mulv(g4, down), down) > cos_max;
    }
    if (!standing) continue;
    for (int k = 0; k < 4; ++k)
      for (int a = 0; a < 3; ++a) mean[k][a] += p[3 * torso[k] + a];
    // The pelvis's pitch: world up seen in the pelvis frame, u = Rx(theta) (0, 1, 0).
    const V3 u = mulv(transpose(g0), V3{0, 1, 0});
    pitch += std::atan2(u[2], u[1]);
    ++used;
  }
  if (used == 0) return 0;
  // The pelvis re-based upright by its mean standing pitch: G0' = G0 C0, L1/2' = C0^T L1/2, L3' = C0^T L3 C3.
  const M3 C0 = axis_angle_to_matrix(pitch / used, 0.0, 0.0);
  std::array<M3, 4> M;
  for (int k = 0; k < 4; ++k) M[k] = axis_angle_to_matrix(mean[k][0] / used, mean[k][1] / used, mean[k][2] / used);
  M[0] = mul(transpose(C0), M[0]);
  const M3 C3 = transpose(M[0]);
  const M3 C6 = mul(transpose(M[1]), C3);
  const M3 C9 = mul(transpose(M[2]), C6);
  const M3 C12 = mul(transpose(M[3]), C9);
  auto L = [](const std::array<float, 72>& p, int j) { return axis_angle_to_matrix(p.data() + 3 * j); };
  auto put = [](std::array<float, 72>& p, int j, const M3& R) {
    V3 aa = matrix_to_axis_angle(R);
    for (int a = 0; a < 3; ++a) p[3 * j + a] = float(aa[a]);
  };
  for (auto& p : poses->poses) {
    const M3 l3 = L(p, 3), l6 = L(p, 6), l9 = L(p, 9), l12 = L(p, 12), l16 = L(p, 16), l17 = L(p, 17);
    const M3 g0 = axis_angle_to_matrix(p.data()), l1 = L(p, 1), l2 = L(p, 2);
    put(p, 0, mul(g0, C0));
    put(p, 1, mul(transpose(C0), l1));
    put(p, 2, mul(transpose(C0), l2));
    put(p, 3, mul(mul(transpose(C0), l3), C3));
    put(p, 6, mul(mul(transpose(C3), l6), C6));
    put(p, 9, mul(mul(transpose(C6), l9), C9));
    put(p, 12, mul(mul(transpose(C9), l12), C12));
    put(p, 16, mul(transpose(C9), l16));
    put(p, 17, mul(transpose(C9), l17));
  }
  return used;
}

void append_mocap(MocapPoses& a, const MocapPoses& b) {
  int base = a.clip.empty() ? 0 : *std::max_element(a.clip.begin(), a.clip.end()) + 1;
  if (a.poses.empty()) a.fps = b.fps;
  a.poses.insert(a.poses.end(), b.poses.begin(), b.poses.end());
  a.trans.insert(a.trans.end(), b.trans.begin(), b.trans.end());
  for (int c : b.clip) a.clip.push_back(base + c);
}

MocapPoses convert_mocap(const std::vector<std::string>& inputs, const std::array<double, 72>& rest,
                         const MocapRetargetOptions& opt, std::vector<std::string>* sources, JobContext* ctx) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const auto& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found;
      for (auto it = fs::recursive_directory_iterator(in, ec); !ec && it != fs::recursive_directory_iterator(); it.increment(ec))
        if (it->is_regular_file() && lower(it->path().extension().string()) == ".bvh") found.push_back(it->path().string());
      if (ec) throw_error(in, "cannot list the folder: " + ec.message());
      std::sort(found.begin(), found.end());
      if (found.empty()) throw_error(in, "no .bvh file in this folder");
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(in, ec)) {
      files.push_back(in);
    } else {
      throw_error(in, "no such file or folder");
    }
  }
  // Retarget every file, then calibrate the torso once per skeleton (joint names pooled).
  std::vector<MocapPoses> per_file;
  std::vector<std::string> skeleton;
  for (size_t i = 0; i < files.size(); ++i) {
    if (ctx) {
      ctx->report(long(i), long(files.size()), 0.0, files[i]);
      ctx->check_cancelled();
    }
    BvhMotion m = load_bvh(files[i]);
    per_file.push_back(retarget_bvh(m, rest, opt, files[i]));
    std::string sig;
    for (const auto& j : m.joints) sig += j.name + "/";
    skeleton.push_back(sig);
    if (sources)
      sources->push_back(files[i] + ": " + std::to_string(m.frames) + " frames at " + std::to_string(1.0 / m.frame_time) +
                         " fps -> " + std::to_string(per_file.back().poses.size()) + " poses");
  }
  std::map<std::string, MocapPoses> pooled;
  for (size_t i = 0; i < files.size(); ++i) append_mocap(pooled[skeleton[i]], per_file[i]);
  // Pools without a standing frame take the calibration of the largest pool.
  const MocapPoses* largest = nullptr;
  for (const auto& [sig, raw] : pooled)
    if (!largest || raw.poses.size() > largest->poses.size()) largest = &raw;
  for (auto& [sig, raw] : pooled) {
    std::vector<size_t> members;
    for (size_t i = 0; i < files.size(); ++i)
      if (skeleton[i] == sig) members.push_back(i);
    MocapPoses joined;
    for (size_t i : members) append_mocap(joined, per_file[i]);
    MocapPoses calibrated = joined;
    int used = calibrate_torso(joined, &calibrated);
    if (used == 0 && largest && largest->poses.size() > joined.poses.size()) used = -calibrate_torso(*largest, &calibrated);
    if (sources)
      sources->push_back("torso calibration: " + std::to_string(std::abs(used)) + " standing frames" +
                         (used < 0 ? " of the largest skeleton pool" : "") + " for " + std::to_string(joined.poses.size()) +
                         " poses (" + std::to_string(members.size()) + " files)");
    size_t at = 0;
    for (size_t i : members) {
      for (size_t k = 0; k < per_file[i].poses.size(); ++k) per_file[i].poses[k] = calibrated.poses[at + k];
      at += per_file[i].poses.size();
    }
  }
  MocapPoses all;
  for (const auto& p : per_file) append_mocap(all, p);
  if (ctx) ctx->report(long(files.size()), long(files.size()));
  return all;
}

namespace {
// AMASS's Z-up world from the app's Y-up one: +90 degrees about X, (x, y, z) -> (x, -z, y).
constexpr M3 kToZUp{1, 0, 0, 0, 0, -1, 0, 1, 0};
}  // namespace

void save_mocap_poses(const std::string& path, const MocapPoses& mp) {
  const size_t n = mp.poses.size();
  if (n == 0) throw_error(path, "no poses to write");
  if (mp.trans.size() != n || mp.clip.size() != n) throw_error(path, "poses, trans and clip differ in length");
  if (!std::isfinite(mp.fps) || !(mp.fps > 0)) throw_error(path, "frame rate must be finite and > 0");
  std::vector<float> poses(n * 72), trans(n * 3);
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < 72; ++k) {
      if (!std::isfinite(mp.poses[i][k])) throw_error(path, "pose " + std::to_string(i) + " is not finite");
      poses[72 * i + k] = mp.poses[i][k];
    }
    V3 root = matrix_to_axis_angle(mul(kToZUp, axis_angle_to_matrix(mp.poses[i].data())));
    V3 t = mulv(kToZUp, V3{mp.trans[i][0], mp.trans[i][1], mp.trans[i][2]});
    for (int a = 0; a < 3; ++a) {
      poses[72 * i + a] = float(root[a]);
      trans[3 * i + a] = float(t[a]);
    }
  }
  NpzArchive z;
  z["poses"] = NpyArray::from_floats(poses, {int64_t(n), 72});
  z["trans"] = NpyArray::from_floats(trans, {int64_t(n), 3});
  z["mocap_framerate"] = NpyArray::from_doubles({mp.fps}, {});
  z["clip"] = NpyArray::from_int32(std::vector<int32_t>(mp.clip.begin(), mp.clip.end()), {int64_t(n)});
  write_npz(path, z);
}

MocapPoses load_mocap_poses(const std::string& path) {
  NpzArchive z = read_npz(path);
  auto get = [&](const char* k) -> const NpyArray& {
    auto it = z.find(k);
    if (it == z.end()) throw_error(path + ": key '" + k + "'", "missing");
    return it->second;
  };
  const NpyArray& pa = get("poses");
  if (pa.shape.size() != 2 || pa.shape[1] != 72 || pa.shape[0] < 1)
    throw_error(path + ": key 'poses'", "expected shape (N, 72) with N >= 1, got " + pa.shape_string());
  const int64_t n = pa.shape[0];
  MocapPoses mp;
  std::vector<float> pv = pa.to_floats();
  std::vector<float> tv(size_t(n) * 3, 0.0f);
  if (z.count("trans")) {
    const NpyArray& ta = z.at("trans");
    if (ta.shape != std::vector<int64_t>{n, 3}) throw_error(path + ": key 'trans'", "expected shape (N, 3), got " + ta.shape_string());
    tv = ta.to_floats();
  }
  mp.fps = z.count("mocap_framerate") ? z.at("mocap_framerate").as_double(0) : 30.0;
  if (!std::isfinite(mp.fps) || !(mp.fps > 0)) throw_error(path + ": key 'mocap_framerate'", "expected a finite rate > 0");
  std::vector<int64_t> clip(size_t(n), 0);
  if (z.count("clip")) {
    const NpyArray& ca = z.at("clip");
    if (ca.shape != std::vector<int64_t>{n}) throw_error(path + ": key 'clip'", "expected shape (N), got " + ca.shape_string());
    clip = ca.to_ints();
  }
  const M3 from_zup = transpose(kToZUp);
  for (int64_t i = 0; i < n; ++i) {
    std::array<float, 72> p{};
    for (int k = 0; k < 72; ++k) {
      p[k] = pv[size_t(72 * i + k)];
      if (!std::isfinite(p[k])) throw_error(path + ": key 'poses'", "pose " + std::to_string(i) + " is not finite");
    }
    V3 root = matrix_to_axis_angle(mul(from_zup, axis_angle_to_matrix(p.data())));
    V3 t = mulv(from_zup, V3{tv[size_t(3 * i)], tv[size_t(3 * i + 1)], tv[size_t(3 * i + 2)]});
    std::array<float, 3> tr{};
    for (int a = 0; a < 3; ++a) {
      p[a] = float(root[a]);
      tr[a] = float(t[a]);
      if (!std::isfinite(tr[a])) throw_error(path + ": key 'trans'", "row " + std::to_string(i) + " is not finite");
    }
    mp.poses.push_back(p);
    mp.trans.push_back(tr);
    mp.clip.push_back(int(clip[size_t(i)]));
  }
  return mp;
}

}  // namespace pd
