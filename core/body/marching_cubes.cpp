#include "core/body/marching_cubes.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace pd {

namespace {

// Cube corner c = dx | dy << 1 | dz << 2. Faces list their corners counter-
// clockwise seen from outside the cube (outward normal by the right-hand rule).
const int kFaces[6][4] = {
    {0, 4, 6, 2},  // -x: (0,0,0) (0,0,1) (0,1,1) (0,1,0)
    {1, 3, 7, 5},  // +x
    {0, 1, 5, 4},  // -y
    {2, 6, 7, 3},  // +y
    {0, 2, 3, 1},  // -z
    {4, 5, 7, 6},  // +z
};

}  // namespace

TriMesh marching_cubes(const std::vector<float>& field_in, int nx, int ny, int nz,
                       const std::array<double, 3>& origin, double h) {
  // Values exactly at the iso level would put several crossings on one corner.
  std::vector<float> f(field_in);
  for (float& v : f)
    if (std::fabs(v) < 1e-7f) v = 1e-7f;
  auto id = [&](int x, int y, int z) { return static_cast<int64_t>(x) + static_cast<int64_t>(nx) * (y + static_cast<int64_t>(ny) * z); };
  TriMesh mesh;
  std::unordered_map<int64_t, int> edge_vertex;  // key: 3 * low grid point + axis
  edge_vertex.reserve(1 << 16);
  auto vertex_on = [&](int64_t a, int64_t b, int axis, int x, int y, int z) {
    int64_t key = 3 * std::min(a, b) + axis;
    auto it = edge_vertex.find(key);
    if (it != edge_vertex.end()) return it->second;
    int64_t lo = std::min(a, b), hi = std::max(a, b);
    double fa = f[lo], fb = f[hi];
    double t = fa / (fa - fb);
    std::array<double, 3> p = {origin[0] + h * x, origin[1] + h * y, origin[2] + h * z};
    p[axis] += h * t;
    int idx = static_cast<int>(mesh.vertices.size());
    mesh.vertices.push_back(p);
    edge_vertex.emplace(key, idx);
    return idx;
  };
  for (int z = 0; z + 1 < nz; ++z)
    for (int y = 0; y + 1 < ny; ++y)
      for (int x = 0; x + 1 < nx; ++x) {
        int64_t cid[8];
        float cv[8];
        int inside_mask = 0;
        for (int c = 0; c < 8; ++c) {
          cid[c] = id(x + (c & 1), y + ((c >> 1) & 1), z + ((c >> 2) & 1));
          cv[c] = f[cid[c]];
          if (cv[c] < 0) inside_mask |= 1 << c;
        }
        if (inside_mask == 0 || inside_mask == 255) continue;
        // Local edge of corners (a, b) -> index into next_of (keyed a*8+b, unordered).
        int next_of[64];
        std::fill(next_of, next_of + 64, -1);
        auto ekey = [](int a, int b) { return std::min(a, b) * 8 + std::max(a, b); };
        for (const auto& face : kFaces) {
          bool in[4];
          float v[4];
          for (int k = 0; k < 4; ++k) {
            in[k] = cv[face[k]] < 0;
            v[k] = cv[face[k]];
          }
          // Edge k joins corner k and k+1. Crossing types along the CCW walk.
          int out_in[2], in_out[2], n_oi = 0, n_io = 0;
          for (int k = 0; k < 4; ++k) {
            bool a = in[k], b = in[(k + 1) % 4];
            if (!a && b) out_in[n_oi++] = k;
            if (a && !b) in_out[n_io++] = k;
          }
          if (n_oi == 0) continue;
          auto link = [&](int e_from, int e_to) {
            int a0 = face[e_from], a1 = face[(e_from + 1) % 4];
            int b0 = face[e_to], b1 = face[(e_to + 1) % 4];
            next_of[ekey(a0, a1)] = ekey(b0, b1);
          };
          if (n_oi == 1) {
            link(out_in[0], in_out[0]);
          } else {
            // Alternating corners: the bilinear saddle value decides whether the
            // inside corners connect across the face.
            double saddle = (static_cast<double>(v[0]) * v[2] - static_cast<double>(v[1]) * v[3]) /
                            (static_cast<double>(v[0]) + v[2] - v[1] - v[3]);
            bool inside_connected = saddle < 0;
            for (int q = 0; q < 2; ++q) {
              int e = out_in[q];
              if (!inside_connected) {
                link(e, (e + 1) % 4);  // around the inside corner e+1
              } else {
                link(e, (e + 3) % 4);  // around the outside corner e
              }
            }
          }
        }
        // Chain loops.
        bool used[64] = {false};
        for (int s = 0; s < 64; ++s) {
          if (next_of[s] < 0 || used[s]) continue;
          int loop[16], n = 0;
          int e = s;
          while (!used[e] && n < 16) {
            used[e] = true;
            int a = e / 8, b = e % 8;
            int axis = (a ^ b) == 1 ? 0 : ((a ^ b) == 2 ? 1 : 2);
            int lo = std::min(a, b);
            loop[n++] = vertex_on(cid[a], cid[b], axis, x + (lo & 1), y + ((lo >> 1) & 1), z + ((lo >> 2) & 1));
            e = next_of[e];
            if (e < 0) break;
          }
          for (int k = 1; k + 1 < n; ++k) mesh.faces.push_back({loop[0], loop[k], loop[k + 1]});
        }
      }
  return mesh;
}

bool is_watertight(const std::vector<std::array<int, 3>>& faces, int num_vertices) {
  std::unordered_map<int64_t, int> directed;
  directed.reserve(faces.size() * 3);
  for (const auto& f : faces)
    for (int k = 0; k < 3; ++k) {
      int a = f[k], b = f[(k + 1) % 3];
      if (a == b || a < 0 || b < 0 || a >= num_vertices || b >= num_vertices) return false;
      if (++directed[static_cast<int64_t>(a) * num_vertices + b] > 1) return false;
    }
  for (const auto& [key, count] : directed) {
    int64_t a = key / num_vertices, b = key % num_vertices;
    if (!directed.count(b * num_vertices + a)) return false;
  }
  return !faces.empty();
}

}  // namespace pd
