#include "core/garment/cloth_sim.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <queue>

#include "core/util/error.h"

namespace pd {

ClothSim::ClothSim(const TriMesh& rest, const ClothParams& params) : params_(params), faces_(rest.faces) {
  const int nv = rest.num_vertices();
  x_ = rest.vertices;
  v_.assign(x_.size(), 0.f);
  p_ = x_;
  mass_.assign(nv, 0.f);
  extra_thick_.assign(nv, 0.f);
  const int nf = rest.num_faces();
  for (int f = 0; f < nf; ++f) {
    const int* idx = &faces_[3 * f];
    for (int k = 0; k < 3; ++k)
      if (idx[k] < 0 || idx[k] >= nv) throw_error("ClothSim", "face index out of range");
    const float* a = &x_[3 * idx[0]];
    const float* b = &x_[3 * idx[1]];
    const float* c = &x_[3 * idx[2]];
    double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    double area = 0.5 * std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int k = 0; k < 3; ++k) mass_[idx[k]] += static_cast<float>(params_.density * area / 3.0);
  }
  float mean_mass = 0;
  for (float m : mass_) mean_mass += m / std::max(nv, 1);
  w_.resize(nv);
  for (int i = 0; i < nv; ++i) w_[i] = 1.0f / std::max(mass_[i], 0.01f * mean_mass + 1e-12f);

  // Stretch constraints on edges; bending on the two opposite vertices of each interior edge.
  std::map<std::pair<int, int>, std::vector<int>> opposite;
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) {
      int a = faces_[3 * f + k], b = faces_[3 * f + (k + 1) % 3], c = faces_[3 * f + (k + 2) % 3];
      opposite[{std::min(a, b), std::max(a, b)}].push_back(c);
    }
  auto dist = [&](int i, int j) {
    float d[3] = {x_[3 * i] - x_[3 * j], x_[3 * i + 1] - x_[3 * j + 1], x_[3 * i + 2] - x_[3 * j + 2]};
    return std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  };
  // Edges ordered from the top down: one Gauss-Seidel sweep then carries
  // corrections down a hanging garment.
  std::vector<std::pair<float, std::pair<int, int>>> order;
  for (const auto& [e, opp] : opposite) order.push_back({-(x_[3 * e.first + 1] + x_[3 * e.second + 1]), e});
  std::sort(order.begin(), order.end());
  for (const auto& [key, e] : order) {
    edges_.push_back(e.first);
    edges_.push_back(e.second);
    rest_len_.push_back(dist(e.first, e.second));
    const auto& opp = opposite[e];
    if (opp.size() == 2 && opp[0] != opp[1]) {
      bends_.push_back(opp[0]);
      bends_.push_back(opp[1]);
      bend_rest_.push_back(dist(opp[0], opp[1]));
    }
  }
}

void ClothSim::pin(int vertex, bool pinned) {
  if (vertex < 0 || vertex >= static_cast<int>(w_.size())) throw_error("ClothSim::pin", "vertex out of range");
  w_[vertex] = pinned ? 0.f : 1.0f / std::max(mass_[vertex], 1e-9f);
  pinned_.erase(std::remove(pinned_.begin(), pinned_.end(), vertex), pinned_.end());
  if (pinned) pinned_.push_back(vertex);
  build_long_range();
}

void ClothSim::attach_to_body(const std::vector<int32_t>& vertices, float min_normal_y, float max_offset) {
  if (body_faces_.empty()) throw_error("ClothSim::attach_to_body", "no body set");
  MeshCollider col;
  col.build(body1_.data(), static_cast<int>(body1_.size() / 3), body_faces_, 0.25f);
  for (int32_t v : vertices) {
    if (v < 0 || v >= static_cast<int>(w_.size())) throw_error("ClothSim::attach_to_body", "vertex out of range");
    SurfaceHit hit;
    if (!col.closest(&x_[3 * v], hit)) continue;
    const int* f = &body_faces_[3 * hit.tri];
    float n[3];
    {
      const float* a = &body1_[3 * f[0]];
      const float* b = &body1_[3 * f[1]];
      const float* c = &body1_[3 * f[2]];
      float u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, w[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
      n[0] = u[1] * w[2] - u[2] * w[1];
      n[1] = u[2] * w[0] - u[0] * w[2];
      n[2] = u[0] * w[1] - u[1] * w[0];
      float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      if (l < 1e-12f) continue;
      for (float& k : n) k /= l;
    }
    float d[3] = {x_[3 * v] - hit.point[0], x_[3 * v + 1] - hit.point[1], x_[3 * v + 2] - hit.point[2]};
    if (n[1] < min_normal_y) continue;
    att_v_.push_back(v);
    att_tri_.push_back(hit.tri);
    att_bary_.insert(att_bary_.end(), hit.bary, hit.bary + 3);
    att_off_.push_back(std::min(d[0] * n[0] + d[1] * n[1] + d[2] * n[2], max_offset));
  }
  build_long_range();
}

void ClothSim::build_long_range() {
  // Multi-source Dijkstra over rest edge lengths from the attached vertices.
  const int nv = static_cast<int>(w_.size());
  lra_anchor_.assign(nv, -1);
  lra_len_.assign(nv, 0.f);
  std::vector<int32_t> anchors = att_v_;
  anchors.insert(anchors.end(), pinned_.begin(), pinned_.end());
  if (anchors.empty()) {
    lra_anchor_.clear();
    return;
  }
  std::vector<std::vector<std::pair<int, float>>> adj(nv);
  for (size_t c = 0; c < rest_len_.size(); ++c) {
    adj[edges_[2 * c]].push_back({edges_[2 * c + 1], rest_len_[c]});
    adj[edges_[2 * c + 1]].push_back({edges_[2 * c], rest_len_[c]});
  }
  std::vector<float> dist(nv, 1e30f);
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (int32_t a : anchors) {
    dist[a] = 0;
    lra_anchor_[a] = a;
    q.push({0.f, a});
  }
  while (!q.empty()) {
    auto [d, i] = q.top();
    q.pop();
    if (d > dist[i]) continue;
    for (auto [j, l] : adj[i])
      if (d + l < dist[j]) {
        dist[j] = d + l;
        lra_anchor_[j] = lra_anchor_[i];
        q.push({dist[j], j});
      }
  }
  for (int i = 0; i < nv; ++i) {
    if (lra_anchor_[i] == i) lra_anchor_[i] = -1;  // anchors themselves
    lra_len_[i] = dist[i];
  }
}

void ClothSim::solve_long_range() {
  if (lra_anchor_.empty()) return;
  const int nv = static_cast<int>(w_.size());
  for (int i = 0; i < nv; ++i) {
    const int a = lra_anchor_[i];
    if (a < 0 || w_[i] == 0) continue;
    float d[3] = {p_[3 * i] - p_[3 * a], p_[3 * i + 1] - p_[3 * a + 1], p_[3 * i + 2] - p_[3 * a + 2]};
    float len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (len <= lra_len_[i] || len < 1e-9f) continue;
    float s = (len - lra_len_[i]) / len;
    for (int k = 0; k < 3; ++k) p_[3 * i + k] -= s * d[k];
  }
}

void ClothSim::place_attached(float alpha) {
  for (size_t k = 0; k < att_v_.size(); ++k) {
    const int* f = &body_faces_[3 * att_tri_[k]];
    float q[3][3];
    for (int m = 0; m < 3; ++m)
      for (int j = 0; j < 3; ++j) q[m][j] = body0_[3 * f[m] + j] + alpha * (body1_[3 * f[m] + j] - body0_[3 * f[m] + j]);
    float u[3] = {q[1][0] - q[0][0], q[1][1] - q[0][1], q[1][2] - q[0][2]};
    float w[3] = {q[2][0] - q[0][0], q[2][1] - q[0][1], q[2][2] - q[0][2]};
    float n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]};
    float l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (l > 1e-12f)
      for (float& c : n) c /= l;
    const float* b = &att_bary_[3 * k];
    float* p = &p_[3 * att_v_[k]];
    const float s = params_.attach_stiffness;
    for (int j = 0; j < 3; ++j) p[j] += s * (b[0] * q[0][j] + b[1] * q[1][j] + b[2] * q[2][j] + att_off_[k] * n[j] - p[j]);
  }
}

void ClothSim::set_extra_thickness(const std::vector<float>& t) {
  if (t.size() != extra_thick_.size()) throw_error("ClothSim::set_extra_thickness", "one value per vertex expected");
  extra_thick_ = t;
}

void ClothSim::set_positions(const std::vector<float>& p) {
  if (p.size() != x_.size()) throw_error("ClothSim::set_positions", "size mismatch");
  x_ = p;
}

void ClothSim::zero_velocities() { std::fill(v_.begin(), v_.end(), 0.f); }

void ClothSim::set_body(const std::vector<float>& positions, const std::vector<int32_t>& faces) {
  body_faces_ = faces;
  body0_ = positions;
  body1_ = positions;
  body_moved_ = true;
}

void ClothSim::find_contacts() {
  const int nv = static_cast<int>(w_.size());
  contact_tri_.assign(nv, -1);
  contact_bary_.resize(3 * static_cast<size_t>(nv));
  contact_n_.resize(3 * static_cast<size_t>(nv));
  if (body_faces_.empty()) return;
  // Rebuild the body grid when the body moved or the cloth left the region it covers.
  float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
  for (int i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], x_[3 * i + k]);
      hi[k] = std::max(hi[k], x_[3 * i + k]);
    }
  bool inside = true;
  for (int k = 0; k < 3; ++k) inside = inside && lo[k] >= roi_lo_[k] && hi[k] <= roi_hi_[k];
  if (body_moved_ || !inside) {
    const float margin = 0.08f;
    for (int k = 0; k < 3; ++k) {
      roi_lo_[k] = lo[k] - margin;
      roi_hi_[k] = hi[k] + margin;
    }
    collider_.build(body1_.data(), static_cast<int>(body1_.size() / 3), body_faces_, params_.search_radius, roi_lo_,
                    roi_hi_);
    body_moved_ = false;
  }
  at::parallel_for(0, nv, 512, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      SurfaceHit hit;
      if (!collider_.closest(&x_[3 * i], hit)) continue;
      contact_tri_[i] = hit.tri;
      std::copy(hit.bary, hit.bary + 3, &contact_bary_[3 * i]);
      std::copy(hit.normal, hit.normal + 3, &contact_n_[3 * i]);
    }
  });
}

void ClothSim::solve_distance(const std::vector<int32_t>& pairs, const std::vector<float>& rest, float compliance,
                              float dt, float upper) {
  const float at = compliance / (dt * dt);
  const size_t n = rest.size();
  float* p = p_.data();
  const float* w = w_.data();
  for (size_t c = 0; c < n; ++c) {
    const int i = pairs[2 * c], j = pairs[2 * c + 1];
    const float wsum = w[i] + w[j];
    if (wsum <= 0) continue;
    float d0 = p[3 * i] - p[3 * j], d1 = p[3 * i + 1] - p[3 * j + 1], d2 = p[3 * i + 2] - p[3 * j + 2];
    float len = std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    if (len < 1e-9f) continue;
    float C = len - rest[c];
    if (upper > 0) {
      C = len - upper * rest[c];
      if (C <= 0) continue;
    }
    float dl = -C / (wsum + at);
    float s = dl / len;
    p[3 * i] += w[i] * s * d0;
    p[3 * i + 1] += w[i] * s * d1;
    p[3 * i + 2] += w[i] * s * d2;
    p[3 * j] -= w[j] * s * d0;
    p[3 * j + 1] -= w[j] * s * d1;
    p[3 * j + 2] -= w[j] * s * d2;
  }
}

void ClothSim::solve_contacts(float alpha, float alpha_prev, bool friction) {
  const int nv = static_cast<int>(w_.size());
  const float mu = params_.friction;
  for (int i = 0; i < nv; ++i) {
    const int t = contact_tri_[i];
    if (t < 0 || w_[i] == 0) continue;
    const int* f = &body_faces_[3 * t];
    const float* bary = &contact_bary_[3 * i];
    const float* n = &contact_n_[3 * i];
    float c[3], cprev[3];
    for (int k = 0; k < 3; ++k) {
      float c0 = 0, c1 = 0;
      for (int m = 0; m < 3; ++m) {
        c0 += bary[m] * body0_[3 * f[m] + k];
        c1 += bary[m] * body1_[3 * f[m] + k];
      }
      c[k] = c0 + alpha * (c1 - c0);
      cprev[k] = c0 + alpha_prev * (c1 - c0);
    }
    float* p = &p_[3 * i];
    const float thick = params_.thickness + extra_thick_[i];
    float d = (p[0] - c[0]) * n[0] + (p[1] - c[1]) * n[1] + (p[2] - c[2]) * n[2] - thick;
    if (d >= 0) continue;
    for (int k = 0; k < 3; ++k) p[k] -= d * n[k];
    if (!friction || mu <= 0) continue;
    // Tangential motion relative to the body over this substep.
    float rel[3];
    for (int k = 0; k < 3; ++k) rel[k] = (p[k] - x_[3 * i + k]) - (c[k] - cprev[k]);
    float rn = rel[0] * n[0] + rel[1] * n[1] + rel[2] * n[2];
    float tan[3] = {rel[0] - rn * n[0], rel[1] - rn * n[1], rel[2] - rn * n[2]};
    float tl = std::sqrt(tan[0] * tan[0] + tan[1] * tan[1] + tan[2] * tan[2]);
    if (tl < 1e-12f) continue;
    float s = std::min(1.0f, mu * (-d) / tl);
    for (int k = 0; k < 3; ++k) p[k] -= s * tan[k];
  }
}

void ClothSim::step(const std::vector<float>* body_next) {
  if (body_next) {
    if (body_next->size() != body0_.size()) throw_error("ClothSim::step", "body vertex count changed");
    body0_ = body1_;
    body1_ = *body_next;
    body_moved_ = true;
  } else {
    body0_ = body1_;
  }
  find_contacts();
  const int nsub = std::max(1, params_.substeps);
  const float dt = 1.0f / (params_.fps * nsub);
  const int nv = static_cast<int>(w_.size());
  const float vmax = params_.max_velocity;
  const float damp = std::max(0.0f, 1.0f - params_.damping * dt);
  for (int s = 0; s < nsub; ++s) {
    const float alpha = static_cast<float>(s + 1) / nsub, alpha_prev = static_cast<float>(s) / nsub;
    for (int i = 0; i < nv; ++i) {
      float* v = &v_[3 * i];
      if (w_[i] == 0) {
        v[0] = v[1] = v[2] = 0;
      } else {
        v[1] -= params_.gravity * dt;
        float sp = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (sp > vmax) {
          float r = vmax / sp;
          v[0] *= r;
          v[1] *= r;
          v[2] *= r;
        }
      }
      for (int k = 0; k < 3; ++k) p_[3 * i + k] = x_[3 * i + k] + dt * v[k];
    }
    solve_distance(edges_, rest_len_, params_.stretch_compliance, dt);
    solve_distance(bends_, bend_rest_, params_.bend_compliance, dt);
    place_attached(alpha);
    solve_long_range();
    solve_contacts(alpha, alpha_prev, true);
    for (size_t k = 0; k < x_.size(); ++k) {
      v_[k] = (p_[k] - x_[k]) / dt * damp;
      x_[k] = p_[k];
    }
  }
}

void ClothSim::relax(int iterations) {
  if (!body_faces_.empty()) body0_ = body1_;
  find_contacts();
  const float dt = 1.0f / (params_.fps * std::max(1, params_.substeps));
  for (int it = 0; it < iterations; ++it) {
    p_ = x_;
    solve_distance(edges_, rest_len_, 0.0f, dt);
    place_attached(1.0f);
    solve_long_range();
    solve_contacts(1.0f, 1.0f, false);
    x_ = p_;
  }
  zero_velocities();
}

constexpr float kStrainTolerance = 0.005f;

float ClothSim::limit_strain(float max_strain, int iterations) {
  if (!body_faces_.empty()) body0_ = body1_;
  find_contacts();
  const float upper = 1.0f + std::max(0.0f, max_strain);
  // Projection puts an edge at exactly the limit, and its neighbours' moves put
  // it a rounding error above: converged = within a small tolerance of the limit.
  const float accept = max_strain + kStrainTolerance;
  // Phase 1: strain sweeps interleaved with collision projection.
  p_ = x_;
  for (int it = 0; it < iterations; ++it) {
    solve_distance(edges_, rest_len_, 0.0f, 1.0f, upper);
    solve_contacts(1.0f, 1.0f, false);
    solve_distance(edges_, rest_len_, 0.0f, 1.0f, upper);
    if (it % 8 == 7) {
      x_ = p_;
      if (max_stretch() <= accept) break;
    }
  }
  x_ = p_;
  // Phase 2: where the body holds cloth stretched (a fold pinched between two
  // body parts), strain wins over collision: a few millimetres of local
  // penetration instead of a torn-looking edge.
  // Gauss-Seidel on inequalities alone always converges; slow cases (a long
  // stretched band) get up to 8x the sweeps, checked every 8.
  for (int it = 0; it < 8 * iterations && max_stretch() > accept; it += 8) {
    p_ = x_;
    for (int k = 0; k < 8; ++k) solve_distance(edges_, rest_len_, 0.0f, 1.0f, upper);
    x_ = p_;
  }
  zero_velocities();
  return max_stretch();
}

double ClothSim::kinetic_energy() const {
  double e = 0;
  for (size_t i = 0; i < mass_.size(); ++i)
    e += 0.5 * mass_[i] * (v_[3 * i] * v_[3 * i] + v_[3 * i + 1] * v_[3 * i + 1] + v_[3 * i + 2] * v_[3 * i + 2]);
  return e;
}

double ClothSim::potential_energy() const {
  double e = 0;
  for (size_t i = 0; i < mass_.size(); ++i) e += mass_[i] * params_.gravity * x_[3 * i + 1];
  return e;
}

float ClothSim::max_stretch() const {
  float m = 0;
  for (size_t c = 0; c < rest_len_.size(); ++c) {
    const int i = edges_[2 * c], j = edges_[2 * c + 1];
    float d0 = x_[3 * i] - x_[3 * j], d1 = x_[3 * i + 1] - x_[3 * j + 1], d2 = x_[3 * i + 2] - x_[3 * j + 2];
    float len = std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    if (rest_len_[c] > 0) m = std::max(m, len / rest_len_[c] - 1.0f);
  }
  return m;
}

}  // namespace pd
