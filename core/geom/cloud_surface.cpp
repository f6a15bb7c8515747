// Local thickness and plane projection of a point cloud (see cloud_surface.h).
#include "core/geom/cloud_surface.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "core/geom/point_index.h"
#include "core/util/error.h"

namespace pd {

namespace {

struct LocalPlane {
  Eigen::Vector3d mean, normal;
  double rms = 0;  // RMS distance of the neighbours to the plane
};

LocalPlane fit_plane(const std::vector<float>& points, const std::vector<uint32_t>& ids) {
  LocalPlane p;
  p.mean.setZero();
  for (uint32_t j : ids) p.mean += Eigen::Vector3d(points[3 * j], points[3 * j + 1], points[3 * j + 2]);
  p.mean /= double(ids.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (uint32_t j : ids) {
    const Eigen::Vector3d e = Eigen::Vector3d(points[3 * j], points[3 * j + 1], points[3 * j + 2]) - p.mean;
    cov += e * e.transpose();
  }
  cov /= double(ids.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  p.normal = eig.eigenvectors().col(0);  // eigenvalues ascending: the smallest's direction
  p.rms = std::sqrt(std::max(0.0, eig.eigenvalues()[0]));
  return p;
}

void check_cloud(const std::vector<float>& points, int k, const char* what) {
  if (points.size() % 3 != 0) throw_error(what, "expected N*3 floats");
  if (k < 3) throw_error(what, "k must be at least 3 (a plane needs 3 points)");
}

}  // namespace

double cloud_thickness(const std::vector<float>& points, int k, std::vector<float>* per_point) {
  check_cloud(points, k, "cloud thickness");
  const size_t n = points.size() / 3;
  if (per_point) per_point->assign(n, 0.0f);
  if (n < 3) return 0.0;
  const PointIndex index(points);
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  std::vector<float> t(n);
  for (size_t i = 0; i < n; ++i) {
    index.nearest(&points[3 * i], k, ids, d2);
    t[i] = float(fit_plane(points, ids).rms);
  }
  if (per_point) *per_point = t;
  std::nth_element(t.begin(), t.begin() + n / 2, t.end());
  return t[n / 2];
}

std::vector<float> cloud_normals(const std::vector<float>& points, int k) {
  check_cloud(points, k, "cloud normals");
  const size_t n = points.size() / 3;
  std::vector<float> out(points.size(), 0.0f);
  if (n < 3) return out;
  const PointIndex index(points);
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  for (size_t i = 0; i < n; ++i) {
    index.nearest(&points[3 * i], k, ids, d2);
    const Eigen::Vector3d nrm = fit_plane(points, ids).normal.normalized();
    for (int c = 0; c < 3; ++c) out[3 * i + c] = float(nrm[c]);
  }
  return out;
}

std::vector<float> project_to_local_surfaces(const std::vector<float>& points, int k, double strength,
                                             int iterations) {
  check_cloud(points, k, "surface projection");
  if (!(strength >= 0 && strength <= 1)) throw_error("surface projection", "strength must be in 0..1");
  std::vector<float> cur = points;
  const size_t n = points.size() / 3;
  if (n < 3) return cur;
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  for (int it = 0; it < iterations; ++it) {
    const PointIndex index(cur);
    std::vector<float> next(cur.size());
    for (size_t i = 0; i < n; ++i) {
      index.nearest(&cur[3 * i], k, ids, d2);
      const LocalPlane p = fit_plane(cur, ids);
      // The PCA frame: e1, e2 along the surface, the plane's normal across it.
      const Eigen::Vector3d nrm = p.normal;
      const Eigen::Vector3d e1 = nrm.unitOrthogonal(), e2 = nrm.cross(e1);
      const Eigen::Vector3d x(cur[3 * i], cur[3 * i + 1], cur[3 * i + 2]);
      const Eigen::Vector3d xl = x - p.mean;
      const double u0 = xl.dot(e1), v0 = xl.dot(e2);
      double h = 0;  // the local surface's height at the point (the plane: 0)
      if (ids.size() >= 10) {
        // z = c0 u^2 + c1 uv + c2 v^2 + c3 u + c4 v + c5, in units of the neighbourhood's radius
        // (well-conditioned normal equations), a tiny ridge keeping a near-degenerate patch planar.
        double r2 = 0;
        for (uint32_t j : ids) {
          const Eigen::Vector3d e = Eigen::Vector3d(cur[3 * j], cur[3 * j + 1], cur[3 * j + 2]) - p.mean;
          r2 = std::max(r2, e.squaredNorm());
        }
        const double s = r2 > 0 ? 1.0 / std::sqrt(r2) : 1.0;
        Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
        Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
        for (uint32_t j : ids) {
          const Eigen::Vector3d e = Eigen::Vector3d(cur[3 * j], cur[3 * j + 1], cur[3 * j + 2]) - p.mean;
          const double u = s * e.dot(e1), v = s * e.dot(e2), z = s * e.dot(nrm);
          Eigen::Matrix<double, 6, 1> f;
          f << u * u, u * v, v * v, u, v, 1.0;
          A += f * f.transpose();
          b += z * f;
        }
        A.diagonal().array() += 1e-6;
        const Eigen::Matrix<double, 6, 1> c = A.ldlt().solve(b);
        const double u = s * u0, v = s * v0;
        const double z = c[0] * u * u + c[1] * u * v + c[2] * v * v + c[3] * u + c[4] * v + c[5];
        if (std::isfinite(z)) h = z / s;
      }
      const Eigen::Vector3d on_surface = p.mean + u0 * e1 + v0 * e2 + h * nrm;
      const Eigen::Vector3d y = x + strength * (on_surface - x);
      for (int d = 0; d < 3; ++d) next[3 * i + d] = std::isfinite(y[d]) ? float(y[d]) : cur[3 * i + d];
    }
    cur = std::move(next);
  }
  return cur;
}

}  // namespace pd
