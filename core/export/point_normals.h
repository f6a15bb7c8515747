// What the export builds on a point cloud's nearest neighbours (core/geom/point_index.h):
// normals by PCA of the k nearest points, the cloud's mean spacing, colours carried to the
// nearest point. Torch-free; points are N*3 floats (metres, world frame).
#pragma once
#include <cstdint>
#include <vector>

#include "core/geom/point_index.h"

namespace pd {

// Unit normal per point: the eigenvector of the smallest eigenvalue of the covariance of its k
// nearest points (itself included), flipped so that dot(normal, outward_i) >= 0. `outward`: N*3
// directions (need not be unit), or empty: away from the cloud's centroid.
std::vector<float> estimate_normals(const std::vector<float>& points, int k, const std::vector<float>& outward = {});

// For outfit points over a posed body (vertices and unit vertex normals V*3): per point the
// normal of its nearest body vertex plus the unit direction from that vertex to the point - what
// "away from the body" means for estimate_normals (the second term decides where the body normal
// is tangential, e.g. a skirt between the legs).
std::vector<float> outward_from_body(const std::vector<float>& points, const std::vector<float>& body_vertices,
                                     const std::vector<float>& body_normals);

// Mean over points of the mean distance to their k nearest other points (metres); 0 for N < 2.
double mean_spacing(const std::vector<float>& points, int k = 6);

}  // namespace pd
