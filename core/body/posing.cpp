#include "core/body/posing.h"

#include <algorithm>
#include <cmath>

#include "core/body/body_model.h"
#include "core/geom/rotation.h"

namespace pd {

PosingData make_posing_data(const BodyModel& m) {
  PosingData d;
  d.V = m.num_vertices();
  d.B = std::min(m.num_betas(), 10);
  auto to_vec = [](const torch::Tensor& t) {
    torch::Tensor c = t.detach().to(torch::kFloat32).contiguous();
    return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  };
  d.v_template = to_vec(m.v_template);
  d.shapedirs = to_vec(m.shapedirs.narrow(2, 0, d.B).reshape({d.V * 3, d.B}));
  if (m.posedirs.defined()) d.posedirs = to_vec(m.posedirs.reshape({d.V * 3, 207}));
  d.parents = m.parents.empty() ? std::vector<int>(kSmplParents, kSmplParents + kNumJoints) : m.parents;
  std::vector<float> jr = to_vec(m.J_regressor);
  d.jreg.resize(kNumJoints);
  for (int j = 0; j < kNumJoints; ++j)
    for (int v = 0; v < d.V; ++v)
      if (jr[static_cast<size_t>(j) * d.V + v] != 0.0f) d.jreg[j].emplace_back(v, jr[static_cast<size_t>(j) * d.V + v]);
  std::vector<float> w = to_vec(m.weights);
  d.w_start.assign(d.V + 1, 0);
  for (int v = 0; v < d.V; ++v) {
    for (int j = 0; j < kNumJoints; ++j) {
      float x = w[static_cast<size_t>(v) * kNumJoints + j];
      if (x != 0.0f) {
        d.w_joint.push_back(static_cast<uint8_t>(j));
        d.w_value.push_back(x);
      }
    }
    d.w_start[v + 1] = static_cast<int>(d.w_value.size());
  }
  return d;
}

void pose_fast(const PosingData& d, const BodyParams& p, std::vector<float>& vertices, std::vector<float>& joints) {
  const int V = d.V, B = d.B;
  std::vector<float> vs(static_cast<size_t>(V) * 3);
  for (int i = 0; i < V * 3; ++i) {
    const float* sd = d.shapedirs.data() + static_cast<size_t>(i) * B;
    float acc = d.v_template[i];
    for (int b = 0; b < B; ++b) acc += sd[b] * p.betas[b];
    vs[i] = acc;
  }
  double J[kNumJoints][3];
  for (int j = 0; j < kNumJoints; ++j) {
    double a[3] = {0, 0, 0};
    for (const auto& [v, w] : d.jreg[j])
      for (int k = 0; k < 3; ++k) a[k] += static_cast<double>(w) * vs[3 * v + k];
    for (int k = 0; k < 3; ++k) J[j][k] = a[k];
  }
  double R[kNumJoints][9];
  for (int j = 0; j < kNumJoints; ++j) {
    const std::array<double, 9> Rj = axis_angle_to_matrix(&p.pose[3 * j]);
    std::copy(Rj.begin(), Rj.end(), R[j]);
  }
  if (!d.posedirs.empty()) {
    float feat[207];
    for (int j = 1; j < kNumJoints; ++j)
      for (int k = 0; k < 9; ++k) feat[(j - 1) * 9 + k] = static_cast<float>(R[j][k] - ((k % 4 == 0) ? 1.0 : 0.0));
    for (int i = 0; i < V * 3; ++i) {
      const float* pdr = d.posedirs.data() + static_cast<size_t>(i) * 207;
      float acc = 0.0f;
      for (int k = 0; k < 207; ++k) acc += pdr[k] * feat[k];
      vs[i] += acc;
    }
  }
  double Rw[kNumJoints][9], tw[kNumJoints][3];
  for (int j = 0; j < kNumJoints; ++j) {
    int par = d.parents[j];
    if (par < 0) {
      std::copy(R[j], R[j] + 9, Rw[j]);
      std::copy(J[j], J[j] + 3, tw[j]);
      continue;
    }
    double rel[3] = {J[j][0] - J[par][0], J[j][1] - J[par][1], J[j][2] - J[par][2]};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c)
        Rw[j][3 * r + c] = Rw[par][3 * r] * R[j][c] + Rw[par][3 * r + 1] * R[j][3 + c] + Rw[par][3 * r + 2] * R[j][6 + c];
      tw[j][r] = Rw[par][3 * r] * rel[0] + Rw[par][3 * r + 1] * rel[1] + Rw[par][3 * r + 2] * rel[2] + tw[par][r];
    }
  }
  float A[kNumJoints][12];
  joints.resize(kNumJoints * 3);
  for (int j = 0; j < kNumJoints; ++j) {
    for (int r = 0; r < 3; ++r) {
      double t = tw[j][r] - (Rw[j][3 * r] * J[j][0] + Rw[j][3 * r + 1] * J[j][1] + Rw[j][3 * r + 2] * J[j][2]);
      for (int c = 0; c < 3; ++c) A[j][4 * r + c] = static_cast<float>(Rw[j][3 * r + c]);
      A[j][4 * r + 3] = static_cast<float>(t + p.trans[r]);
      joints[3 * j + r] = static_cast<float>(tw[j][r] + p.trans[r]);
    }
  }
  vertices.resize(static_cast<size_t>(V) * 3);
  for (int v = 0; v < V; ++v) {
    float T[12] = {0};
    for (int e = d.w_start[v]; e < d.w_start[v + 1]; ++e) {
      const float w = d.w_value[e];
      const float* a = A[d.w_joint[e]];
      for (int k = 0; k < 12; ++k) T[k] += w * a[k];
    }
    const float x = vs[3 * v], y = vs[3 * v + 1], z = vs[3 * v + 2];
    for (int r = 0; r < 3; ++r) vertices[3 * v + r] = T[4 * r] * x + T[4 * r + 1] * y + T[4 * r + 2] * z + T[4 * r + 3];
  }
}

void vertex_normals(const std::vector<float>& v, const std::vector<unsigned>& f, std::vector<float>& n) {
  n.assign(v.size(), 0.0f);
  for (size_t i = 0; i + 2 < f.size(); i += 3) {
    const float* a = &v[3 * f[i]];
    const float* b = &v[3 * f[i + 1]];
    const float* c = &v[3 * f[i + 2]];
    float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    float e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    float cr[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
    for (int k = 0; k < 3; ++k) {
      n[3 * f[i] + k] += cr[k];
      n[3 * f[i + 1] + k] += cr[k];
      n[3 * f[i + 2] + k] += cr[k];
    }
  }
  for (size_t i = 0; i + 2 < n.size(); i += 3) {
    float l = std::sqrt(n[i] * n[i] + n[i + 1] * n[i + 1] + n[i + 2] * n[i + 2]);
    if (l > 0) {
      n[i] /= l; n[i + 1] /= l; n[i + 2] /= l;
    } else {
      n[i] = 0; n[i + 1] = 1; n[i + 2] = 0;
    }
  }
}

}  // namespace pd
