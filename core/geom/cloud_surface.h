// What a point cloud says about the surface it samples, from each point's k nearest points (a
// PointIndex) and their best-fit plane (PCA: the plane through their mean, normal to the
// covariance's smallest-eigenvalue direction). Torch-free; points are N*3 floats, metres.
#pragma once
#include <vector>

namespace pd {

// Local thickness: per point, the RMS distance of its k nearest points (itself included) to their
// best-fit plane; the cloud's thickness is the median over points (0 for fewer than 3 points).
// A cloud sampled exactly from a smooth surface has ~0 (its curvature over the neighbourhood only);
// noise across the surface adds its RMS. `per_point` (optional) receives the N values.
double cloud_thickness(const std::vector<float>& points, int k = 16, std::vector<float>* per_point = nullptr);

// Per point, the unit normal of its k nearest points' best-fit plane (itself included), N*3 floats;
// the sign is arbitrary (a plane's two sides). Fewer than 3 points: all zero.
std::vector<float> cloud_normals(const std::vector<float>& points, int k = 16);

// Moves each point by `strength` (0..1) of its distance to the local surface of its k nearest
// points (itself included): a quadric height field z = f(x, y) fitted by least squares in their
// PCA frame (the plane when the neighbours are too few or degenerate for a quadric), so that a
// curved surface is not flattened; `iterations` times, each from the previous result. Sharpens a
// cloud that scatters across its surface. Fewer than 3 points are returned as they are.
std::vector<float> project_to_local_surfaces(const std::vector<float>& points, int k, double strength = 1.0,
                                             int iterations = 1);

}  // namespace pd
