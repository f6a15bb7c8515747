// The k-d tree of a point cloud (see point_index.h).
#include "core/geom/point_index.h"

#include <nanoflann.hpp>

#include "core/util/error.h"

namespace pd {

namespace {
struct CloudAdaptor {
  std::vector<float> pts;
  size_t kdtree_get_point_count() const { return pts.size() / 3; }
  float kdtree_get_pt(size_t i, size_t d) const { return pts[3 * i + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};
using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3,
                                                 uint32_t>;
}  // namespace

struct PointIndex::Impl {
  CloudAdaptor cloud;
  std::unique_ptr<Tree> tree;
};

PointIndex::PointIndex(std::vector<float> points) : impl_(std::make_unique<Impl>()) {
  if (points.size() < 3 || points.size() % 3 != 0) throw_error("point index", "expected N*3 floats with N >= 1");
  impl_->cloud.pts = std::move(points);
  impl_->tree = std::make_unique<Tree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
}
PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
size_t PointIndex::size() const { return impl_->cloud.kdtree_get_point_count(); }

void PointIndex::nearest(const float* q, int k, std::vector<uint32_t>& ids, std::vector<float>& dist2) const {
  const size_t kk = std::min<size_t>(size_t(std::max(k, 1)), size());
  ids.resize(kk);
  dist2.resize(kk);
  const size_t got = impl_->tree->knnSearch(q, kk, ids.data(), dist2.data());
  ids.resize(got);
  dist2.resize(got);
}

float PointIndex::nearest_dist2(const float* q) const {
  uint32_t id = 0;
  float d2 = 0;
  impl_->tree->knnSearch(q, 1, &id, &d2);
  return d2;
}

}  // namespace pd
