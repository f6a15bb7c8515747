// glTF 2.0 binary (.glb) of a posed, skinned body and its outfit (tinygltf). Torch-free.
// Layout (docs/FORMATS.md "glTF export"):
//  * nodes 0..23: SMPL's joints (kSmplJointNames), children by kSmplParents; node 0, the pelvis,
//    a scene root with translation = its rest position + trans; every joint node's rotation is the
//    pose's axis-angle as a quaternion, its translation the rest offset to its parent;
//  * node 24 "body": the body mesh in its bind pose (the shaped T-pose, world frame: metres, +Y up,
//    facing +Z), POSITION/NORMAL/JOINTS_0/WEIGHTS_0 (the 4 strongest skinning weights per vertex,
//    renormalised), skin 0 over the joint nodes with inverse bind matrices = translation by
//    -rest joint (SMPL's pose correctives are not carried);
//  * node 25 "outfit_points": the outfit points as a POINTS primitive with COLOR_0 (and NORMAL);
//  * node 26 "outfit_mesh": the reconstructed outfit mesh as TRIANGLES (when given).
// With more than one frame: animation "pose" - per frame (time f / fps) every joint's rotation
// and the pelvis translation (LINEAR), and the outfit re-draped per frame as morph targets of
// both outfit meshes (target f-1 = frame f minus frame 0), their weights one-hot per frame with
// STEP interpolation.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/body/body.h"
#include "core/io/obj.h"

namespace pd {

struct GlbBody {
  std::vector<float> bind_vertices;  // V*3, the shaped T-pose (world frame, trans 0)
  std::vector<float> bind_normals;   // V*3 unit (empty: no NORMAL attribute)
  std::vector<unsigned> faces;       // F*3
  std::vector<float> rest_joints;    // 24*3, joints of the shaped T-pose
  std::vector<float> weights;        // V*24 skinning weights (rows sum to 1)
};

struct GlbOutfit {
  std::vector<std::vector<float>> points;  // per frame N*3 world (same N every frame)
  std::vector<float> normals;              // N*3 unit of frame 0 (empty: none)
  std::vector<uint8_t> rgb;                // N*3
  TriMesh mesh;                            // frame 0 (no faces: no mesh node)
  std::vector<std::vector<float>> mesh_vertices;  // per frame V*3 (frame 0 = mesh.vertices)
  std::array<float, 3> mesh_color{0.7f, 0.7f, 0.7f};  // base colour of the mesh's material, linear
};

struct GlbScene {
  GlbBody body;
  std::vector<BodyParams> frames;  // >= 1; frame 0 is the nodes' pose (betas: the body's, unused)
  double fps = 30.0;
  GlbOutfit outfit;
};

// The 4 largest of 24 weights per vertex, renormalised to sum 1: joints V*4 and weights V*4 (a
// slot of zero weight names joint 0).
void strongest_four_weights(const std::vector<float>& weights, std::vector<uint8_t>& joints4,
                            std::vector<float>& weights4);

// An sRGB byte as a linear value in [0, 1] (glTF colours are linear).
float srgb_to_linear(uint8_t c);

// Serialised .glb bytes; pd::Error naming `where` for inconsistent sizes.
std::string glb_bytes(const GlbScene& scene, const std::string& where);
// Atomic (temp + rename).
void write_glb(const std::string& path, const GlbScene& scene);

}  // namespace pd
