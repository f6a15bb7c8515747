// PCA normals, spacing, body-outward directions (see point_normals.h).
#include "core/export/point_normals.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Eigenvalues>

#include "core/util/error.h"

namespace pd {

std::vector<float> estimate_normals(const std::vector<float>& points, int k, const std::vector<float>& outward) {
  const size_t n = points.size() / 3;
  if (!outward.empty() && outward.size() != points.size()) throw_error("normals", "outward directions must be N*3");
  std::vector<float> normals(points.size(), 0.0f);
  if (n == 0) return normals;
  double centroid[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i)
    for (int d = 0; d < 3; ++d) centroid[d] += points[3 * i + d] / double(n);
  PointIndex index(points);
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  for (size_t i = 0; i < n; ++i) {
    index.nearest(&points[3 * i], std::max(k, 3), ids, d2);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (uint32_t j : ids) mean += Eigen::Vector3d(points[3 * j], points[3 * j + 1], points[3 * j + 2]);
    mean /= double(ids.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (uint32_t j : ids) {
      Eigen::Vector3d e = Eigen::Vector3d(points[3 * j], points[3 * j + 1], points[3 * j + 2]) - mean;
      cov += e * e.transpose();
    }
    Eigen::Vector3d nrm(0, 0, 1);
    if (ids.size() >= 3) {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
      nrm = eig.eigenvectors().col(0);  // eigenvalues ascending
    }
    Eigen::Vector3d out = outward.empty()
                              ? Eigen::Vector3d(points[3 * i] - centroid[0], points[3 * i + 1] - centroid[1],
                                                points[3 * i + 2] - centroid[2])
                              : Eigen::Vector3d(outward[3 * i], outward[3 * i + 1], outward[3 * i + 2]);
    if (nrm.dot(out) < 0) nrm = -nrm;
    nrm.normalize();
    if (!std::isfinite(nrm.x()) || !std::isfinite(nrm.y()) || !std::isfinite(nrm.z())) nrm = Eigen::Vector3d(0, 0, 1);
    for (int d = 0; d < 3; ++d) normals[3 * i + d] = float(nrm[d]);
  }
  return normals;
}

std::vector<float> outward_from_body(const std::vector<float>& points, const std::vector<float>& body_vertices,
                                     const std::vector<float>& body_normals) {
  if (body_vertices.size() != body_normals.size() || body_vertices.empty())
    throw_error("normals", "body vertices and normals must both be V*3, V >= 1");
  PointIndex body(body_vertices);
  std::vector<float> out(points.size());
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  for (size_t i = 0; i < points.size() / 3; ++i) {
    body.nearest(&points[3 * i], 1, ids, d2);
    const uint32_t b = ids[0];
    float dir[3], len = 0;
    for (int d = 0; d < 3; ++d) {
      dir[d] = points[3 * i + d] - body_vertices[3 * b + d];
      len += dir[d] * dir[d];
    }
    len = std::sqrt(len);
    for (int d = 0; d < 3; ++d) out[3 * i + d] = body_normals[3 * b + d] + (len > 1e-6f ? dir[d] / len : 0.0f);
  }
  return out;
}

double mean_spacing(const std::vector<float>& points, int k) {
  const size_t n = points.size() / 3;
  if (n < 2) return 0.0;
  PointIndex index(points);
  std::vector<uint32_t> ids;
  std::vector<float> d2;
  double total = 0;
  for (size_t i = 0; i < n; ++i) {
    index.nearest(&points[3 * i], k + 1, ids, d2);
    double s = 0;
    for (size_t j = 1; j < d2.size(); ++j) s += std::sqrt(double(d2[j]));
    total += s / double(d2.size() - 1);
  }
  return total / double(n);
}

}  // namespace pd
