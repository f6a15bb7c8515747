// Marching cubes over a regular grid, without a case table: each cube face
// decides its own iso-segments (asymptotic decider on the face's four corner
// values), so the two cells sharing a face always agree and the mesh is
// watertight, manifold and consistently oriented whenever the surface stays
// inside the grid. Segments chain into loops that are fan-triangulated.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace pd {

struct TriMesh {
  std::vector<std::array<double, 3>> vertices;
  std::vector<std::array<int, 3>> faces;  // counter-clockwise seen from outside
};

// field: values at grid points, index x + nx * (y + ny * z); inside is f < 0.
// Point (x, y, z) lies at origin + spacing * (x, y, z). Normals of the output
// point towards f > 0.
TriMesh marching_cubes(const std::vector<float>& field, int nx, int ny, int nz,
                       const std::array<double, 3>& origin, double spacing);

// Every edge shared by exactly two faces, traversed in opposite directions.
bool is_watertight(const std::vector<std::array<int, 3>>& faces, int num_vertices);

}  // namespace pd
