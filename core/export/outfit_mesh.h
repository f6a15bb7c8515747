// A triangle mesh of the outfit from its points: Poisson surface reconstruction (CGAL's
// Poisson_reconstruction_function, Kazhdan et al. 2006, with CGAL's Delaunay surface mesher) on
// the points with oriented normals, then trimmed by point density: a triangle whose centroid is
// farther than `trim_spacings` x the cloud's mean spacing from every point is dropped (Poisson
// closes the openings of a garment - neck, cuffs, waist, hem - with surface that has no points).
#pragma once
#include <string>
#include <vector>

#include "core/io/obj.h"

namespace pd {

struct OutfitMeshOptions {
  int normal_neighbours = 12;  // k of the PCA normals (point_normals.h)
  int spacing_neighbours = 6;  // k of the mean spacing
  double trim_spacings = 1.5;  // density trim distance, in mean spacings (docs/BENCHMARKS.md "Export")
  // CGAL surface mesher criteria: minimum triangle angle (degrees), maximum triangle size and
  // maximum distance to the implicit surface, both in mean spacings.
  double mesher_angle_deg = 20.0;
  double mesher_radius_spacings = 4.0;
  double mesher_distance_spacings = 0.25;
};

// Whether this build has the Poisson reconstruction (CGAL found at configure time).
bool poisson_available();

// Poisson reconstruction of points (N*3) with unit outward normals (N*3); `spacing` the mean
// spacing (metres). A closed mesh; pd::Error when the reconstruction fails or is unavailable.
TriMesh poisson_reconstruct(const std::vector<float>& points, const std::vector<float>& normals, double spacing,
                            const OutfitMeshOptions& options = {});

// `mesh` without the triangles whose centroid lies farther than `max_distance` (metres) from every
// point of `points` (N*3), and without the vertices no triangle uses (vertex order kept).
TriMesh trim_far_triangles(const TriMesh& mesh, const std::vector<float>& points, double max_distance);

// Poisson + density trim; `normals` empty: estimated (PCA, away from the centroid).
TriMesh reconstruct_outfit_mesh(const std::vector<float>& points, const std::vector<float>& normals,
                                const OutfitMeshOptions& options = {});

}  // namespace pd
