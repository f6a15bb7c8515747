#include "core/body/body_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <set>

#include "core/io/npy_tensor.h"
#include "core/io/npz.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/log.h"

namespace pd {

const int kSmplParents[kNumJoints] = {-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21};
const char* const kSmplJointNames[kNumJoints] = {
    "pelvis", "l_hip",      "r_hip",      "spine1",  "l_knee",  "r_knee",  "spine2",  "l_ankle",
    "r_ankle", "spine3",    "l_foot",     "r_foot",  "neck",    "l_collar", "r_collar", "head",
    "l_shoulder", "r_shoulder", "l_elbow", "r_elbow", "l_wrist", "r_wrist", "l_hand",  "r_hand"};

const char* const kLandmarkNames[] = {"nose",          "left_eye",       "right_eye",  "left_ear",
                                      "right_ear",     "left_big_toe",   "left_small_toe", "left_heel",
                                      "right_big_toe", "right_small_toe", "right_heel"};
const int kNumLandmarkNames = sizeof(kLandmarkNames) / sizeof(kLandmarkNames[0]);

std::string default_body_path() { return asset_path("body/default.npz"); }

BodyPart part_of_joint(int j) {
  switch (j) {
    case 15: return BodyPart::Head;
    case 20: case 22: return BodyPart::LeftHand;
    case 21: case 23: return BodyPart::RightHand;
    case 7: case 10: return BodyPart::LeftFoot;
    case 8: case 11: return BodyPart::RightFoot;
    case 16: case 18: return BodyPart::LeftArm;
    case 17: case 19: return BodyPart::RightArm;
    case 1: case 4: return BodyPart::LeftLeg;
    case 2: case 5: return BodyPart::RightLeg;
    default: return BodyPart::Torso;
  }
}

namespace {

std::string shape_str(const std::vector<int64_t>& s) {
  std::string out = "(";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  if (s.size() == 1) out += ",";
  return out + ")";
}

struct Loader {
  const std::string& path;
  const NpzArchive& arch;

  std::string where(const std::string& key) const { return path + ": key '" + key + "'"; }

  const NpyArray* find(const std::string& key, bool required, const std::string& expected) const {
    auto it = arch.find(key);
    if (it == arch.end()) {
      if (required) throw_error(where(key), "missing (expected an array of shape " + expected + ")");
      return nullptr;
    }
    return &it->second;
  }

  // Checks rank and the dims that are >= 0 in `want` (-1 = any, filled in).
  void check_shape(const std::string& key, const NpyArray& a, std::vector<int64_t> want,
                   const std::string& expected) const {
    bool ok = a.shape.size() == want.size();
    for (size_t i = 0; ok && i < want.size(); ++i) ok = want[i] < 0 || want[i] == a.shape[i];
    if (!ok) throw_error(where(key), "expected shape " + expected + ", got " + shape_str(a.shape));
  }

  torch::Tensor floats(const std::string& key, const NpyArray& a, const std::string& expected) const {
    if (a.dtype != "<f4" && a.dtype != "<f8")
      throw_error(where(key), "expected dtype float32 or float64 (shape " + expected + "), got '" + a.dtype + "'");
    torch::Tensor t = npy_to_tensor(a, where(key)).to(torch::kFloat32);
    if (t.numel() > 0 && !torch::isfinite(t).all().item<bool>())
      throw_error(where(key), "contains NaN or infinite values");
    return t;
  }

  torch::Tensor ints(const std::string& key, const NpyArray& a, const std::string& expected) const {
    static const std::set<std::string> ok = {"<i4", "<i8", "<u4", "<u8", "<i2", "<u2", "|u1", "|i1"};
    if (!ok.count(a.dtype))
      throw_error(where(key), "expected an integer dtype (int32, int64 or uint32; shape " + expected + "), got '" +
                                  a.dtype + "'");
    return torch::tensor(a.to_ints(), torch::kInt64).reshape(a.shape);
  }

  void check_range(const std::string& key, const torch::Tensor& t, int64_t hi) const {
    if (t.numel() == 0) return;
    int64_t mn = t.min().item<int64_t>(), mx = t.max().item<int64_t>();
    if (mn < 0 || mx >= hi)
      throw_error(where(key), "index out of range: values must lie in [0, " + std::to_string(hi) + "), found [" +
                                  std::to_string(mn) + ", " + std::to_string(mx) + "]");
  }
};

}  // namespace

BodyModel load_body_model(const std::string& path) {
  NpzArchive arch = read_npz(path);
  Loader L{path, arch};
  BodyModel m;
  m.source = path;

  const NpyArray* a = L.find("v_template", true, "(V, 3)");
  L.check_shape("v_template", *a, {-1, 3}, "(V, 3)");
  const int64_t V = a->shape[0];
  if (V < 4) throw_error(L.where("v_template"), "expected shape (V, 3) with V >= 4, got " + shape_str(a->shape));
  m.v_template = L.floats("v_template", *a, "(V, 3)");
  const std::string Vs = std::to_string(V);

  a = L.find("shapedirs", true, "(" + Vs + ", 3, B)");
  L.check_shape("shapedirs", *a, {V, 3, -1}, "(" + Vs + ", 3, B)");
  if (a->shape[2] < 1)
    throw_error(L.where("shapedirs"), "expected shape (" + Vs + ", 3, B) with B >= 1, got " + shape_str(a->shape));
  m.shapedirs = L.floats("shapedirs", *a, "(" + Vs + ", 3, B)");

  if ((a = L.find("posedirs", false, ""))) {
    L.check_shape("posedirs", *a, {V, 3, 207}, "(" + Vs + ", 3, 207)");
    m.posedirs = L.floats("posedirs", *a, "(" + Vs + ", 3, 207)");
  }

  a = L.find("J_regressor", true, "(24, " + Vs + ")");
  if (a->dtype == "|O")
    throw_error(L.where("J_regressor"),
                "is a pickled object (a scipy sparse matrix?): store it dense, e.g. J_regressor.toarray(), shape (24, " +
                    Vs + ")");
  L.check_shape("J_regressor", *a, {kNumJoints, V}, "(24, " + Vs + ")");
  m.J_regressor = L.floats("J_regressor", *a, "(24, " + Vs + ")");
  {
    // Each joint is a weighted average of vertices: a row that does not sum to 1 (an
    // all-zero regressor puts every joint at the origin) would pose a mangled body.
    torch::Tensor s = m.J_regressor.sum(1);
    auto acc = s.accessor<float, 1>();
    for (int j = 0; j < kNumJoints; ++j)
      if (!(std::fabs(acc[j] - 1.0f) <= 0.05f))
        throw_error(L.where("J_regressor"), "row " + std::to_string(j) + " (" + kSmplJointNames[j] + ") sums to " +
                                                std::to_string(acc[j]) +
                                                "; every row must sum to 1 (a joint is a weighted average of vertices)");
  }

  a = L.find("weights", true, "(" + Vs + ", 24)");
  L.check_shape("weights", *a, {V, kNumJoints}, "(" + Vs + ", 24)");
  m.weights = L.floats("weights", *a, "(" + Vs + ", 24)");
  {
    torch::Tensor s = m.weights.sum(1);
    float mn = s.min().item<float>(), mx = s.max().item<float>();
    if (mn < 0.5f || mx > 1.5f)
      throw_error(L.where("weights"), "rows must sum to 1 (skinning weights), found sums in [" + std::to_string(mn) +
                                          ", " + std::to_string(mx) + "]");
    m.weights = m.weights / s.unsqueeze(1);
  }

  a = L.find("kintree_table", true, "(2, 24)");
  L.check_shape("kintree_table", *a, {2, kNumJoints}, "(2, 24)");
  {
    L.ints("kintree_table", *a, "(2, 24)");
    std::vector<int64_t> kt = a->to_ints();
    m.parents.assign(kNumJoints, -2);
    for (int c = 0; c < kNumJoints; ++c) {
      int64_t child = kt[kNumJoints + c], parent = kt[c];
      if (child < 0 || child >= kNumJoints || m.parents[child] != -2)
        throw_error(L.where("kintree_table"), "row 1 must list each joint 0..23 once, found " + std::to_string(child));
      m.parents[child] = (parent < 0 || parent >= kNumJoints) ? -1 : static_cast<int>(parent);
    }
    for (int j = 0; j < kNumJoints; ++j) {
      if ((j == 0) != (m.parents[j] == -1) || (j > 0 && m.parents[j] >= j))
        throw_error(L.where("kintree_table"),
                    "expected a tree rooted at joint 0 with every parent before its child (SMPL order); joint " +
                        std::to_string(j) + " has parent " + std::to_string(m.parents[j]));
    }
  }

  a = L.find("f", true, "(F, 3)");
  L.check_shape("f", *a, {-1, 3}, "(F, 3)");
  if (a->shape[0] < 1) throw_error(L.where("f"), "expected shape (F, 3) with F >= 1, got " + shape_str(a->shape));
  m.faces = L.ints("f", *a, "(F, 3)");
  L.check_range("f", m.faces, V);

  if ((a = L.find("parts", false, ""))) {
    L.check_shape("parts", *a, {V}, "(" + Vs + ",)");
    m.parts = L.ints("parts", *a, "(" + Vs + ",)");
    L.check_range("parts", m.parts, 10);
  } else {
    torch::Tensor dom = m.weights.argmax(1);
    std::vector<int64_t> p(static_cast<size_t>(V));
    auto acc = dom.accessor<int64_t, 1>();
    for (int64_t i = 0; i < V; ++i) p[i] = static_cast<int64_t>(part_of_joint(static_cast<int>(acc[i])));
    m.parts = torch::tensor(p, torch::kInt64);
  }

  for (const auto& [key, arr] : arch) {
    if (key.rfind("landmark_", 0) != 0) continue;
    if (arr.numel() != 1) L.check_shape(key, arr, {}, "() (one vertex index)");
    torch::Tensor t = L.ints(key, arr, "()");
    L.check_range(key, t, V);
    m.landmarks[key.substr(9)] = static_cast<int>(t.flatten()[0].item<int64_t>());
  }

  const NpyArray* dp = L.find("drape_pairs", false, "");
  const NpyArray* di = L.find("drape_indices", false, "");
  if (dp && di) {
    L.check_shape("drape_pairs", *dp, {-1, 2}, "(P, 2)");
    m.drape_pairs = L.ints("drape_pairs", *dp, "(P, 2)");
    L.check_range("drape_pairs", m.drape_pairs, V);
    L.check_shape("drape_indices", *di, {8192}, "(8192,)");
    m.drape_indices = L.ints("drape_indices", *di, "(8192,)");
    L.check_range("drape_indices", m.drape_indices, m.drape_pairs.size(0));
  } else if (dp || di) {
    throw_error(L.where(dp ? "drape_indices" : "drape_pairs"), "missing (drape_pairs and drape_indices go together)");
  } else {
    compute_drape_input(m, 0);
  }
  return m;
}

void save_body_model(const BodyModel& m, const std::string& path) {
  NpzArchive arch;
  auto f32 = [](const torch::Tensor& t) { return tensor_to_npy(t.detach().to(torch::kFloat32)); };
  auto i32 = [](const torch::Tensor& t) { return tensor_to_npy(t.detach().to(torch::kInt32)); };
  arch["v_template"] = f32(m.v_template);
  arch["shapedirs"] = f32(m.shapedirs);
  if (m.posedirs.defined()) arch["posedirs"] = f32(m.posedirs);
  arch["J_regressor"] = f32(m.J_regressor);
  arch["weights"] = f32(m.weights);
  std::vector<int64_t> kt(2 * kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    int p = m.parents.empty() ? kSmplParents[j] : m.parents[j];
    kt[j] = p;
    kt[kNumJoints + j] = j;
  }
  arch["kintree_table"] = NpyArray::from_ints(kt, {2, kNumJoints});
  arch["f"] = i32(m.faces);
  if (m.parts.defined()) arch["parts"] = i32(m.parts);
  for (const auto& [name, idx] : m.landmarks) arch["landmark_" + name] = NpyArray::from_ints({idx}, {});
  if (m.drape_pairs.defined()) arch["drape_pairs"] = i32(m.drape_pairs);
  if (m.drape_indices.defined()) arch["drape_indices"] = i32(m.drape_indices);
  write_npz(path, arch);
}

torch::Tensor axis_angle_to_matrix(const torch::Tensor& aa) {
  // R = cos(t) I + (sin t / t) K + ((1 - cos t) / t^2) a a^T with K = [a]x, t = |a|;
  // Taylor series below t^2 < 1e-6 keep it finite and differentiable at zero.
  // The scalar twin (same formula) is core/geom/rotation.h.
  torch::Tensor x = aa.select(-1, 0), y = aa.select(-1, 1), z = aa.select(-1, 2);
  torch::Tensor t2 = x * x + y * y + z * z;
  const double small = 1e-6;
  torch::Tensor is_small = t2 < small;
  torch::Tensor t2s = torch::where(is_small, torch::ones_like(t2), t2);
  torch::Tensor t = torch::sqrt(t2s);
  torch::Tensor A = torch::where(is_small, 1.0 - t2 / 6.0 + t2 * t2 / 120.0, torch::sin(t) / t);
  torch::Tensor B = torch::where(is_small, 0.5 - t2 / 24.0 + t2 * t2 / 720.0, (1.0 - torch::cos(t)) / t2s);
  torch::Tensor C = 1.0 - B * t2;  // cos t
  torch::Tensor r00 = C + B * x * x, r01 = B * x * y - A * z, r02 = B * x * z + A * y;
  torch::Tensor r10 = B * x * y + A * z, r11 = C + B * y * y, r12 = B * y * z - A * x;
  torch::Tensor r20 = B * x * z - A * y, r21 = B * y * z + A * x, r22 = C + B * z * z;
  std::vector<int64_t> out_shape(aa.sizes().begin(), aa.sizes().end() - 1);
  out_shape.push_back(3);
  out_shape.push_back(3);
  return torch::stack({r00, r01, r02, r10, r11, r12, r20, r21, r22}, -1).reshape(out_shape);
}

LbsOutput lbs(const BodyModel& m, const torch::Tensor& betas_in, const torch::Tensor& pose_in,
              const torch::Tensor& trans_in) {
  const int64_t V = m.num_vertices();
  torch::Tensor pose = pose_in;
  if (pose.dim() == 2 && pose.size(1) == kNumJoints * 3) pose = pose.reshape({pose.size(0), kNumJoints, 3});
  if (pose.dim() != 3 || pose.size(1) != kNumJoints || pose.size(2) != 3)
    throw_error("lbs: pose", "expected shape (N, 24, 3) or (N, 72)");
  const int64_t N = pose.size(0);
  auto dtype = torch::promote_types(pose.scalar_type(), m.v_template.scalar_type());
  if (betas_in.defined()) dtype = torch::promote_types(dtype, betas_in.scalar_type());
  auto opt = torch::TensorOptions().dtype(dtype);
  pose = pose.to(dtype);
  torch::Tensor vt = m.v_template.to(dtype);
  torch::Tensor v_shaped = vt.unsqueeze(0).expand({N, V, 3});
  if (betas_in.defined() && betas_in.numel() > 0) {
    if (betas_in.dim() != 2 || betas_in.size(0) != N || betas_in.size(1) > m.num_betas())
      throw_error("lbs: betas", "expected shape (N, B') with N = " + std::to_string(N) + " and B' <= " +
                                    std::to_string(m.num_betas()));
    const int64_t Bp = betas_in.size(1);
    torch::Tensor sd = m.shapedirs.to(dtype).narrow(2, 0, Bp).reshape({V * 3, Bp});
    v_shaped = vt.unsqueeze(0) + torch::matmul(betas_in.to(dtype), sd.t()).reshape({N, V, 3});
  }
  torch::Tensor J = torch::matmul(m.J_regressor.to(dtype), v_shaped);  // (N,J,3)
  torch::Tensor R = axis_angle_to_matrix(pose);                         // (N,J,3,3)
  torch::Tensor v_posed = v_shaped;
  if (m.posedirs.defined()) {
    torch::Tensor eye = torch::eye(3, opt);
    torch::Tensor feat = (R.narrow(1, 1, kNumJoints - 1) - eye).reshape({N, (kNumJoints - 1) * 9});
    torch::Tensor pd_ = m.posedirs.to(dtype).reshape({V * 3, (kNumJoints - 1) * 9});
    v_posed = v_shaped + torch::matmul(feat, pd_.t()).reshape({N, V, 3});
  }
  const std::vector<int>& par = m.parents.empty() ? std::vector<int>(kSmplParents, kSmplParents + kNumJoints) : m.parents;
  std::vector<torch::Tensor> Rw(kNumJoints), tw(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j) {
    torch::Tensor Rj = R.select(1, j);
    torch::Tensor Jj = J.select(1, j);
    int p = par[j];
    if (p < 0) {
      Rw[j] = Rj;
      tw[j] = Jj;
    } else {
      torch::Tensor rel = (Jj - J.select(1, p)).unsqueeze(-1);
      Rw[j] = torch::matmul(Rw[p], Rj);
      tw[j] = torch::matmul(Rw[p], rel).squeeze(-1) + tw[p];
    }
  }
  torch::Tensor Rs = torch::stack(Rw, 1);  // (N,J,3,3)
  torch::Tensor ts = torch::stack(tw, 1);  // (N,J,3) posed joints
  torch::Tensor tA = ts - (Rs * J.unsqueeze(-2)).sum(-1);
  torch::Tensor A = torch::cat({Rs, tA.unsqueeze(-1)}, -1);  // (N,J,3,4)
  torch::Tensor T = torch::matmul(m.weights.to(dtype), A.reshape({N, kNumJoints, 12})).reshape({N, V, 3, 4});
  // Elementwise instead of a batched 3x3 matmul (one tiny GEMM per vertex is ~1000x slower).
  torch::Tensor verts = (T.narrow(3, 0, 3) * v_posed.unsqueeze(-2)).sum(-1) + T.select(3, 3);
  torch::Tensor trans = trans_in.defined() ? trans_in.to(dtype).reshape({N, 1, 3}) : torch::zeros({N, 1, 3}, opt);
  LbsOutput out;
  out.vertices = verts + trans;
  out.joints = ts + trans;
  torch::Tensor bottom = torch::zeros({N, kNumJoints, 1, 4}, opt);
  bottom.select(3, 3).fill_(1.0);
  torch::Tensor A4 = torch::cat({Rs, (tA + trans).unsqueeze(-1)}, -1);
  out.transforms = torch::cat({A4, bottom}, 2);
  return out;
}

void compute_drape_input(BodyModel& m, uint64_t seed) {
  const int64_t V = m.num_vertices();
  torch::Tensor parts = m.parts.to(torch::kInt64).contiguous();
  auto pa = parts.accessor<int64_t, 1>();
  std::vector<char> keep(static_cast<size_t>(V), 0);
  for (int64_t i = 0; i < V; ++i) {
    auto p = static_cast<BodyPart>(pa[i]);
    keep[i] = !(p == BodyPart::Head || p == BodyPart::LeftHand || p == BodyPart::RightHand ||
                p == BodyPart::LeftFoot || p == BodyPart::RightFoot);
  }
  std::vector<int64_t> pairs;
  for (int64_t i = 0; i < V; ++i)
    if (keep[i]) pairs.insert(pairs.end(), {i, i});
  torch::Tensor faces = m.faces.to(torch::kInt64).contiguous();
  auto fa = faces.accessor<int64_t, 2>();
  std::vector<std::pair<int64_t, int64_t>> edges;
  edges.reserve(static_cast<size_t>(faces.size(0)) * 3);
  for (int64_t f = 0; f < faces.size(0); ++f)
    for (int k = 0; k < 3; ++k) {
      int64_t a = fa[f][k], b = fa[f][(k + 1) % 3];
      if (a == b || !keep[a] || !keep[b]) continue;
      edges.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  for (auto& e : edges) pairs.insert(pairs.end(), {e.first, e.second});
  const int64_t P = static_cast<int64_t>(pairs.size() / 2);
  if (P == 0) throw_error(m.source.empty() ? "body model" : m.source, "no vertices left for the drape input (parts)");
  // splitmix64: a fixed generator so the list is the same on every platform.
  uint64_t state = seed * 0x9E3779B97F4A7C15ull + 0x632BE59BD9B4E019ull;
  auto next = [&]() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  const int64_t S = 8192;
  std::vector<int64_t> idx;
  if (P >= S) {
    std::vector<int64_t> perm(static_cast<size_t>(P));
    for (int64_t i = 0; i < P; ++i) perm[i] = i;
    for (int64_t i = 0; i < S; ++i) {
      int64_t j = i + static_cast<int64_t>(next() % static_cast<uint64_t>(P - i));
      std::swap(perm[i], perm[j]);
    }
    idx.assign(perm.begin(), perm.begin() + S);
    std::sort(idx.begin(), idx.end());
  } else {
    for (int64_t i = 0; i < S; ++i) idx.push_back(static_cast<int64_t>(next() % static_cast<uint64_t>(P)));
  }
  m.drape_pairs = torch::tensor(pairs, torch::kInt64).reshape({P, 2});
  m.drape_indices = torch::tensor(idx, torch::kInt64);
}

torch::Tensor drape_points(const BodyModel& m, const torch::Tensor& vertices, bool all_points) {
  torch::Tensor v = vertices.dim() == 2 ? vertices.unsqueeze(0) : vertices;
  torch::Tensor pairs = all_points ? m.drape_pairs : m.drape_pairs.index_select(0, m.drape_indices);
  torch::Tensor a = v.index_select(1, pairs.select(1, 0)), b = v.index_select(1, pairs.select(1, 1));
  torch::Tensor out = 0.5 * (a + b);
  return vertices.dim() == 2 ? out.squeeze(0) : out;
}

}  // namespace pd
