#include "core/body/make_body.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "core/body/marching_cubes.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"
#include "core/util/job.h"
#include "core/util/log.h"

namespace pd {

MakeBodyOptions MakeBodyOptions::from_json_file(const std::string& path) {
  MakeBodyOptions o;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    throw_error(path, std::string("invalid JSON: ") + e.what());
  }
  check_config_version(j, path);
  try {
    if (j.contains("seed")) o.seed = j["seed"].get<uint64_t>();
    if (j.contains("voxel")) o.voxel = j["voxel"].get<double>();
    if (j.contains("shape_samples")) o.shape_samples = j["shape_samples"].get<int>();
    if (j.contains("num_betas")) o.num_betas = j["num_betas"].get<int>();
    if (j.contains("relax_iterations")) o.relax_iterations = j["relax_iterations"].get<int>();
    if (j.contains("weight_smoothing")) o.weight_smoothing = j["weight_smoothing"].get<int>();
    if (j.contains("height")) o.height = j["height"].get<double>();
  } catch (const nlohmann::json::exception& e) {
    throw_error(path, std::string("bad field type: ") + e.what());
  }
  return o;
}

namespace {

// ---- small vector maths ------------------------------------------------------

struct V3 {
  double x = 0, y = 0, z = 0;
  V3() = default;
  V3(double a, double b, double c) : x(a), y(b), z(c) {}
  V3 operator+(const V3& o) const { return {x + o.x, y + o.y, z + o.z}; }
  V3 operator-(const V3& o) const { return {x - o.x, y - o.y, z - o.z}; }
  V3 operator*(double s) const { return {x * s, y * s, z * s}; }
  V3& operator+=(const V3& o) { x += o.x; y += o.y; z += o.z; return *this; }
  double dot(const V3& o) const { return x * o.x + y * o.y + z * o.z; }
  double norm() const { return std::sqrt(dot(*this)); }
  V3 mul(const V3& o) const { return {x * o.x, y * o.y, z * o.z}; }
  V3 div(const V3& o) const { return {x / o.x, y / o.y, z / o.z}; }
};
V3 lerp(const V3& a, const V3& b, double t) { return a + (b - a) * t; }

// Deterministic random numbers (splitmix64 + Box-Muller), same on every platform.
struct Rng {
  uint64_t s;
  explicit Rng(uint64_t seed) : s(seed * 0xD1B54A32D192ED03ull + 0x8CB92BA72F3D8DD7ull) {}
  uint64_t next() {
    uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }
  double normal() {
    double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }
};

// ---- body proportions -> skeleton -> implicit primitives ---------------------

struct ShapeParams {
  double height = 1.70;
  double girth = 1.0;     // all radii
  double chest = 1.0;     // ribcage width/depth
  double waist = 1.0;
  double hips = 1.0;      // pelvis and buttocks width
  double arm = 1.0;       // arm length
  double leg = 1.0;       // leg length (share of the height)
  double shoulder = 1.0;  // shoulder width
  double fem = 0.0;       // -1 male ... +1 female
};

struct Skeleton {
  std::array<V3, kNumJoints> j;    // joint positions
  std::array<V3, kNumJoints> end;  // end of the bone each joint rotates
};

Skeleton make_skeleton(const ShapeParams& p) {
  const double H = p.height;
  const double hip_frac = 0.530;
  const double hip_y = hip_frac * H * p.leg;
  auto Y = [&](double frac) {  // height fraction -> metres above the floor
    if (frac <= hip_frac) return frac / hip_frac * hip_y;
    return hip_y + (frac - hip_frac) / (1.0 - hip_frac) * (H - hip_y);
  };
  const double sw = 0.100 * H * p.shoulder * (1.0 - 0.05 * p.fem);
  const double hw = 0.052 * H * p.hips * (1.0 + 0.04 * p.fem);
  const double ua = 0.186 * H * p.arm, fa = 0.146 * H * p.arm, hand = 0.108 * H * p.arm;
  const double u = H / 1.70;
  Skeleton s;
  auto& J = s.j;
  J[0] = {0, Y(0.577), -0.006 * u};
  J[3] = {0, Y(0.627), -0.014 * u};
  J[6] = {0, Y(0.688), -0.012 * u};
  J[9] = {0, Y(0.748), -0.010 * u};
  J[12] = {0, Y(0.842), -0.020 * u};
  J[15] = {0, Y(0.884), 0.002 * u};
  for (int side = 0; side < 2; ++side) {
    const double sx = side == 0 ? 1.0 : -1.0;
    const int o = side;  // left joints are odd-or-first in each SMPL pair
    J[1 + o] = {sx * hw, Y(0.530), 0.000};
    J[4 + o] = {sx * 0.049 * H * p.hips, Y(0.285), 0.004 * u};
    J[7 + o] = {sx * 0.047 * H * p.hips, Y(0.040), -0.018 * u};
    J[10 + o] = {sx * 0.050 * H * p.hips, 0.012 * H, 0.072 * H};
    J[13 + o] = {sx * 0.040 * H * p.shoulder, Y(0.818), -0.016 * u};
    J[16 + o] = {sx * sw, Y(0.808), -0.014 * u};
    J[18 + o] = {sx * (sw + ua), Y(0.808), -0.018 * u};
    J[20 + o] = {sx * (sw + ua + fa), Y(0.808), -0.012 * u};
    J[22 + o] = {sx * (sw + ua + fa + 0.050 * H * p.arm), Y(0.808), -0.010 * u};
    s.end[1 + o] = J[4 + o];
    s.end[4 + o] = J[7 + o];
    s.end[7 + o] = J[10 + o];
    s.end[10 + o] = J[10 + o] + V3(0, 0, 0.045 * H);
    s.end[13 + o] = J[16 + o];
    s.end[16 + o] = J[18 + o];
    s.end[18 + o] = J[20 + o];
    s.end[20 + o] = J[22 + o];
    s.end[22 + o] = {sx * (sw + ua + fa + hand), J[22 + o].y, J[22 + o].z};
  }
  s.end[0] = J[3];
  s.end[3] = J[6];
  s.end[6] = J[9];
  s.end[9] = J[12];
  s.end[12] = J[15];
  s.end[15] = {0, H, J[15].z};
  // Pelvis at the origin (floor at about -0.58 H).
  V3 shift = J[0];
  for (int k = 0; k < kNumJoints; ++k) {
    J[k] = J[k] - shift;
    s.end[k] = s.end[k] - shift;
  }
  return s;
}

struct Prim {
  enum Kind { Ellipsoid, Cone } kind;
  V3 a, b;          // ellipsoid: centre, radii; cone: end points
  double ra = 0, rb = 0;
  double k = 0.03;  // smooth-union radius with what came before
  int owner = -1;   // joint whose bone it belongs to; -1 = the spine chain decides
};

double sd_ellipsoid(const V3& p, const V3& c, const V3& r) {
  V3 q = p - c;
  double k0 = q.div(r).norm();
  double k1 = q.div(r.mul(r)).norm();
  if (k1 < 1e-12) return -std::min(r.x, std::min(r.y, r.z));
  return k0 * (k0 - 1.0) / k1;
}

// Tapered capsule: hull of spheres (a, ra) and (b, rb).
double sd_cone(const V3& p, const V3& a, const V3& b, double ra, double rb) {
  V3 ab = b - a;
  double L = ab.norm();
  V3 u = ab * (1.0 / L);
  V3 ap = p - a;
  double x = ap.dot(u);
  double y = std::sqrt(std::max(0.0, ap.dot(ap) - x * x));
  double s = (ra - rb) / L;
  if (std::fabs(s) >= 1.0) return std::min(ap.norm() - ra, (p - b).norm() - rb);
  double c = std::sqrt(1.0 - s * s);
  // Tangent line direction t = (c, -s), normal n = (s, c) in the (x, y) half-plane.
  double along = x * c - y * s;
  if (along < 0) return std::sqrt(x * x + y * y) - ra;
  double along_b = (x - L) * c - y * s;
  if (along_b > 0) return std::sqrt((x - L) * (x - L) + y * y) - rb;
  return x * s + y * c - ra;
}

double prim_sd(const Prim& q, const V3& p) {
  return q.kind == Prim::Ellipsoid ? sd_ellipsoid(p, q.a, q.b) : sd_cone(p, q.a, q.b, q.ra, q.rb);
}

double smin(double a, double b, double k) {
  if (k <= 0) return std::min(a, b);
  double h = std::max(k - std::fabs(a - b), 0.0) / k;
  return std::min(a, b) - h * h * k * 0.25;
}

// The implicit body of one set of proportions: skeleton and primitives (not pd::Body).
struct ImplicitBody {
  ShapeParams params;
  Skeleton sk;
  std::vector<Prim> prims;

  double eval(const V3& p) const {
    double d = 1e9;
    for (const Prim& q : prims) d = smin(d, prim_sd(q, p), q.k);
    return d;
  }
  V3 grad(const V3& p) const {
    const double e = 1e-4;
    return V3(eval(p + V3(e, 0, 0)) - eval(p - V3(e, 0, 0)), eval(p + V3(0, e, 0)) - eval(p - V3(0, e, 0)),
              eval(p + V3(0, 0, e)) - eval(p - V3(0, 0, e))) *
           (0.5 / e);
  }
  // Moves p onto the zero level set along the gradient (Newton steps).
  V3 project(V3 p, int iters = 4) const {
    for (int i = 0; i < iters; ++i) {
      double f = eval(p);
      V3 g = grad(p);
      double g2 = g.dot(g);
      if (g2 < 1e-12) break;
      double step = std::clamp(f / g2, -0.05, 0.05);
      p = p - g * step;
      if (std::fabs(f) < 1e-7) break;
    }
    return p;
  }
};

ImplicitBody make_body(const ShapeParams& sp) {
  ImplicitBody B;
  B.params = sp;
  B.sk = make_skeleton(sp);
  const auto& J = B.sk.j;
  const auto& E = B.sk.end;
  const double u = sp.height / 1.70;
  const double g = sp.girth * u;
  const double fem = sp.fem;
  auto ell = [&](V3 c, V3 r, double k, int owner) { B.prims.push_back({Prim::Ellipsoid, c, r, 0, 0, k, owner}); };
  auto cone = [&](V3 a, V3 b, double ra, double rb, double k, int owner) {
    B.prims.push_back({Prim::Cone, a, b, ra, rb, k, owner});
  };
  // Torso: pelvis, abdomen, waist, ribcage, upper chest, along the spine joints.
  const V3 pel = J[0], sp1 = J[3], sp2 = J[6], sp3 = J[9], nk = J[12];
  const double ch = sp.chest, wa = sp.waist, hp = sp.hips;
  const double male = std::max(0.0, -fem), female = std::max(0.0, fem);
  ell(lerp(J[1], J[2], 0.5) + V3(0, 0.015 * u, -0.012 * u), V3(0.150 * g * hp * (1 + 0.06 * fem), 0.105 * g, 0.100 * g * hp), 0.0, -1);
  ell(lerp(pel, sp1, 0.6) + V3(0, 0, 0.004 * u), V3(0.140 * g * hp, 0.095 * g, 0.098 * g * wa), 0.06 * u, -1);
  ell(lerp(sp1, sp2, 0.55) + V3(0, 0, 0.004 * u), V3(0.128 * g * wa * (1 - 0.06 * fem), 0.10 * g, 0.092 * g * wa), 0.06 * u, -1);
  ell(lerp(sp2, sp3, 0.7) + V3(0, 0, 0.012 * u), V3(0.145 * g * ch * (1 + 0.04 * male), 0.135 * g, 0.102 * g * ch), 0.06 * u, -1);
  ell(lerp(sp3, nk, 0.45) + V3(0, 0, -0.002 * u), V3(0.150 * g * ch * sp.shoulder * (1 + 0.06 * male - 0.05 * female), 0.080 * g, 0.090 * g * ch), 0.05 * u, -1);
  // Buttocks and chest detail.
  for (int side = 0; side < 2; ++side) {
    double sx = side == 0 ? 1 : -1;
    ell(V3(sx * 0.062 * u * hp, J[1].y - 0.010 * u, -0.048 * u), V3(0.078 * g * hp, 0.092 * g, 0.072 * g * hp), 0.05 * u, 0);
    if (female > 0.05)
      ell(V3(sx * 0.078 * u * ch, lerp(sp2, sp3, 0.85).y, 0.072 * u * ch), V3(0.058, 0.054, 0.048) * (g * (0.4 + 0.6 * female)), 0.04 * u, 9);
    else
      ell(V3(sx * 0.075 * u * ch, lerp(sp2, sp3, 0.95).y, 0.055 * u * ch), V3(0.070 * g, 0.055 * g, 0.040 * g) * ch, 0.05 * u, 9);
  }
  // Shoulders: a bar from collar to shoulder on each side.
  for (int side = 0; side < 2; ++side) {
    int o = side;
    cone(J[13 + o] + V3(0, 0.012 * u, 0), J[16 + o] + V3(0, 0.010 * u, 0), 0.060 * g, 0.052 * g, 0.05 * u, 13 + o);
  }
  // Neck and head.
  cone(nk + V3(0, -0.02 * u, -0.004 * u), J[15] + V3(0, 0.03 * u, 0.004 * u), 0.056 * g, 0.051 * g, 0.04 * u, 12);
  const V3 hc = J[15] + V3(0, 0.093 * u, 0.012 * u);
  ell(hc, V3(0.077 * u, 0.104 * u, 0.094 * u), 0.035 * u, 15);
  ell(hc + V3(0, -0.070 * u, 0.030 * u), V3(0.056 * u, 0.050 * u, 0.062 * u), 0.04 * u, 15);
  ell(hc + V3(0, -0.025 * u, 0.093 * u), V3(0.011 * u, 0.022 * u, 0.016 * u), 0.012 * u, 15);
  for (int side = 0; side < 2; ++side) {
    double sx = side == 0 ? 1 : -1;
    ell(hc + V3(sx * 0.076 * u, -0.012 * u, -0.005 * u), V3(0.010 * u, 0.030 * u, 0.019 * u), 0.010 * u, 15);
  }
  // Arms and hands (T-pose, along +-X; palms down).
  for (int side = 0; side < 2; ++side) {
    int o = side;
    double sx = side == 0 ? 1 : -1;
    const V3 sh = J[16 + o], el = J[18 + o], wr = J[20 + o];
    ell(sh + V3(sx * 0.035 * u, 0.004 * u, 0), V3(0.072 * g, 0.058 * g, 0.058 * g), 0.04 * u, 16 + o);
    cone(sh, el, 0.050 * g, 0.037 * g, 0.03 * u, 16 + o);
    cone(el, wr, 0.037 * g, 0.026 * g, 0.015 * u, 18 + o);
    ell(lerp(el, wr, 0.28) + V3(0, 0.004 * u, 0), V3(0.070 * u, 0.039 * g, 0.043 * g), 0.03 * u, 18 + o);
    const double hl = (E[22 + o] - wr).norm();
    ell(wr + V3(sx * 0.42 * hl, -0.002 * u, 0.002 * u), V3(0.052 * u * sp.arm, 0.017 * g, 0.043 * u), 0.02 * u, 20 + o);
    ell(wr + V3(sx * 0.76 * hl, -0.004 * u, 0.000), V3(0.055 * u * sp.arm, 0.012 * g, 0.040 * u), 0.025 * u, 22 + o);
    cone(wr + V3(sx * 0.18 * hl, -0.006 * u, 0.030 * u), wr + V3(sx * 0.50 * hl, -0.010 * u, 0.058 * u), 0.014 * g, 0.010 * g, 0.015 * u, 20 + o);
  }
  // Legs and feet.
  for (int side = 0; side < 2; ++side) {
    int o = side;
    double sx = side == 0 ? 1 : -1;
    const V3 hip = J[1 + o], kn = J[4 + o], an = J[7 + o], ft = J[10 + o];
    cone(hip + V3(sx * 0.006 * u, 0.01 * u, -0.004 * u), kn, 0.086 * g * (1 + 0.05 * female), 0.052 * g, 0.05 * u, 1 + o);
    ell(lerp(hip, kn, 0.3) + V3(sx * 0.006 * u, 0, 0.004 * u), V3(0.078 * g * (1 + 0.04 * female), 0.13 * u, 0.080 * g), 0.04 * u, 1 + o);
    cone(kn, an, 0.050 * g, 0.032 * g, 0.025 * u, 4 + o);
    ell(lerp(kn, an, 0.30) + V3(sx * 0.002 * u, 0, -0.018 * u), V3(0.050 * g, 0.105 * u, 0.052 * g), 0.035 * u, 4 + o);
    const double floor_y = an.y - 0.040 * sp.height * sp.leg;
    ell(V3(an.x, floor_y + 0.040 * u, an.z - 0.030 * u), V3(0.034 * g, 0.040 * u, 0.043 * u), 0.02 * u, 7 + o);
    ell(V3(an.x + sx * 0.003 * u, floor_y + 0.045 * u, (an.z + ft.z) * 0.5), V3(0.041 * g, 0.040 * u, 0.090 * u), 0.03 * u, 7 + o);
    ell(V3(ft.x + sx * 0.002 * u, floor_y + 0.025 * u, ft.z + 0.030 * u), V3(0.045 * g, 0.025 * u, 0.054 * u), 0.02 * u, 10 + o);
  }
  return B;
}

// ---- mesh helpers -------------------------------------------------------------

std::vector<std::vector<int>> neighbours(const TriMesh& m) {
  std::vector<std::vector<int>> nb(m.vertices.size());
  for (const auto& f : m.faces)
    for (int k = 0; k < 3; ++k) {
      nb[f[k]].push_back(f[(k + 1) % 3]);
      nb[f[k]].push_back(f[(k + 2) % 3]);
    }
  for (auto& n : nb) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  return nb;
}

// Tangential relaxation (uniform Laplacian without its normal part), then
// projection back onto the implicit surface.
void relax_on_surface(TriMesh& m, const ImplicitBody& body, int iters) {
  auto nb = neighbours(m);
  const size_t n = m.vertices.size();
  std::vector<V3> p(n), q(n);
  for (size_t i = 0; i < n; ++i) p[i] = {m.vertices[i][0], m.vertices[i][1], m.vertices[i][2]};
  for (int it = 0; it < iters; ++it) {
#pragma omp parallel for schedule(static)
    for (long i = 0; i < static_cast<long>(n); ++i) {
      V3 c;
      for (int j : nb[i]) c += p[j];
      c = c * (1.0 / std::max<size_t>(1, nb[i].size()));
      V3 d = c - p[i];
      V3 g = body.grad(p[i]);
      double gl = g.norm();
      if (gl > 1e-9) {
        g = g * (1.0 / gl);
        d = d - g * d.dot(g);
      }
      q[i] = body.project(p[i] + d * 0.6, 3);
    }
    std::swap(p, q);
  }
  for (size_t i = 0; i < n; ++i) m.vertices[i] = {p[i].x, p[i].y, p[i].z};
}

double dist_to_segment(const V3& p, const V3& a, const V3& b) {
  V3 ab = b - a;
  double t = std::clamp((p - a).dot(ab) / std::max(ab.dot(ab), 1e-12), 0.0, 1.0);
  return (p - (a + ab * t)).norm();
}

// Symmetric eigen-decomposition by cyclic Jacobi (A: n x n row-major, destroyed).
void jacobi_eigen(std::vector<double>& A, int n, std::vector<double>& evals, std::vector<double>& evecs) {
  evecs.assign(static_cast<size_t>(n) * n, 0.0);
  for (int i = 0; i < n; ++i) evecs[static_cast<size_t>(i) * n + i] = 1.0;
  auto a = [&](int i, int j) -> double& { return A[static_cast<size_t>(i) * n + j]; };
  for (int sweep = 0; sweep < 60; ++sweep) {
    double off = 0, diag = 0;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) (i == j ? diag : off) += a(i, j) * a(i, j);
    if (off <= 1e-22 * diag) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        double apq = a(p, q);
        if (std::fabs(apq) < 1e-300) continue;
        double theta = (a(q, q) - a(p, p)) / (2 * apq);
        double t = (theta >= 0 ? 1.0 : -1.0) / (std::fabs(theta) + std::sqrt(theta * theta + 1));
        double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < n; ++k) {
          double akp = a(k, p), akq = a(k, q);
          a(k, p) = c * akp - s * akq;
          a(k, q) = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {
          double apk = a(p, k), aqk = a(q, k);
          a(p, k) = c * apk - s * aqk;
          a(q, k) = s * apk + c * aqk;
        }
        for (int k = 0; k < n; ++k) {
          double vkp = evecs[static_cast<size_t>(k) * n + p], vkq = evecs[static_cast<size_t>(k) * n + q];
          evecs[static_cast<size_t>(k) * n + p] = c * vkp - s * vkq;
          evecs[static_cast<size_t>(k) * n + q] = s * vkp + c * vkq;
        }
      }
  }
  evals.resize(n);
  for (int i = 0; i < n; ++i) evals[i] = a(i, i);
}

// Solves the dense system M x = r (n x n, row-major) by Gaussian elimination with partial pivoting.
std::vector<double> solve_dense(std::vector<double> M, std::vector<double> r, int n) {
  for (int c = 0; c < n; ++c) {
    int piv = c;
    for (int i = c + 1; i < n; ++i)
      if (std::fabs(M[static_cast<size_t>(i) * n + c]) > std::fabs(M[static_cast<size_t>(piv) * n + c])) piv = i;
    if (piv != c) {
      for (int k = 0; k < n; ++k) std::swap(M[static_cast<size_t>(c) * n + k], M[static_cast<size_t>(piv) * n + k]);
      std::swap(r[c], r[piv]);
    }
    double d = M[static_cast<size_t>(c) * n + c];
    if (std::fabs(d) < 1e-300) continue;
    for (int i = c + 1; i < n; ++i) {
      double f = M[static_cast<size_t>(i) * n + c] / d;
      if (f == 0) continue;
      for (int k = c; k < n; ++k) M[static_cast<size_t>(i) * n + k] -= f * M[static_cast<size_t>(c) * n + k];
      r[i] -= f * r[c];
    }
  }
  std::vector<double> x(n, 0.0);
  for (int i = n - 1; i >= 0; --i) {
    double s = r[i];
    for (int k = i + 1; k < n; ++k) s -= M[static_cast<size_t>(i) * n + k] * x[k];
    double d = M[static_cast<size_t>(i) * n + i];
    x[i] = std::fabs(d) < 1e-300 ? 0.0 : s / d;
  }
  return x;
}

}  // namespace

BodyModel make_default_body(const MakeBodyOptions& opt, JobContext* ctx) {
  if (opt.voxel < 0.004 || opt.voxel > 0.05) throw_error("make-body: voxel", "expected 0.004 .. 0.05 m");
  if (opt.num_betas < 1 || opt.num_betas > 64) throw_error("make-body: num_betas", "expected 1 .. 64");
  if (opt.shape_samples < opt.num_betas + 2)
    throw_error("make-body: shape_samples", "expected at least num_betas + 2");
  const int steps = 6;
  auto report = [&](int step, const std::string& what) {
    if (ctx) {
      ctx->check_cancelled();
      ctx->report(step, steps, 0.0, what);
    }
    log_debug("make-body: ", what);
  };

  // 1. Template body and its surface.
  report(0, "polygonising");
  ShapeParams mean;
  mean.height = opt.height;
  ImplicitBody body = make_body(mean);
  V3 lo(1e9, 1e9, 1e9), hi(-1e9, -1e9, -1e9);
  for (const Prim& q : body.prims) {
    V3 c0, c1;
    if (q.kind == Prim::Ellipsoid) {
      c0 = q.a - q.b;
      c1 = q.a + q.b;
    } else {
      double r = std::max(q.ra, q.rb);
      c0 = V3(std::min(q.a.x, q.b.x) - r, std::min(q.a.y, q.b.y) - r, std::min(q.a.z, q.b.z) - r);
      c1 = V3(std::max(q.a.x, q.b.x) + r, std::max(q.a.y, q.b.y) + r, std::max(q.a.z, q.b.z) + r);
    }
    lo = V3(std::min(lo.x, c0.x), std::min(lo.y, c0.y), std::min(lo.z, c0.z));
    hi = V3(std::max(hi.x, c1.x), std::max(hi.y, c1.y), std::max(hi.z, c1.z));
  }
  const double h = opt.voxel, pad = 3 * h;
  lo = lo - V3(pad, pad, pad);
  hi = hi + V3(pad, pad, pad);
  // Grid symmetric about x = 0 so the mesh is mirror-symmetric like the body.
  {
    const int half = static_cast<int>(std::ceil(std::max(-lo.x, hi.x) / h));
    lo.x = -half * h;
    hi.x = half * h;
  }
  const int nx = static_cast<int>(std::lround((hi.x - lo.x) / h)) + 1;
  const int ny = static_cast<int>(std::ceil((hi.y - lo.y) / h)) + 1;
  const int nz = static_cast<int>(std::ceil((hi.z - lo.z) / h)) + 1;
  std::vector<float> field(static_cast<size_t>(nx) * ny * nz);
#pragma omp parallel for schedule(dynamic, 1)
  for (int z = 0; z < nz; ++z)
    for (int y = 0; y < ny; ++y)
      for (int x = 0; x < nx; ++x)
        field[x + static_cast<size_t>(nx) * (y + static_cast<size_t>(ny) * z)] =
            static_cast<float>(body.eval(V3(lo.x + h * x, lo.y + h * y, lo.z + h * z)));
  TriMesh mesh = marching_cubes(field, nx, ny, nz, {lo.x, lo.y, lo.z}, h);
  field.clear();
  field.shrink_to_fit();
  if (!is_watertight(mesh.faces, static_cast<int>(mesh.vertices.size())))
    throw_error("make-body", "marching cubes produced a mesh that is not watertight");
  report(1, "relaxing the surface");
  relax_on_surface(mesh, body, opt.relax_iterations);
  const int V = static_cast<int>(mesh.vertices.size());
  std::vector<V3> X(V);
  for (int i = 0; i < V; ++i) X[i] = {mesh.vertices[i][0], mesh.vertices[i][1], mesh.vertices[i][2]};
  auto nb = neighbours(mesh);

  // 2. Skinning weights: the bone region of each vertex, diffused over the mesh.
  report(2, "skinning weights");
  std::vector<int> label(V);
  const int spine[4] = {0, 3, 6, 9};
#pragma omp parallel for schedule(static)
  for (int i = 0; i < V; ++i) {
    double best = 1e9;
    int owner = -1;
    for (const Prim& q : body.prims) {
      double d = prim_sd(q, X[i]);
      if (d < best) best = d, owner = q.owner;
    }
    if (owner < 0) {
      double bd = 1e9;
      for (int j : spine) {
        double d = dist_to_segment(X[i], body.sk.j[j], body.sk.end[j]);
        if (d < bd) bd = d, owner = j;
      }
    }
    label[i] = owner;
  }
  std::vector<double> W(static_cast<size_t>(V) * kNumJoints, 0.0), W2(W.size());
  for (int i = 0; i < V; ++i) W[static_cast<size_t>(i) * kNumJoints + label[i]] = 1.0;
  for (int it = 0; it < opt.weight_smoothing; ++it) {
#pragma omp parallel for schedule(static)
    for (int i = 0; i < V; ++i) {
      double* out = &W2[static_cast<size_t>(i) * kNumJoints];
      const double* self = &W[static_cast<size_t>(i) * kNumJoints];
      double inv = 1.0 / std::max<size_t>(1, nb[i].size());
      for (int j = 0; j < kNumJoints; ++j) out[j] = 0.5 * self[j];
      for (int n : nb[i]) {
        const double* o = &W[static_cast<size_t>(n) * kNumJoints];
        for (int j = 0; j < kNumJoints; ++j) out[j] += 0.5 * inv * o[j];
      }
    }
    std::swap(W, W2);
  }
  for (int i = 0; i < V; ++i) {
    double* w = &W[static_cast<size_t>(i) * kNumJoints];
    double s = 0;
    for (int j = 0; j < kNumJoints; ++j) {
      if (w[j] < 2e-3) w[j] = 0;
      s += w[j];
    }
    for (int j = 0; j < kNumJoints; ++j) w[j] /= s;
  }

  // 3. Shape space: generated proportions, template projected onto each body.
  report(3, "shape samples");
  Rng rng(opt.seed);
  const int K = opt.shape_samples;
  std::vector<ShapeParams> samples(K);
  for (int s = 0; s < K; ++s) {
    ShapeParams p;
    p.height = opt.height * (1.0 + 0.05 * rng.normal());
    p.girth = 1.0 + 0.09 * rng.normal();
    p.chest = 1.0 + 0.05 * rng.normal();
    p.waist = 1.0 + 0.09 * rng.normal();
    p.hips = 1.0 + 0.05 * rng.normal();
    p.arm = 1.0 + 0.035 * rng.normal();
    p.leg = 1.0 + 0.03 * rng.normal();
    p.shoulder = 1.0 + 0.05 * rng.normal();
    p.fem = 2.0 * rng.uniform() - 1.0;
    p.girth = std::clamp(p.girth, 0.75, 1.3);
    p.waist = std::clamp(p.waist, 0.75, 1.3);
    samples[s] = p;
  }
  std::vector<std::vector<V3>> shapes(K, std::vector<V3>(V));
  std::vector<std::array<V3, kNumJoints>> sample_joints(K);
  for (int s = 0; s < K; ++s) {
    ImplicitBody bs = make_body(samples[s]);
    sample_joints[s] = bs.sk.j;
    // Per bone: translation of its joint plus stretch along the bone.
#pragma omp parallel for schedule(static)
    for (int i = 0; i < V; ++i) {
      V3 x = X[i], moved;
      const double* w = &W[static_cast<size_t>(i) * kNumJoints];
      for (int j = 0; j < kNumJoints; ++j) {
        if (w[j] == 0) continue;
        V3 a = body.sk.j[j], b = body.sk.end[j];
        V3 a2 = bs.sk.j[j], b2 = bs.sk.end[j];
        V3 ab = b - a, ab2 = b2 - a2;
        double L = ab.norm(), L2 = ab2.norm();
        V3 uu = ab * (1.0 / L), u2 = ab2 * (1.0 / L2);
        double t = (x - a).dot(uu);
        V3 perp = (x - a) - uu * t;
        moved += (a2 + u2 * (t * L2 / L) + perp) * w[j];
      }
      shapes[s][i] = bs.project(moved, 6);
    }
    if (ctx) ctx->check_cancelled();
  }
  // PCA of the displacements: betas with unit variance over the samples.
  report(4, "shape PCA");
  const int B = opt.num_betas;
  std::vector<double> mean_d(static_cast<size_t>(V) * 3, 0.0);
  for (int s = 0; s < K; ++s)
    for (int i = 0; i < V; ++i) {
      V3 d = shapes[s][i] - X[i];
      mean_d[3 * i] += d.x / K;
      mean_d[3 * i + 1] += d.y / K;
      mean_d[3 * i + 2] += d.z / K;
    }
  auto centred = [&](int s, int c) {  // component c of sample s's centred displacement
    int i = c / 3, k = c % 3;
    V3 d = shapes[s][i] - X[i];
    double v = k == 0 ? d.x : (k == 1 ? d.y : d.z);
    return v - mean_d[c];
  };
  std::vector<double> D(static_cast<size_t>(K) * V * 3);
  for (int s = 0; s < K; ++s)
    for (int c = 0; c < 3 * V; ++c) D[static_cast<size_t>(s) * 3 * V + c] = centred(s, c);
  std::vector<double> G(static_cast<size_t>(K) * K);
  for (int a = 0; a < K; ++a)
    for (int b = a; b < K; ++b) {
      double acc = 0;
      const double* da = &D[static_cast<size_t>(a) * 3 * V];
      const double* db = &D[static_cast<size_t>(b) * 3 * V];
      for (int c = 0; c < 3 * V; ++c) acc += da[c] * db[c];
      G[static_cast<size_t>(a) * K + b] = G[static_cast<size_t>(b) * K + a] = acc;
    }
  std::vector<double> evals, evecs;
  jacobi_eigen(G, K, evals, evecs);
  std::vector<int> order(K);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return evals[a] > evals[b]; });
  std::vector<double> SD(static_cast<size_t>(V) * 3 * B, 0.0);  // (V*3, B)
  for (int bi = 0; bi < B; ++bi) {
    int e = order[bi];
    // Component = D^T u / sqrt(K): one unit of beta = one standard deviation.
    std::vector<double> comp(static_cast<size_t>(V) * 3, 0.0);
    for (int s = 0; s < K; ++s) {
      double us = evecs[static_cast<size_t>(s) * K + e] / std::sqrt(static_cast<double>(K));
      const double* ds = &D[static_cast<size_t>(s) * 3 * V];
      for (int c = 0; c < 3 * V; ++c) comp[c] += us * ds[c];
    }
    // Sign: the largest displacement is positive (independent of the eigen-solver).
    int arg = 0;
    for (int c = 0; c < 3 * V; ++c)
      if (std::fabs(comp[c]) > std::fabs(comp[arg])) arg = c;
    double sign = comp[arg] < 0 ? -1.0 : 1.0;
    for (int c = 0; c < 3 * V; ++c) SD[static_cast<size_t>(c) * B + bi] = sign * comp[c];
  }
  double total_var = 0, kept_var = 0;
  for (int k = 0; k < K; ++k) total_var += std::max(0.0, evals[k]);
  for (int bi = 0; bi < B; ++bi) kept_var += std::max(0.0, evals[order[bi]]);
  log_info("make-body: ", V, " vertices, ", mesh.faces.size(), " faces; ", B, " betas keep ",
           total_var > 0 ? 100.0 * kept_var / total_var : 0.0, "% of the shape variance");
  std::vector<V3> VT(V);
  for (int i = 0; i < V; ++i) VT[i] = X[i] + V3(mean_d[3 * i], mean_d[3 * i + 1], mean_d[3 * i + 2]);

  // 4. Joint regressor: sparse convex-ish weights of nearby vertices, fitted
  //    (sum to 1, ridge towards uniform) to reproduce the joints of every sample.
  report(5, "joint regressor");
  std::vector<double> JR(static_cast<size_t>(kNumJoints) * V, 0.0);
  for (int j = 0; j < kNumJoints; ++j) {
    const V3 jt = body.sk.j[j];
    std::vector<std::pair<double, int>> byd(V);
    for (int i = 0; i < V; ++i) byd[i] = {(X[i] - jt).norm(), i};
    std::sort(byd.begin(), byd.end());
    double dmin = byd[0].first;
    std::vector<int> cand;
    for (const auto& [d, i] : byd)
      if (d <= 1.35 * dmin + 0.012 && cand.size() < 120) cand.push_back(i);
    const int n = static_cast<int>(cand.size());
    // Rows: samples (and the template itself), 3 coordinates each.
    std::vector<double> M(static_cast<size_t>(n + 1) * (n + 1), 0.0), r(n + 1, 0.0);
    auto accumulate = [&](const std::vector<V3>& verts, const V3& target) {
      for (int k = 0; k < 3; ++k) {
        std::vector<double> row(n);
        for (int a = 0; a < n; ++a) {
          const V3& p = verts[cand[a]];
          row[a] = k == 0 ? p.x : (k == 1 ? p.y : p.z);
        }
        double t = k == 0 ? target.x : (k == 1 ? target.y : target.z);
        for (int a = 0; a < n; ++a) {
          for (int b = 0; b < n; ++b) M[static_cast<size_t>(a) * (n + 1) + b] += row[a] * row[b];
          r[a] += row[a] * t;
        }
      }
    };
    accumulate(X, jt);
    for (int s = 0; s < K; ++s) accumulate(shapes[s], sample_joints[s][j]);
    const double lambda = 1e-4 * (K + 1);
    for (int a = 0; a < n; ++a) {
      M[static_cast<size_t>(a) * (n + 1) + a] += lambda;
      r[a] += lambda / n;
      M[static_cast<size_t>(a) * (n + 1) + n] = 0.5;  // Lagrange multiplier of sum(w) = 1
      M[static_cast<size_t>(n) * (n + 1) + a] = 1.0;
    }
    r[n] = 1.0;
    std::vector<double> w = solve_dense(M, r, n + 1);
    double s = 0;
    for (int a = 0; a < n; ++a) s += w[a];
    for (int a = 0; a < n; ++a) JR[static_cast<size_t>(j) * V + cand[a]] = w[a] / s;
  }

  // 5. Parts and landmarks.
  std::vector<int64_t> parts(V);
  for (int i = 0; i < V; ++i) parts[i] = static_cast<int64_t>(part_of_joint(label[i]));
  const auto& SJ = body.sk.j;
  auto nearest_in = [&](const V3& target, std::initializer_list<BodyPart> allowed) {
    int best = -1;
    double bd = 1e18;
    for (int i = 0; i < V; ++i) {
      bool ok = false;
      for (BodyPart p : allowed) ok |= parts[i] == static_cast<int64_t>(p);
      if (!ok) continue;
      double d = (VT[i] - target).norm();
      if (d < bd) bd = d, best = i;
    }
    if (best < 0)  // part absent at a very coarse resolution: nearest vertex of any part
      for (int i = 0; i < V; ++i) {
        double d = (VT[i] - target).norm();
        if (d < bd) bd = d, best = i;
      }
    return best;
  };
  std::map<std::string, int> landmarks;
  {
    const double u = opt.height / 1.70;
    const V3 hc = SJ[15] + V3(0, 0.093 * u, 0.012 * u);
    int nose = -1;
    for (int i = 0; i < V; ++i)
      if (parts[i] == static_cast<int64_t>(BodyPart::Head) && (nose < 0 || VT[i].z > VT[nose].z)) nose = i;
    if (nose < 0) nose = nearest_in(hc + V3(0, 0, 0.1 * u), {BodyPart::Head});
    landmarks["nose"] = nose;
    const double eye_y = hc.y + 0.010 * u;
    landmarks["left_eye"] = nearest_in(V3(0.032 * u, eye_y, hc.z + 0.10 * u), {BodyPart::Head});
    landmarks["right_eye"] = nearest_in(V3(-0.032 * u, eye_y, hc.z + 0.10 * u), {BodyPart::Head});
    landmarks["left_ear"] = nearest_in(hc + V3(0.10 * u, -0.012 * u, -0.005 * u), {BodyPart::Head});
    landmarks["right_ear"] = nearest_in(hc + V3(-0.10 * u, -0.012 * u, -0.005 * u), {BodyPart::Head});
    double floor_y = 1e9;
    for (int i = 0; i < V; ++i) floor_y = std::min(floor_y, VT[i].y);
    for (int side = 0; side < 2; ++side) {
      double sx = side == 0 ? 1 : -1;
      std::string pre = side == 0 ? "left_" : "right_";
      BodyPart foot = side == 0 ? BodyPart::LeftFoot : BodyPart::RightFoot;
      const V3 ft = SJ[10 + side], an = SJ[7 + side];
      landmarks[pre + "big_toe"] = nearest_in(V3(ft.x - sx * 0.025 * u, floor_y + 0.02 * u, ft.z + 0.09 * u), {foot});
      landmarks[pre + "small_toe"] = nearest_in(V3(ft.x + sx * 0.04 * u, floor_y + 0.015 * u, ft.z + 0.06 * u), {foot});
      landmarks[pre + "heel"] = nearest_in(V3(an.x, floor_y + 0.02 * u, an.z - 0.09 * u), {foot});
    }
  }

  // 6. Assemble the model.
  report(6, "assembling");
  BodyModel m;
  std::vector<float> vt(static_cast<size_t>(V) * 3), sd(SD.size()), wt(W.size()), jr(JR.size());
  for (int i = 0; i < V; ++i) {
    vt[3 * i] = static_cast<float>(VT[i].x);
    vt[3 * i + 1] = static_cast<float>(VT[i].y);
    vt[3 * i + 2] = static_cast<float>(VT[i].z);
  }
  for (size_t i = 0; i < SD.size(); ++i) sd[i] = static_cast<float>(SD[i]);
  for (size_t i = 0; i < W.size(); ++i) wt[i] = static_cast<float>(W[i]);
  for (size_t i = 0; i < JR.size(); ++i) jr[i] = static_cast<float>(JR[i]);
  std::vector<int64_t> faces;
  faces.reserve(mesh.faces.size() * 3);
  for (const auto& f : mesh.faces) faces.insert(faces.end(), {f[0], f[1], f[2]});
  m.v_template = torch::from_blob(vt.data(), {V, 3}, torch::kFloat32).clone();
  m.shapedirs = torch::from_blob(sd.data(), {V, 3, B}, torch::kFloat32).clone();
  m.weights = torch::from_blob(wt.data(), {V, kNumJoints}, torch::kFloat32).clone();
  m.J_regressor = torch::from_blob(jr.data(), {kNumJoints, V}, torch::kFloat32).clone();
  m.faces = torch::tensor(faces, torch::kInt64).reshape({-1, 3});
  m.parents.assign(kSmplParents, kSmplParents + kNumJoints);
  m.parts = torch::tensor(parts, torch::kInt64);
  m.landmarks = landmarks;
  compute_drape_input(m, opt.seed);
  return m;
}

}  // namespace pd
