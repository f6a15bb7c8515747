#include "core/garment/templates.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>

#include "core/body/body_model.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/json.h"

namespace pd {
namespace {

using json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

// The piece types whose hem hangs free (GarmentBuild::hem gathers theirs).
bool piece_has_hem(const std::string& type) {
  return type == "skirt" || type == "dress" || type == "gown" || type == "coat";
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

bool part_is(int p, std::initializer_list<BodyPart> ps) {
  for (BodyPart q : ps)
    if (p == static_cast<int>(q)) return true;
  return false;
}

// Measurements of the T-posed body used by the templates.
struct BodyInfo {
  const TemplateBody& b;
  double cx = 0, cz = 0;
  // Joint heights.
  double y_ankle, y_knee, y_hip, y_pelvis, y_spine1, y_spine2, y_spine3, y_neck, y_shoulder, x_shoulder[2],
      x_wrist[2], y_crotch;
  double y_floor = 0;  // the lowest body vertex (the soles)
  // Column data over x (1 cm bins): highest torso/arm vertex, arm bottom/top.
  double x0 = -1.2, dx = 0.01;
  std::vector<double> col_top, arm_bot, arm_top;
  // Leg rows over y (1 cm bins from y0): leg inner / outer x, per side (0 left +x, 1 right -x, stored as |x|).
  double y0 = -1.5, dy = 0.01;
  std::vector<double> leg_in[2], leg_out[2];
  // Depth raster (front view), 5 mm.
  double rx0, ry0, rres = 0.005;
  int rw, rh;
  std::vector<float> zmax, zmin;    // dilated by kDilate
  std::vector<float> zmid;          // centre depth, wider dilation (nan = none)

  explicit BodyInfo(const TemplateBody& body) : b(body) {
    const auto J = [&](int j, int k) { return static_cast<double>(b.joints.at(3 * j + k)); };
    cx = J(0, 0);
    cz = J(0, 2);
    y_ankle = std::min(J(7, 1), J(8, 1));
    y_knee = 0.5 * (J(4, 1) + J(5, 1));
    y_hip = 0.5 * (J(1, 1) + J(2, 1));
    y_pelvis = J(0, 1);
    y_spine1 = J(3, 1);
    y_spine2 = J(6, 1);
    y_spine3 = J(9, 1);
    y_neck = J(12, 1);
    y_shoulder = 0.5 * (J(16, 1) + J(17, 1));
    x_shoulder[0] = J(16, 0) - cx;
    x_shoulder[1] = cx - J(17, 0);
    x_wrist[0] = J(20, 0) - cx;
    x_wrist[1] = cx - J(21, 0);
    const int nv = static_cast<int>(b.vertices.size() / 3);
    const int ncol = static_cast<int>(2 * -x0 / dx) + 1;
    col_top.assign(ncol, kNaN);
    arm_bot.assign(ncol, kNaN);
    arm_top.assign(ncol, kNaN);
    const int nrow = static_cast<int>(3.0 / dy) + 1;
    for (int s = 0; s < 2; ++s) {
      leg_in[s].assign(nrow, kNaN);
      leg_out[s].assign(nrow, kNaN);
    }
    auto upd_max = [](double& a, double v) { a = std::isnan(a) ? v : std::max(a, v); };
    auto upd_min = [](double& a, double v) { a = std::isnan(a) ? v : std::min(a, v); };
    double ymin = 1e9, ymax = -1e9, xmin = 1e9, xmax = -1e9;
    for (int i = 0; i < nv; ++i) {
      const double x = b.vertices[3 * i] - cx, y = b.vertices[3 * i + 1];
      const int p = b.parts.at(i);
      ymin = std::min(ymin, y);
      ymax = std::max(ymax, y);
      xmin = std::min(xmin, x);
      xmax = std::max(xmax, x);
      int c = static_cast<int>((x - x0) / dx);
      if (c >= 0 && c < ncol) {
        if (part_is(p, {BodyPart::Torso, BodyPart::LeftArm, BodyPart::RightArm})) upd_max(col_top[c], y);
        if (part_is(p, {BodyPart::LeftArm, BodyPart::RightArm})) {
          upd_min(arm_bot[c], y);
          upd_max(arm_top[c], y);
        }
      }
      int r = static_cast<int>((y - y0) / dy);
      if (r >= 0 && r < nrow) {
        if (p == static_cast<int>(BodyPart::LeftLeg)) {
          upd_min(leg_in[0][r], x);
          upd_max(leg_out[0][r], x);
        } else if (p == static_cast<int>(BodyPart::RightLeg)) {
          upd_min(leg_in[1][r], -x);
          upd_max(leg_out[1][r], -x);
        }
      }
    }
    y_floor = ymin;
    // Crotch: lowest torso vertex near the centre line, else below the hips.
    y_crotch = y_hip - 0.06;
    {
      double lowest = 1e9;
      for (int i = 0; i < nv; ++i)
        if (b.parts[i] == static_cast<int>(BodyPart::Torso) && std::abs(b.vertices[3 * i] - cx) < 0.03)
          lowest = std::min(lowest, static_cast<double>(b.vertices[3 * i + 1]));
      if (lowest < y_hip && lowest > y_knee) y_crotch = lowest;
    }
    // Depth raster of everything but head, hands and feet.
    rx0 = cx + xmin - 0.15;
    ry0 = ymin - 0.1;
    rw = static_cast<int>((xmax - xmin + 0.3) / rres) + 1;
    rh = static_cast<int>((ymax - ymin + 0.2) / rres) + 1;
    std::vector<float> zx(static_cast<size_t>(rw) * rh, -1e9f), zn(static_cast<size_t>(rw) * rh, 1e9f);
    const int nf = static_cast<int>(b.faces.size() / 3);
    for (int f = 0; f < nf; ++f) {
      const int* id = &b.faces[3 * f];
      bool skip = false;
      for (int k = 0; k < 3; ++k)
        if (part_is(b.parts[id[k]], {BodyPart::Head, BodyPart::LeftHand, BodyPart::RightHand, BodyPart::LeftFoot,
                                     BodyPart::RightFoot}))
          skip = true;
      if (skip) continue;
      const float* P[3] = {&b.vertices[3 * id[0]], &b.vertices[3 * id[1]], &b.vertices[3 * id[2]]};
      double px[3], py[3];
      for (int k = 0; k < 3; ++k) {
        px[k] = (P[k][0] - rx0) / rres;
        py[k] = (P[k][1] - ry0) / rres;
      }
      int i0 = std::max(0, static_cast<int>(std::floor(std::min({px[0], px[1], px[2]})))),
          i1 = std::min(rw - 1, static_cast<int>(std::ceil(std::max({px[0], px[1], px[2]})))),
          j0 = std::max(0, static_cast<int>(std::floor(std::min({py[0], py[1], py[2]})))),
          j1 = std::min(rh - 1, static_cast<int>(std::ceil(std::max({py[0], py[1], py[2]}))));
      const double den = (py[1] - py[2]) * (px[0] - px[2]) + (px[2] - px[1]) * (py[0] - py[2]);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          float z;
          if (std::abs(den) < 1e-12) {
            z = static_cast<float>((P[0][2] + P[1][2] + P[2][2]) / 3);
            if (std::abs(i - px[0]) > 1 || std::abs(j - py[0]) > 1) continue;
          } else {
            double l0 = ((py[1] - py[2]) * (i - px[2]) + (px[2] - px[1]) * (j - py[2])) / den;
            double l1 = ((py[2] - py[0]) * (i - px[2]) + (px[0] - px[2]) * (j - py[2])) / den;
            double l2 = 1 - l0 - l1;
            const double e = -0.02;
            if (l0 < e || l1 < e || l2 < e) continue;
            z = static_cast<float>(l0 * P[0][2] + l1 * P[1][2] + l2 * P[2][2]);
          }
          size_t q = static_cast<size_t>(j) * rw + i;
          zx[q] = std::max(zx[q], z);
          zn[q] = std::min(zn[q], z);
        }
    }
    zmax = dilate(zx, 8, true);
    zmin = dilate(zn, 8, false);
    std::vector<float> wx = dilate(zx, 20, true), wn = dilate(zn, 20, false);
    zmid.assign(wx.size(), std::numeric_limits<float>::quiet_NaN());
    for (size_t q = 0; q < wx.size(); ++q)
      if (wx[q] > -1e8f && wn[q] < 1e8f) zmid[q] = 0.5f * (wx[q] + wn[q]);
  }

  std::vector<float> dilate(const std::vector<float>& in, int r, bool is_max) const {
    std::vector<float> tmp(in.size()), out(in.size());
    auto better = [&](float a, float b) { return is_max ? std::max(a, b) : std::min(a, b); };
    for (int j = 0; j < rh; ++j)
      for (int i = 0; i < rw; ++i) {
        float v = in[static_cast<size_t>(j) * rw + i];
        for (int k = std::max(0, i - r); k <= std::min(rw - 1, i + r); ++k) v = better(v, in[static_cast<size_t>(j) * rw + k]);
        tmp[static_cast<size_t>(j) * rw + i] = v;
      }
    for (int j = 0; j < rh; ++j)
      for (int i = 0; i < rw; ++i) {
        float v = tmp[static_cast<size_t>(j) * rw + i];
        for (int k = std::max(0, j - r); k <= std::min(rh - 1, j + r); ++k) v = better(v, tmp[static_cast<size_t>(k) * rw + i]);
        out[static_cast<size_t>(j) * rw + i] = v;
      }
    return out;
  }

  // Raster lookups at world (x, y).
  bool depth_at(double x, double y, double& zf, double& zb, double& zc) const {
    int i = static_cast<int>(std::lround((x - rx0) / rres)), j = static_cast<int>(std::lround((y - ry0) / rres));
    zc = cz;
    if (i < 0 || j < 0 || i >= rw || j >= rh) return false;
    size_t q = static_cast<size_t>(j) * rw + i;
    if (!std::isnan(zmid[q])) zc = zmid[q];
    if (zmax[q] < -1e8f) return false;
    zf = zmax[q];
    zb = zmin[q];
    return true;
  }

  // Column data (x relative to cx), windowed over +-w bins.
  double col(const std::vector<double>& a, double x, int w, bool want_max) const {
    int c = static_cast<int>((x - x0) / dx);
    double r = kNaN;
    for (int k = c - w; k <= c + w; ++k) {
      if (k < 0 || k >= static_cast<int>(a.size()) || std::isnan(a[k])) continue;
      r = std::isnan(r) ? a[k] : (want_max ? std::max(r, a[k]) : std::min(r, a[k]));
    }
    return r;
  }
  double leg(int side, bool outer, double y, int w) const {
    const auto& a = outer ? leg_out[side] : leg_in[side];
    int c = static_cast<int>((y - y0) / dy);
    double r = kNaN;
    for (int k = c - w; k <= c + w; ++k) {
      if (k < 0 || k >= static_cast<int>(a.size()) || std::isnan(a[k])) continue;
      r = std::isnan(r) ? a[k] : (outer ? std::max(r, a[k]) : std::min(r, a[k]));
    }
    return r;
  }
  // Half width (|x - cx| max) of torso and legs between heights y0..y1.
  double half_width(double ya, double yb) const {
    double w = 0;
    const int nv = static_cast<int>(b.vertices.size() / 3);
    for (int i = 0; i < nv; ++i) {
      double y = b.vertices[3 * i + 1];
      if (y < ya || y > yb) continue;
      if (!part_is(b.parts[i], {BodyPart::Torso, BodyPart::LeftLeg, BodyPart::RightLeg})) continue;
      w = std::max(w, std::abs(b.vertices[3 * i] - cx));
    }
    return w;
  }
  // Half-width of the neck: the narrowest band of head/torso vertices in the 12 cm above the neck
  // joint (below it lie the trapezius and shoulders, above it the jaw).
  double neck_half_width() const {
    double w = 1e9;
    const int nv = static_cast<int>(b.vertices.size() / 3);
    for (int k = 0; k <= 12; ++k) {
      const double yk = y_neck + 0.01 * k;
      double wk = -1;
      for (int i = 0; i < nv; ++i) {
        if (std::abs(b.vertices[3 * i + 1] - yk) > 0.005) continue;
        if (!part_is(b.parts[i], {BodyPart::Torso, BodyPart::Head})) continue;
        wk = std::max(wk, std::abs(b.vertices[3 * i] - cx));
      }
      if (wk > 0) w = std::min(w, wk);
    }
    return std::clamp(w, 0.04, 0.12);
  }
};

// ---------------------------------------------------------------------------
// Pillow panels.

struct PillowSpec {
  double ds = 0.02;
  std::vector<double> ubreaks, vbreaks;
  std::function<bool(double, double)> inside;  // cell centre (u, v)
  std::function<bool(double, double)> open;    // boundary edge midpoint (u, v)
  std::function<void(double, double, double&, double&)> warp;
  double ease = 0.01, thickness = 0.004, falloff = 0.03;
};

struct PillowResult {
  std::vector<double> us, vs;
  std::vector<int> front, back;  // (nu*nv) vertex ids, -1 unused
  int nu = 0, nv = 0;
  // Loop of a grid row j (front left->right, back right->left), for hems.
  std::vector<int32_t> row_loop(int j) const {
    std::vector<int32_t> f, bk;
    for (int i = 0; i < nu; ++i)
      if (front[j * nu + i] >= 0) f.push_back(front[j * nu + i]);
    for (int i = nu - 1; i >= 0; --i)
      if (back[j * nu + i] >= 0 && back[j * nu + i] != front[j * nu + i]) bk.push_back(back[j * nu + i]);
    f.insert(f.end(), bk.begin(), bk.end());
    return f;
  }
  std::vector<int32_t> row_vertices(int j) const { return row_loop(j); }
};

std::vector<double> grid_lines(std::vector<double> br, double ds) {
  std::sort(br.begin(), br.end());
  br.erase(std::unique(br.begin(), br.end(), [](double a, double b) { return std::abs(a - b) < 1e-6; }), br.end());
  std::vector<double> out;
  for (size_t k = 0; k + 1 < br.size(); ++k) {
    int n = std::max(1, static_cast<int>(std::ceil((br[k + 1] - br[k]) / ds - 0.25)));
    for (int s = 0; s < n; ++s) out.push_back(br[k] + (br[k + 1] - br[k]) * s / n);
  }
  out.push_back(br.back());
  return out;
}

PillowResult build_pillow(const PillowSpec& sp, const BodyInfo& bi, TriMesh& mesh) {
  PillowResult R;
  R.us = grid_lines(sp.ubreaks, sp.ds);
  R.vs = grid_lines(sp.vbreaks, sp.ds);
  const int nu = R.nu = static_cast<int>(R.us.size()), nv = R.nv = static_cast<int>(R.vs.size());
  auto cell_in = [&](int i, int j) {
    if (i < 0 || j < 0 || i >= nu - 1 || j >= nv - 1) return false;
    return sp.inside(0.5 * (R.us[i] + R.us[i + 1]), 0.5 * (R.vs[j] + R.vs[j + 1]));
  };
  std::vector<char> in(static_cast<size_t>(nu) * nv, 0);
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i + 1 < nu; ++i) in[j * nu + i] = cell_in(i, j);
  auto C = [&](int i, int j) { return i >= 0 && j >= 0 && i < nu - 1 && j < nv - 1 && in[j * nu + i]; };
  std::vector<char> used(static_cast<size_t>(nu) * nv, 0), seam(static_cast<size_t>(nu) * nv, 0);
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) used[j * nu + i] = C(i, j) || C(i - 1, j) || C(i, j - 1) || C(i - 1, j - 1);
  // Boundary edges: horizontal (i,j)-(i+1,j) between cells (i,j-1),(i,j); vertical (i,j)-(i,j+1) between (i-1,j),(i,j).
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i + 1 < nu; ++i)
      if (C(i, j - 1) != C(i, j) && !sp.open(0.5 * (R.us[i] + R.us[i + 1]), R.vs[j])) seam[j * nu + i] = seam[j * nu + i + 1] = 1;
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i < nu; ++i)
      if (C(i - 1, j) != C(i, j) && !sp.open(R.us[i], 0.5 * (R.vs[j] + R.vs[j + 1]))) seam[j * nu + i] = seam[(j + 1) * nu + i] = 1;
  R.front.assign(static_cast<size_t>(nu) * nv, -1);
  R.back.assign(static_cast<size_t>(nu) * nv, -1);
  const int base = mesh.num_vertices();
  std::vector<double> X, Y;
  std::vector<int> kind;  // 0 front, 1 back, 2 seam
  for (int j = 0; j < nv; ++j)
    for (int i = 0; i < nu; ++i) {
      if (!used[j * nu + i]) continue;
      double x, y;
      sp.warp(R.us[i], R.vs[j], x, y);
      R.front[j * nu + i] = base + static_cast<int>(X.size());
      X.push_back(x);
      Y.push_back(y);
      kind.push_back(seam[j * nu + i] ? 2 : 0);
      if (seam[j * nu + i]) {
        R.back[j * nu + i] = R.front[j * nu + i];
      } else {
        R.back[j * nu + i] = base + static_cast<int>(X.size());
        X.push_back(x);
        Y.push_back(y);
        kind.push_back(1);
      }
    }
  // Distance (front view) to the nearest seam vertex.
  std::vector<double> sx, sy;
  for (size_t k = 0; k < X.size(); ++k)
    if (kind[k] == 2) {
      sx.push_back(X[k]);
      sy.push_back(Y[k]);
    }
  for (size_t k = 0; k < X.size(); ++k) {
    double zf = 0, zb = 0, zc = bi.cz;
    bool has = bi.depth_at(X[k], Y[k], zf, zb, zc);
    double z = zc;
    if (kind[k] != 2) {
      double d2 = 1e9;
      for (size_t s = 0; s < sx.size(); ++s) d2 = std::min(d2, (sx[s] - X[k]) * (sx[s] - X[k]) + (sy[s] - Y[k]) * (sy[s] - Y[k]));
      double t = std::min(1.0, std::sqrt(d2) / sp.falloff);
      double f = std::sqrt(std::max(0.0, 1 - (1 - t) * (1 - t)));
      const double hmin = 0.015 + sp.ease;
      double h = kind[k] == 0 ? (has ? zf - zc : 0) : (has ? zc - zb : 0);
      h = std::max(h + sp.ease + sp.thickness, hmin);
      z = kind[k] == 0 ? zc + f * h : zc - f * h;
    }
    mesh.vertices.insert(mesh.vertices.end(), {static_cast<float>(X[k]), static_cast<float>(Y[k]), static_cast<float>(z)});
  }
  for (int j = 0; j + 1 < nv; ++j)
    for (int i = 0; i + 1 < nu; ++i) {
      if (!in[j * nu + i]) continue;
      for (int side = 0; side < 2; ++side) {
        const auto& id = side == 0 ? R.front : R.back;
        int a = id[j * nu + i], b = id[j * nu + i + 1], c = id[(j + 1) * nu + i], d = id[(j + 1) * nu + i + 1];
        if (side == 1 && a == R.front[j * nu + i] && b == R.front[j * nu + i + 1] && c == R.front[(j + 1) * nu + i] &&
            d == R.front[(j + 1) * nu + i + 1])
          continue;  // all four on seams: single layer
        if (side == 0)
          mesh.faces.insert(mesh.faces.end(), {a, b, d, a, d, c});
        else
          mesh.faces.insert(mesh.faces.end(), {a, d, b, a, c, d});
      }
    }
  return R;
}

// ---------------------------------------------------------------------------
// Skirt rings hanging from a loop.

struct Envelope {  // radial extent of torso + legs below a height, cumulative going down
  double cx, cz, ytop, dy = 0.01;
  int na = 96;
  std::vector<double> r;  // rows x na
  int rows = 0;
  Envelope(const TemplateBody& b, double cx_, double cz_, double ytop_) : cx(cx_), cz(cz_), ytop(ytop_) {
    rows = static_cast<int>(2.5 / dy);
    r.assign(static_cast<size_t>(rows) * na, 0.0);
    const int nv = static_cast<int>(b.vertices.size() / 3);
    for (int i = 0; i < nv; ++i) {
      if (!part_is(b.parts[i], {BodyPart::Torso, BodyPart::LeftLeg, BodyPart::RightLeg, BodyPart::LeftFoot,
                                BodyPart::RightFoot}))
        continue;
      double y = b.vertices[3 * i + 1];
      if (y > ytop + 0.01) continue;
      int row = std::clamp(static_cast<int>((ytop - y) / dy), 0, rows - 1);
      double x = b.vertices[3 * i] - cx, z = b.vertices[3 * i + 2] - cz;
      int a = angle_bin(std::atan2(z, x));
      double rad = std::sqrt(x * x + z * z);
      for (int k = -1; k <= 1; ++k) {
        double& v = r[static_cast<size_t>(row) * na + (a + k + na) % na];
        v = std::max(v, rad);
      }
    }
    for (int row = 1; row < rows; ++row)
      for (int a = 0; a < na; ++a)
        r[static_cast<size_t>(row) * na + a] = std::max(r[static_cast<size_t>(row) * na + a], r[static_cast<size_t>(row - 1) * na + a]);
  }
  int angle_bin(double phi) const {
    int a = static_cast<int>(std::floor((phi + kPi) / (2 * kPi) * na));
    return ((a % na) + na) % na;
  }
  double at(double y, double phi) const {
    int row = std::clamp(static_cast<int>((ytop - y) / dy), 0, rows - 1);
    return r[static_cast<size_t>(row) * na + angle_bin(phi)];
  }
};

// Extends `loop` (closed, ordered) downwards to y_hem. Returns the hem loop.
std::vector<int32_t> extend_skirt(TriMesh& mesh, std::vector<int32_t> loop, double y_hem, double flare_deg,
                                  double ease, double thickness, double ds, const Envelope& env) {
  const double tan_a = std::tan(flare_deg * kPi / 180.0);
  const int n0 = static_cast<int>(loop.size());
  std::vector<double> phi(n0), r0(n0);
  double y0 = 0;
  for (int j = 0; j < n0; ++j) {
    const float* p = &mesh.vertices[3 * loop[j]];
    phi[j] = std::atan2(p[2] - env.cz, p[0] - env.cx);
    r0[j] = std::hypot(p[0] - env.cx, p[2] - env.cz);
    y0 += p[1] / n0;
  }
  const double drop = y0 - y_hem;
  if (drop < 2 * ds) return loop;
  auto radius = [&](double r_top, double ph, double s) {
    return std::max(r_top + tan_a * s, env.at(y0 - s, ph) + ease + thickness);
  };
  // Rows at uniform arc length along the mean meridian.
  std::vector<double> ss, arc;
  double acc = 0, prev_r = 0;
  for (double s = 0; s <= drop + 1e-9; s += 0.005) {
    double rm = 0;
    for (int j = 0; j < n0; j += std::max(1, n0 / 32)) rm += radius(r0[j], phi[j], s);
    rm /= static_cast<double>((n0 + std::max(1, n0 / 32) - 1) / std::max(1, n0 / 32));
    if (!ss.empty()) acc += std::hypot(0.005, rm - prev_r);
    ss.push_back(s);
    arc.push_back(acc);
    prev_r = rm;
  }
  const int K = std::max(2, static_cast<int>(std::ceil(acc / ds)));
  std::vector<int32_t> ring = loop;
  std::vector<double> rphi = phi, rtop = r0;
  for (int k = 1; k <= K; ++k) {
    double target = acc * k / K;
    size_t q = std::lower_bound(arc.begin(), arc.end(), target) - arc.begin();
    q = std::min(q, ss.size() - 1);
    const double s = (k == K) ? drop : ss[q];
    // Mean circumference of this ring decides whether to double the vertex count.
    const int n = static_cast<int>(ring.size());
    double circ = 0;
    for (int j = 0; j < n; ++j) {
      int jn = (j + 1) % n;
      double ra = radius(rtop[j], rphi[j], s), rb = radius(rtop[jn], rphi[jn], s);
      circ += std::hypot(ra * std::cos(rphi[j]) - rb * std::cos(rphi[jn]), ra * std::sin(rphi[j]) - rb * std::sin(rphi[jn]));
    }
    const bool dbl = circ / n > 1.7 * ds;
    std::vector<double> nphi, ntop;
    for (int j = 0; j < n; ++j) {
      nphi.push_back(rphi[j]);
      ntop.push_back(rtop[j]);
      if (dbl) {
        int jn = (j + 1) % n;
        double d = std::remainder(rphi[jn] - rphi[j], 2 * kPi);
        nphi.push_back(rphi[j] + 0.5 * d);
        ntop.push_back(0.5 * (rtop[j] + rtop[jn]));
      }
    }
    std::vector<int32_t> next;
    for (size_t j = 0; j < nphi.size(); ++j) {
      double r = radius(ntop[j], nphi[j], s);
      next.push_back(mesh.num_vertices());
      mesh.vertices.insert(mesh.vertices.end(), {static_cast<float>(env.cx + r * std::cos(nphi[j])), static_cast<float>(y0 - s),
                                                 static_cast<float>(env.cz + r * std::sin(nphi[j]))});
    }
    for (int j = 0; j < n; ++j) {
      int jn = (j + 1) % n;
      if (!dbl) {
        mesh.faces.insert(mesh.faces.end(), {ring[j], next[j], next[jn], ring[j], next[jn], ring[jn]});
      } else {
        int b0 = next[2 * j], b1 = next[2 * j + 1], b2 = next[(2 * j + 2) % (2 * n)];
        mesh.faces.insert(mesh.faces.end(), {ring[j], b0, b1, ring[j], b1, ring[jn], ring[jn], b1, b2});
      }
    }
    ring = next;
    rphi = nphi;
    rtop = ntop;
  }
  return ring;
}

// ---------------------------------------------------------------------------
// Pieces.

double num(const json& p, const char* key, double def) {
  if (!p.contains(key)) return def;
  if (!p[key].is_number()) throw_error(std::string("garment parameter '") + key + "'", "expected a number");
  return p[key].get<double>();
}

struct PieceOut {
  std::vector<int32_t> hem, attached, shoulder;
};

double waist_height(const BodyInfo& bi, double waist_pos) {
  // 0 = low (hips), 1 = natural waist.
  return bi.y_pelvis + 0.02 + waist_pos * (bi.y_spine2 - bi.y_pelvis - 0.02);
}

PieceOut build_skirt(const json& p, const BodyInfo& bi, const TemplateBody& body, double ds, double thick, TriMesh& mesh) {
  const double y_w = waist_height(bi, num(p, "waist_pos", 0.5));
  const double len = std::clamp(num(p, "length", 0.5), 0.0, 1.0);
  const double ease = num(p, "ease", 0.01);
  const double y_hem = (bi.y_crotch - 0.06) + len * ((bi.y_ankle + 0.04) - (bi.y_crotch - 0.06));
  Envelope env(body, bi.cx, bi.cz, y_w + 0.01);
  // Waist loop, snug (waistband).
  double rmean = 0;
  const int NA = 96;
  for (int a = 0; a < NA; ++a) rmean += env.at(y_w - 0.01, -kPi + 2 * kPi * (a + 0.5) / NA) / NA;
  int n = std::max(24, static_cast<int>(std::round(2 * kPi * (rmean + 0.01) / ds)));
  std::vector<int32_t> loop;
  for (int j = 0; j < n; ++j) {
    double ph = -kPi + 2 * kPi * j / n;
    double r = env.at(y_w - 0.01, ph) + 0.006 + thick;
    loop.push_back(mesh.num_vertices());
    mesh.vertices.insert(mesh.vertices.end(), {static_cast<float>(bi.cx + r * std::cos(ph)), static_cast<float>(y_w),
                                               static_cast<float>(bi.cz + r * std::sin(ph))});
  }
  PieceOut out;
  out.attached = loop;
  out.hem = extend_skirt(mesh, loop, y_hem, num(p, "flare_deg", 10), ease, thick, ds, env);
  return out;
}

struct TopSpec {
  double y_hem = 0;           // torso bottom (ignored with legs)
  double sleeve = 0;          // 0 = sleeveless, else fraction shoulder->wrist
  double looseness = 0.02;
  bool shoulders = true;      // false: trousers (open waist at y_waist)
  double y_waist = 0;
  bool legs = false;
  double leg_length = 1;      // fraction crotch->ankle
  double width = 0.02;        // legs: extra width
  bool front_line = false;    // a grid line on the front centre (u = 0), where an open front is cut
};

PieceOut build_pillow_piece(const TopSpec& ts, const BodyInfo& bi, double ds, double thick, TriMesh& mesh, PillowResult* out_res) {
  const double m = 0.03;
  const double loose = ts.looseness;
  const double y_c = bi.y_crotch - 0.01;
  const double y_a_raw = std::min(bi.col(bi.arm_bot, bi.x_shoulder[0] + 0.04, 3, false), bi.col(bi.arm_bot, -bi.x_shoulder[1] - 0.04, 3, false));
  const double y_a = (std::isnan(y_a_raw) ? bi.y_shoulder - 0.07 : y_a_raw) - m - 0.5 * loose;
  const double y_bot = ts.legs ? y_c : ts.y_hem;
  const double y_top_torso = ts.shoulders ? y_a : ts.y_waist;
  double W = bi.half_width(std::min(y_bot, y_top_torso) - (ts.legs ? 0.05 : 0.0), ts.shoulders ? y_a : ts.y_waist) + m + loose;
  if (ts.legs) W = std::max(W, std::max(bi.leg(0, true, y_c, 3), bi.leg(1, true, y_c, 3)) + m + ts.width);
  const double neck_w = bi.neck_half_width() + 0.015 + 0.3 * loose;
  const double x_cuff = ts.sleeve > 0 ? 0.5 * (bi.x_shoulder[0] + bi.x_shoulder[1]) +
                                            ts.sleeve * (0.5 * (bi.x_wrist[0] + bi.x_wrist[1]) - 0.5 * (bi.x_shoulder[0] + bi.x_shoulder[1]))
                                      : 0;
  const bool sleeves = ts.shoulders && ts.sleeve > 0 && x_cuff > W + 2 * ds;
  const double s_out = std::max(neck_w + 2.5 * ds, std::min(W - 0.03, 0.5 * (bi.x_shoulder[0] + bi.x_shoulder[1]) - 0.015));
  const double g = 0.004;
  const double y_leghem = y_c - ts.leg_length * (y_c - (bi.y_ankle + 0.03));
  auto ytop = [&](double u) {
    double au = std::max(std::abs(u), neck_w);
    double t = bi.col(bi.col_top, u >= 0 ? au : -au, 2, true);
    if (std::isnan(t)) t = bi.y_shoulder + 0.05;
    return t + m + 0.5 * loose;
  };
  auto yb = [&](double u) {
    double au = std::abs(u);
    if (au <= W) return y_a;
    double ab = bi.col(bi.arm_bot, u, 2, false);
    if (std::isnan(ab)) return y_a;
    return y_a + smoothstep((au - W) / 0.06) * std::max(0.0, ab - m - 0.5 * loose - y_a);
  };
  // Parameter span of the yoke rows = mean physical span.
  double span = 0;
  int cnt = 0;
  for (double u = -W; u <= W + 1e-9; u += 0.02, ++cnt) span += ytop(u) - y_a;
  span = std::max(2 * ds, span / std::max(cnt, 1));
  const double V_a = y_a, V_t = y_a + span;

  PillowSpec sp;
  sp.ds = ds;
  sp.ease = 0.006 + loose;
  sp.thickness = thick;
  sp.falloff = m;
  sp.ubreaks = {-W, W};
  if (ts.shoulders) {
    sp.ubreaks.insert(sp.ubreaks.end(), {-neck_w, neck_w});
    if (!sleeves) sp.ubreaks.insert(sp.ubreaks.end(), {-s_out, s_out});
  }
  if (sleeves) sp.ubreaks.insert(sp.ubreaks.end(), {-x_cuff, x_cuff});
  if (ts.legs) sp.ubreaks.insert(sp.ubreaks.end(), {-g, g});
  if (ts.front_line) sp.ubreaks.push_back(0.0);
  sp.vbreaks = {ts.legs ? y_leghem : y_bot};
  if (ts.legs) sp.vbreaks.push_back(y_c);
  if (ts.shoulders) {
    sp.vbreaks.insert(sp.vbreaks.end(), {V_a, V_t});
  } else {
    sp.vbreaks.push_back(ts.y_waist);
  }
  const double top_v = ts.shoulders ? V_t : ts.y_waist;
  const double eps = 1e-6;
  sp.inside = [&, top_v](double u, double v) {
    const double au = std::abs(u);
    if (v > top_v) return false;
    if (ts.legs && v < y_c) return v >= y_leghem && au >= g && au <= W;
    if (v < y_bot) return false;
    if (ts.shoulders && v > V_a) {
      if (sleeves) return au <= x_cuff;
      return au <= s_out;
    }
    return au <= W;
  };
  sp.open = [&, top_v](double u, double v) {
    const double au = std::abs(u);
    if (!ts.legs && std::abs(v - y_bot) < eps) return true;  // hem
    if (ts.legs && std::abs(v - y_leghem) < eps) return true;
    if (!ts.shoulders && std::abs(v - top_v) < eps) return true;  // waist
    if (ts.shoulders) {
      if (std::abs(v - V_t) < eps && au < neck_w + eps) return true;  // neck
      if (sleeves && std::abs(au - x_cuff) < eps) return true;      // cuffs
      if (!sleeves && v > V_a - eps && au > s_out - eps) return true;  // armholes
    }
    return false;
  };
  sp.warp = [&](double u, double v, double& x, double& y) {
    x = u;
    y = v;
    if (ts.shoulders && v > V_a) {
      double t = (v - V_a) / (V_t - V_a);
      double lo = yb(u), hi = std::max(ytop(u), lo + 2 * ds);
      y = lo + t * (hi - lo);
    }
    if (ts.legs && v < y_c) {
      int side = u >= 0 ? 0 : 1;
      double au = std::abs(u);
      double li = bi.leg(side, false, v, 2), lo = bi.leg(side, true, v, 2);
      if (!std::isnan(li) && !std::isnan(lo)) {
        double xin = std::max(g, li - m), xout = std::max(xin + 4 * ds, lo + m + ts.width);
        double s = (au - g) / std::max(W - g, 1e-6);
        double xl = xin + s * (xout - xin);
        double b = smoothstep((y_c - v) / 0.12);
        double ax = au + b * (xl - au);
        x = u >= 0 ? ax : -ax;
      }
    }
    x += bi.cx;
  };
  PillowResult R = build_pillow(sp, bi, mesh);
  PieceOut out;
  if (!ts.shoulders) {
    out.attached = R.row_vertices(R.nv - 1);
  } else {
    // Shoulder and sleeve-top seams carry the garment.
    const int j = R.nv - 1;
    for (int i = 0; i < R.nu; ++i) {
      int f = R.front[j * R.nu + i];
      const double au = std::abs(R.us[i]);
      // On top of the shoulders only (the deltoid turns with the arm).
      if (f >= 0 && f == R.back[j * R.nu + i] && au < 0.8 * 0.5 * (bi.x_shoulder[0] + bi.x_shoulder[1]))
        out.shoulder.push_back(f);
    }
  }
  if (!ts.legs) out.hem = R.row_loop(0);
  if (out_res) *out_res = R;
  return out;
}

double sleeve_of(const json& p) {
  std::string s = p.value("sleeves", std::string("short"));
  if (s == "none") return 0.0;
  return num(p, "sleeve_length", 0.3);
}

double top_hem_height(const BodyInfo& bi, double length) {
  // 0 = cropped above the waist, 1 = well below the hips.
  return (bi.y_spine2 - 0.02) + length * ((bi.y_crotch - 0.04) - (bi.y_spine2 - 0.02));
}

// A dress's (or gown's) hem: 0 = just above the knee, 1 = the ankle; beyond 1 on down to 1.5 cm
// above the soles (floor length: a gown).
double dress_hem_height(const BodyInfo& bi, double length) {
  const double len = std::clamp(length, 0.0, 1.5);
  return std::max(bi.y_floor + 0.015, (bi.y_knee + 0.06) + len * ((bi.y_ankle + 0.04) - (bi.y_knee + 0.06)));
}

// A coat's hem: 0 = at the hips (a jacket), 1 = below the knee.
double coat_hem_height(const BodyInfo& bi, double length) {
  return (bi.y_crotch - 0.03) + std::clamp(length, 0.0, 1.0) * ((bi.y_knee - 0.12) - (bi.y_crotch - 0.03));
}

// Cuts a piece open along its front centre line (x = cx, in front of the body, z > cz), from its
// lowest vertex there up to its neck: each vertex on the line from mesh vertex `first` on is split
// in two, the faces right of the line (centroid x > cx) taking the copy, from face index
// `first_face` on. Copies of hem vertices join the hem.
void cut_open_front(TriMesh& mesh, int first, size_t first_face, double cx, double cz, std::vector<int32_t>& hem) {
  const int nv = mesh.num_vertices();
  std::vector<int32_t> copy(static_cast<size_t>(nv - first), -1);
  for (int v = first; v < nv; ++v) {
    const float* p = &mesh.vertices[3 * static_cast<size_t>(v)];
    if (std::abs(p[0] - cx) < 1e-5 && p[2] > cz) {
      copy[v - first] = mesh.num_vertices();
      const float q[3] = {p[0], p[1], p[2]};
      mesh.vertices.insert(mesh.vertices.end(), q, q + 3);
    }
  }
  for (size_t f = first_face; f + 2 < mesh.faces.size(); f += 3) {
    double x = 0;
    for (int k = 0; k < 3; ++k) x += mesh.vertices[3 * static_cast<size_t>(mesh.faces[f + k])] / 3.0;
    if (x <= cx) continue;
    for (int k = 0; k < 3; ++k) {
      const int32_t v = mesh.faces[f + k];
      if (v >= first && v < nv && copy[v - first] >= 0) mesh.faces[f + k] = copy[v - first];
    }
  }
  const size_t nh = hem.size();
  for (size_t k = 0; k < nh; ++k)
    if (hem[k] >= first && hem[k] < nv && copy[hem[k] - first] >= 0) hem.push_back(copy[hem[k] - first]);
}


}  // namespace

// ---------------------------------------------------------------------------

const std::vector<std::string>& outfit_classes() {
  static const std::vector<std::string> k = {"skirt",        "dress",        "tshirt",        "top",
                                             "trousers",     "shorts",       "jumpsuit",      "tshirt+skirt",
                                             "top+trousers", "tshirt+shorts", "top+skirt",    "gown",
                                             "coat+trousers"};
  return k;
}

bool outfit_has_hem(const std::string& c) {
  // A class names its pieces' types joined by '+'.
  for (size_t start = 0;;) {
    const size_t plus = c.find('+', start);
    if (piece_has_hem(c.substr(start, plus == std::string::npos ? std::string::npos : plus - start))) return true;
    if (plus == std::string::npos) return false;
    start = plus + 1;
  }
}

json load_garment_config(const std::string& path) {
  const std::string p = path.empty() ? asset_path("configs/garments.json") : path;
  json j;
  try {
    j = json::parse(read_file(p));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw_error(p, std::string("invalid JSON: ") + e.what());
  }
  check_config_version(j, p);
  return j;
}

std::string sample_outfit_class(const json& config, std::mt19937_64& rng) {
  const json& w = config.at("class_weights");
  std::vector<std::string> names;
  std::vector<double> weights;
  for (const auto& c : outfit_classes())
    if (w.contains(c) && w[c].get<double>() > 0) {
      names.push_back(c);
      weights.push_back(w[c].get<double>());
    }
  if (names.empty()) throw_error("garments config 'class_weights'", "no class with a positive weight");
  std::discrete_distribution<int> d(weights.begin(), weights.end());
  return names[d(rng)];
}

namespace {
double uniform_in(const json& range, std::mt19937_64& rng, const std::string& where) {
  if (!range.is_array() || range.size() != 2) throw_error(where, "expected a [min, max] range");
  double a = range[0].get<double>(), b = range[1].get<double>();
  return a + (b - a) * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
}
std::string choice(const json& list, std::mt19937_64& rng, const std::string& where) {
  if (!list.is_array() || list.empty()) throw_error(where, "expected a non-empty list");
  return list[std::uniform_int_distribution<size_t>(0, list.size() - 1)(rng)].get<std::string>();
}
}  // namespace

json sample_outfit_params(const std::string& outfit_class, const json& config, std::mt19937_64& rng) {
  json out;
  out["class"] = outfit_class;
  json pieces = json::array();
  std::vector<std::string> types;
  {
    size_t s = 0;
    while (true) {
      size_t e = outfit_class.find('+', s);
      types.push_back(outfit_class.substr(s, e == std::string::npos ? std::string::npos : e - s));
      if (e == std::string::npos) break;
      s = e + 1;
    }
  }
  const json& pc = config.at("pieces");
  for (const auto& t : types) {
    if (!pc.contains(t)) throw_error("garments config 'pieces'", "no ranges for piece type '" + t + "'");
    const json& r = pc[t];
    const std::string where = "garments config 'pieces." + t + "'";
    json p;
    p["type"] = t;
    // Categorical fields first (their ranges may depend on them), then numbers in key order.
    std::map<std::string, std::string> cats;
    for (auto it = r.begin(); it != r.end(); ++it)
      if (it.value().is_array() && !it.value().empty() && it.value()[0].is_string()) {
        cats[it.key()] = choice(it.value(), rng, where + "." + it.key());
        p[it.key()] = cats[it.key()];
      }
    for (auto it = r.begin(); it != r.end(); ++it) {
      const json& v = it.value();
      if (v.is_array() && !v.empty() && v[0].is_number()) {
        p[it.key()] = uniform_in(v, rng, where + "." + it.key());
      } else if (v.is_object()) {
        // Range keyed by a categorical field's value, e.g. flare_deg by style.
        bool done = false;
        for (const auto& [cat, val] : cats)
          if (v.contains(val)) {
            p[it.key()] = uniform_in(v[val], rng, where + "." + it.key() + "." + val);
            done = true;
            break;
          }
        if (!done) throw_error(where + "." + it.key(), "no range for the sampled categories");
      }
    }
    pieces.push_back(p);
  }
  out["pieces"] = pieces;
  out["target_vertices"] = std::round(uniform_in(config.at("target_vertices"), rng, "garments config 'target_vertices'"));
  return out;
}

GarmentBuild build_outfit(const json& params, const TemplateBody& body) {
  if (!params.contains("pieces") || !params["pieces"].is_array() || params["pieces"].empty())
    throw_error("outfit parameters", "expected a non-empty 'pieces' list");
  if (body.parts.size() * 3 != body.vertices.size() || body.joints.size() != 72)
    throw_error("build_outfit", "template body needs V part labels and 24 joints");
  BodyInfo bi(body);
  double target = num(params, "target_vertices", 5000);
  const double thick = 0.004;
  double scale = 1.0;
  GarmentBuild best;
  for (int attempt = 0; attempt < 4; ++attempt) {
    GarmentBuild g;
    const double ds = 0.02 * scale;
    const int np = static_cast<int>(params["pieces"].size());
    for (int k = 0; k < np; ++k) {
      const json& p = params["pieces"][k];
      const std::string type = p.value("type", std::string());
      const int first = g.mesh.num_vertices();
      // Outer layers (tops over bottoms) keep a little more distance.
      const double extra = np == 1 ? 0.0 : type == "tshirt" || type == "top" ? 0.008 : type == "coat" ? 0.012 : 0.0;
      const size_t first_face = g.mesh.faces.size();
      PieceOut po;
      if (type == "skirt") {
        po = build_skirt(p, bi, body, ds, thick, g.mesh);
      } else if (type == "tshirt" || type == "top") {
        TopSpec ts;
        ts.y_hem = top_hem_height(bi, num(p, "length", 0.5));
        if (np > 1) ts.y_hem = std::min(ts.y_hem, bi.y_pelvis);  // covers the bottom's waistband
        ts.sleeve = type == "tshirt" ? num(p, "sleeve_length", 0.3) : sleeve_of(p);
        ts.looseness = num(p, "looseness", 0.02) + extra;
        po = build_pillow_piece(ts, bi, ds, thick, g.mesh, nullptr);
      } else if (type == "dress" || type == "gown") {
        TopSpec ts;
        ts.y_hem = waist_height(bi, 0.8);
        ts.sleeve = sleeve_of(p);
        ts.looseness = num(p, "looseness", 0.02);
        po = build_pillow_piece(ts, bi, ds, thick, g.mesh, nullptr);
        const double y_hem = dress_hem_height(bi, num(p, "length", type == "gown" ? 1.3 : 0.5));
        Envelope env(body, bi.cx, bi.cz, ts.y_hem + 0.01);
        po.hem = extend_skirt(g.mesh, po.hem, y_hem, num(p, "flare_deg", 10), 0.006 + ts.looseness, thick, ds, env);
      } else if (type == "coat") {
        // Long sleeves, a torso to the hips, then (longer coats) a tube hanging over the legs, clear
        // of trousers beneath; open coats are cut along the front from the hem to the neck.
        TopSpec ts;
        const double y_hem = coat_hem_height(bi, num(p, "length", 0.5));
        const double y_torso = waist_height(bi, 0.0);
        ts.y_hem = std::max(y_hem, y_torso);
        ts.sleeve = num(p, "sleeve_length", 0.95);
        ts.looseness = num(p, "looseness", 0.03) + extra;
        ts.front_line = true;
        po = build_pillow_piece(ts, bi, ds, thick, g.mesh, nullptr);
        if (y_hem < ts.y_hem - 2 * ds) {
          double under = 0;  // trousers beneath: their legs' outer margin and width
          for (const auto& q : params["pieces"])
            if (q.value("type", std::string()) == "trousers") under = std::max(under, 0.03 + num(q, "width", 0.02));
          Envelope env(body, bi.cx, bi.cz, ts.y_hem + 0.01);
          po.hem = extend_skirt(g.mesh, po.hem, y_hem, num(p, "flare_deg", 4), 0.006 + ts.looseness + under, thick, ds, env);
        }
        const std::string front = p.value("front", std::string("closed"));
        if (front != "open" && front != "closed")
          throw_error("outfit parameters: pieces[" + std::to_string(k) + "].front", "expected \"open\" or \"closed\", got \"" + front + "\"");
        if (front == "open") cut_open_front(g.mesh, first, first_face, bi.cx, bi.cz, po.hem);
      } else if (type == "trousers" || type == "shorts") {
        TopSpec ts;
        ts.shoulders = false;
        ts.legs = true;
        ts.y_waist = waist_height(bi, num(p, "waist_pos", 0.5));
        ts.leg_length = num(p, "length", type == "shorts" ? 0.3 : 0.9);
        ts.width = num(p, "width", 0.02);
        ts.looseness = 0.004;
        po = build_pillow_piece(ts, bi, ds, thick, g.mesh, nullptr);
        po.hem.clear();
      } else if (type == "jumpsuit") {
        TopSpec ts;
        ts.legs = true;
        ts.sleeve = sleeve_of(p);
        ts.leg_length = num(p, "leg_length", 0.8);
        ts.looseness = num(p, "looseness", 0.02);
        ts.width = num(p, "width", 0.02);
        po = build_pillow_piece(ts, bi, ds, thick, g.mesh, nullptr);
        po.hem.clear();
      } else {
        throw_error("outfit parameters: pieces[" + std::to_string(k) + "].type",
                    "unknown garment type '" + type + "' (expected skirt, dress, gown, coat, tshirt, top, trousers, shorts, jumpsuit)");
      }
      const int count = g.mesh.num_vertices() - first;
      g.pieces.push_back({type, first, count});
      if (piece_has_hem(type)) g.hem.insert(g.hem.end(), po.hem.begin(), po.hem.end());
      g.attached.insert(g.attached.end(), po.attached.begin(), po.attached.end());
      g.shoulder.insert(g.shoulder.end(), po.shoulder.begin(), po.shoulder.end());
      g.extra_thickness.resize(g.mesh.num_vertices(), static_cast<float>(extra));
    }
    const double n = g.mesh.num_vertices();
    best = std::move(g);
    if (n > 0.87 * target && n < 1.15 * target && n >= 3000 && n <= 10000) break;
    if (n < 3000) target = std::max(target, 3300.0);
    scale *= std::sqrt(n / target);
  }
  return best;
}

}  // namespace pd
