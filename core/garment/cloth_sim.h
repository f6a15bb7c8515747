// XPBD cloth (Macklin et al. 2016, small steps): per frame a fixed number of
// substeps, one Gauss-Seidel pass over stretch (edge) and bending (edge across
// each interior edge) distance constraints, collision against a moving body
// mesh with a thickness, Coulomb-like friction, velocity damping and clamp.
// Plain C++ (the collision query uses at::parallel_for). Units: metres, s, kg.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "core/garment/garment_mesh.h"
#include "core/garment/mesh_collider.h"

namespace pd {

struct ClothParams {
  float fps = 60;
  int substeps = 12;
  float stretch_compliance = 0.0f;  // m/N (0 = inextensible)
  float bend_compliance = 1.0f;     // m/N on the cross-edge distance constraints
  float density = 0.2f;             // kg/m^2
  float damping = 1.0f;             // 1/s, velocity damping
  float thickness = 0.004f;         // m, collision offset from the body surface
  float friction = 0.5f;
  float max_velocity = 2.0f;        // m/s, velocity clamp
  float gravity = 9.81f;
  float search_radius = 0.02f;      // m, contact search around each vertex per frame
  float attach_stiffness = 0.5f;    // per substep pull of body-bound vertices to their targets (0..1)
};

class ClothSim {
 public:
  ClothSim(const TriMesh& rest, const ClothParams& params);

  // Body collider: faces fixed, positions given per frame. No body = no collision.
  void set_body(const std::vector<float>& positions, const std::vector<int32_t>& faces);
  // Advances one frame (1/fps). `body_next` (same layout as set_body) is where the
  // body is at the end of the frame (linearly interpolated per substep);
  // nullptr keeps it still.
  void step(const std::vector<float>* body_next = nullptr);
  // Extra constraint + collision iterations without dynamics (ends a settle).
  void relax(int iterations);
  // Strain limiting (Provot 1995) to end a settle: sweeps that shorten every
  // edge longer than (1 + max_strain) x rest, interleaved with collision
  // projection, until no edge exceeds the limit (+ 0.005) or `iterations` sweeps ran;
  // then, where the body still holds an edge stretched, strain-only sweeps
  // (up to 8 x `iterations`). Returns the final max_stretch().
  float limit_strain(float max_strain, int iterations);

  void pin(int vertex, bool pinned = true);
  // Binds vertices to the nearest body triangle (barycentric + normal offset):
  // each substep they are pulled towards that point by attach_stiffness, after
  // the stretch constraints (waistbands that follow the body without being
  // stretched by its skinning). Call after set_body.
  // Only triangles facing up by at least `min_normal_y` bind; the normal offset
  // is clamped to `max_offset`. Call once with all lists (long-range
  // constraints are rebuilt from every attached vertex).
  void attach_to_body(const std::vector<int32_t>& vertices, float min_normal_y = -1.0f, float max_offset = 0.01f);
  void set_extra_thickness(const std::vector<float>& per_vertex);  // added to params.thickness
  void set_damping(float d) { params_.damping = d; }
  void set_positions(const std::vector<float>& p);
  void zero_velocities();

  const std::vector<float>& positions() const { return x_; }
  const std::vector<float>& velocities() const { return v_; }
  const std::vector<int32_t>& edges() const { return edges_; }
  const std::vector<float>& rest_lengths() const { return rest_len_; }
  const ClothParams& params() const { return params_; }
  double kinetic_energy() const;    // J
  double potential_energy() const;  // J, gravity relative to y = 0
  float max_stretch() const;        // max over edges of len/rest - 1 (>= 0 part)
  int num_attached() const { return static_cast<int>(att_v_.size()); }
  int num_constraints() const { return static_cast<int>(rest_len_.size() + bend_rest_.size()); }

 private:
  void find_contacts();
  // XPBD distance constraints; with `upper` > 0 only lengths above upper x rest are corrected (to that length).
  void solve_distance(const std::vector<int32_t>& pairs, const std::vector<float>& rest, float compliance, float dt,
                      float upper = 0.0f);
  void solve_contacts(float alpha, float alpha_prev, bool friction);

  ClothParams params_;
  std::vector<int32_t> faces_;
  std::vector<float> x_, v_, p_, w_, mass_;
  std::vector<float> extra_thick_;
  std::vector<int32_t> edges_, bends_;
  std::vector<float> rest_len_, bend_rest_;
  // Body: faces, positions at the frame start and end.
  std::vector<int32_t> body_faces_;
  std::vector<float> body0_, body1_;
  MeshCollider collider_;
  bool body_moved_ = true;
  float roi_lo_[3] = {0, 0, 0}, roi_hi_[3] = {0, 0, 0};
  // Contacts of the current frame (per vertex): triangle, barycentrics, normal.
  std::vector<int32_t> att_v_, att_tri_;
  std::vector<float> att_bary_, att_off_;
  void place_attached(float alpha);
  // Long-range attachments (Kim et al. 2012): each vertex stays within its rest
  // geodesic distance of the nearest attached vertex (no sag under gravity).
  std::vector<int32_t> lra_anchor_, pinned_;
  std::vector<float> lra_len_;
  void build_long_range();
  void solve_long_range();
  std::vector<int32_t> contact_tri_;
  std::vector<float> contact_bary_, contact_n_;
};

}  // namespace pd
