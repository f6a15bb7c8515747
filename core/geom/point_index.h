// Nearest neighbours on a point cloud: a k-d tree (nanoflann, header-only) over N*3 floats.
// Torch-free: the export's normals and spacing, the cloud measures of core/geom/cloud_surface.h
// and the evaluations share this one index.
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

namespace pd {

class PointIndex {
 public:
  explicit PointIndex(std::vector<float> points);  // N*3 (N >= 1)
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  size_t size() const;
  // The min(k, N) nearest points of `query` (3 floats), closest first: ids and squared distances.
  void nearest(const float* query, int k, std::vector<uint32_t>& ids, std::vector<float>& dist2) const;
  // Squared distance to the nearest point.
  float nearest_dist2(const float* query) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pd
