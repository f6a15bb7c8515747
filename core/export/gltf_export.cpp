// glTF 2.0 binary of the body and outfit (see gltf_export.h).
#include "core/export/gltf_export.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <sstream>

#include <tiny_gltf.h>

#include "core/util/error.h"
#include "core/util/files.h"

namespace pd {

float srgb_to_linear(uint8_t c) {
  const double x = c / 255.0;
  return float(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
}

void strongest_four_weights(const std::vector<float>& weights, std::vector<uint8_t>& joints4, std::vector<float>& weights4) {
  const size_t V = weights.size() / kNumJoints;
  joints4.assign(4 * V, 0);
  weights4.assign(4 * V, 0.0f);
  std::array<int, kNumJoints> order;
  for (size_t v = 0; v < V; ++v) {
    const float* w = &weights[v * kNumJoints];
    std::iota(order.begin(), order.end(), 0);
    std::partial_sort(order.begin(), order.begin() + 4, order.end(), [&](int a, int b) {
      return w[a] > w[b] || (w[a] == w[b] && a < b);
    });
    float sum = 0;
    for (int k = 0; k < 4; ++k) sum += std::max(w[order[k]], 0.0f);
    for (int k = 0; k < 4; ++k) {
      joints4[4 * v + k] = uint8_t(order[k]);
      weights4[4 * v + k] = sum > 0 ? std::max(w[order[k]], 0.0f) / sum : (k == 0 ? 1.0f : 0.0f);
    }
    // The largest takes the float rounding residue, so the four sum to 1 as floats.
    weights4[4 * v] = 1.0f - (weights4[4 * v + 1] + weights4[4 * v + 2] + weights4[4 * v + 3]);
    // A slot of zero weight names joint 0 (glTF: a joint used with zero weight should be 0).
    for (int k = 1; k < 4; ++k)
      if (weights4[4 * v + k] == 0.0f) joints4[4 * v + k] = 0;
  }
}

namespace {

// Unit quaternion (x, y, z, w) of an axis-angle vector (radians).
std::array<float, 4> quaternion_of(const float* aa) {
  const double x = aa[0], y = aa[1], z = aa[2];
  const double angle = std::sqrt(x * x + y * y + z * z);
  // sin(angle/2)/angle, with its series below 1e-6 rad.
  const double s = angle < 1e-6 ? 0.5 - angle * angle / 48.0 : std::sin(0.5 * angle) / angle;
  std::array<double, 4> q{x * s, y * s, z * s, std::cos(0.5 * angle)};
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return {float(q[0] / n), float(q[1] / n), float(q[2] / n), float(q[3] / n)};
}

class GlbBuilder {
 public:
  explicit GlbBuilder(std::string where) : where_(std::move(where)) {
    m.asset.version = "2.0";
    m.asset.generator = "PointDrape";
    m.buffers.emplace_back();
  }

  // Raw bytes into the buffer (4-byte aligned) as a new buffer view; returns its index.
  int view(const void* data, size_t bytes, int target) {
    auto& buf = m.buffers[0].data;
    while (buf.size() % 4) buf.push_back(0);
    tinygltf::BufferView bv;
    bv.buffer = 0;
    bv.byteOffset = buf.size();
    bv.byteLength = bytes;
    if (target) bv.target = target;
    const auto* p = static_cast<const unsigned char*>(data);
    buf.insert(buf.end(), p, p + bytes);
    m.bufferViews.push_back(bv);
    return int(m.bufferViews.size()) - 1;
  }

  // Float accessor of `components` per element (type: TINYGLTF_TYPE_*); with bounds when asked
  // (required for POSITION and animation inputs), computed from the floats written.
  int floats(const std::vector<float>& v, int components, int type, int target, bool bounds) {
    if (v.empty() || v.size() % components) throw_error(where_, "an empty or ragged float array");
    for (float x : v)
      if (!std::isfinite(x)) throw_error(where_, "a NaN or infinite value in the export");
    tinygltf::Accessor a;
    a.bufferView = view(v.data(), v.size() * sizeof(float), target);
    a.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
    a.count = v.size() / components;
    a.type = type;
    if (bounds) {
      a.minValues.assign(components, std::numeric_limits<double>::infinity());
      a.maxValues.assign(components, -std::numeric_limits<double>::infinity());
      for (size_t i = 0; i < v.size(); ++i) {
        a.minValues[i % components] = std::min<double>(a.minValues[i % components], v[i]);
        a.maxValues[i % components] = std::max<double>(a.maxValues[i % components], v[i]);
      }
    }
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
  }

  int indices(const std::vector<uint32_t>& ids, uint32_t vertex_count) {
    for (uint32_t i : ids)
      if (i >= vertex_count) throw_error(where_, "a face index out of range");
    tinygltf::Accessor a;
    a.bufferView = view(ids.data(), ids.size() * 4, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
    a.count = ids.size();
    a.type = TINYGLTF_TYPE_SCALAR;
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
  }

  int joints(const std::vector<uint8_t>& j4) {
    tinygltf::Accessor a;
    a.bufferView = view(j4.data(), j4.size(), TINYGLTF_TARGET_ARRAY_BUFFER);
    a.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE;
    a.count = j4.size() / 4;
    a.type = TINYGLTF_TYPE_VEC4;
    m.accessors.push_back(a);
    return int(m.accessors.size()) - 1;
  }

  int material(const std::string& name, const std::array<float, 3>& color, bool double_sided) {
    tinygltf::Material mat;
    mat.name = name;
    mat.pbrMetallicRoughness.baseColorFactor = {color[0], color[1], color[2], 1.0};
    mat.pbrMetallicRoughness.metallicFactor = 0.0;
    mat.pbrMetallicRoughness.roughnessFactor = 0.9;
    mat.doubleSided = double_sided;
    m.materials.push_back(mat);
    return int(m.materials.size()) - 1;
  }

  int node(tinygltf::Node n) {
    m.nodes.push_back(std::move(n));
    return int(m.nodes.size()) - 1;
  }

  tinygltf::Model m;

 private:
  std::string where_;
};

constexpr int kVec3 = TINYGLTF_TYPE_VEC3;
constexpr int kArray = TINYGLTF_TARGET_ARRAY_BUFFER;

// Per-frame morph targets (frame f - frame 0, f >= 1) of `frames` (each V*3) for a primitive.
void add_frame_targets(GlbBuilder& b, tinygltf::Primitive& prim, tinygltf::Mesh& mesh,
                       const std::vector<std::vector<float>>& frames) {
  for (size_t f = 1; f < frames.size(); ++f) {
    std::vector<float> d(frames[f].size());
    for (size_t i = 0; i < d.size(); ++i) d[i] = frames[f][i] - frames[0][i];
    prim.targets.push_back({{"POSITION", b.floats(d, 3, kVec3, kArray, true)}});
  }
  if (frames.size() > 1) mesh.weights.assign(frames.size() - 1, 0.0);
}

// A mesh of one primitive, its per-frame morph targets (none for fewer than 2 frames) and a node
// showing it; returns the node.
int add_mesh_node(GlbBuilder& b, tinygltf::Primitive prim, const std::string& name,
                    const std::vector<std::vector<float>>& frames) {
  tinygltf::Mesh mesh;
  mesh.name = name;
  add_frame_targets(b, prim, mesh, frames);
  mesh.primitives.push_back(prim);
  b.m.meshes.push_back(mesh);
  tinygltf::Node n;
  n.name = name;
  n.mesh = int(b.m.meshes.size()) - 1;
  return b.node(n);
}

}  // namespace

std::string glb_bytes(const GlbScene& s, const std::string& where) {
  const GlbBody& body = s.body;
  const size_t V = body.bind_vertices.size() / 3;
  const size_t F = s.frames.size();
  if (F == 0) throw_error(where, "no frames to export");
  if (V == 0 || body.weights.size() != V * kNumJoints || body.rest_joints.size() != 3 * kNumJoints ||
      body.faces.empty() || body.faces.size() % 3 || (!body.bind_normals.empty() && body.bind_normals.size() != 3 * V))
    throw_error(where, "inconsistent body arrays (vertices, weights, joints, faces, normals)");
  const GlbOutfit& o = s.outfit;
  if (!o.points.empty() && o.points.size() != F) throw_error(where, "outfit points must be given for every frame");
  const size_t N = o.points.empty() ? 0 : o.points[0].size() / 3;
  for (const auto& p : o.points)
    if (p.size() != 3 * N || N == 0) throw_error(where, "every frame must have the same, non-zero number of points");
  if (N && (o.rgb.size() != 3 * N || (!o.normals.empty() && o.normals.size() != 3 * N)))
    throw_error(where, "outfit colours / normals must be N*3");
  const bool with_mesh = o.mesh.num_faces() > 0;
  if (with_mesh && o.mesh_vertices.size() != F) throw_error(where, "outfit mesh vertices must be given for every frame");
  for (const auto& mv : o.mesh_vertices)
    if (mv.size() != o.mesh.vertices.size()) throw_error(where, "every frame's mesh must have the mesh's vertex count");
  if (!(s.fps > 0) || !std::isfinite(s.fps)) throw_error(where, "fps must be positive");

  GlbBuilder b(where);
  tinygltf::Model& m = b.m;

  // Joints: node j = joint j; local rest offsets, frame 0's rotations.
  const BodyParams& p0 = s.frames[0];
  for (int j = 0; j < kNumJoints; ++j) {
    tinygltf::Node n;
    n.name = kSmplJointNames[j];
    const int parent = kSmplParents[j];
    for (int d = 0; d < 3; ++d)
      n.translation.push_back(parent < 0 ? body.rest_joints[d] + p0.trans[d]
                                         : body.rest_joints[3 * j + d] - body.rest_joints[3 * parent + d]);
    const auto q = quaternion_of(&p0.pose[3 * j]);
    n.rotation = {q[0], q[1], q[2], q[3]};
    b.node(n);
  }
  for (int j = 1; j < kNumJoints; ++j) m.nodes[kSmplParents[j]].children.push_back(j);

  // Skin.
  std::vector<float> ibm(16 * kNumJoints, 0.0f);
  for (int j = 0; j < kNumJoints; ++j) {
    float* M = &ibm[16 * j];
    M[0] = M[5] = M[10] = M[15] = 1.0f;  // column-major: translation in elements 12..14
    for (int d = 0; d < 3; ++d) M[12 + d] = -body.rest_joints[3 * j + d];
  }
  tinygltf::Skin skin;
  skin.name = "smpl";
  skin.inverseBindMatrices = b.floats(ibm, 16, TINYGLTF_TYPE_MAT4, 0, false);
  skin.skeleton = 0;
  for (int j = 0; j < kNumJoints; ++j) skin.joints.push_back(j);
  m.skins.push_back(skin);

  // Body mesh.
  {
    std::vector<uint8_t> j4;
    std::vector<float> w4;
    strongest_four_weights(body.weights, j4, w4);
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] = b.floats(body.bind_vertices, 3, kVec3, kArray, true);
    if (!body.bind_normals.empty()) prim.attributes["NORMAL"] = b.floats(body.bind_normals, 3, kVec3, kArray, false);
    prim.attributes["JOINTS_0"] = b.joints(j4);
    prim.attributes["WEIGHTS_0"] = b.floats(w4, 4, TINYGLTF_TYPE_VEC4, kArray, false);
    prim.indices = b.indices(std::vector<uint32_t>(body.faces.begin(), body.faces.end()), uint32_t(V));
    prim.material = b.material("body", {0.75f, 0.72f, 0.70f}, false);
    m.nodes[add_mesh_node(b, prim, "body", {})].skin = 0;
  }

  std::vector<int> morph_nodes;
  // Outfit points.
  if (N) {
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_POINTS;
    prim.attributes["POSITION"] = b.floats(o.points[0], 3, kVec3, kArray, true);
    if (!o.normals.empty()) prim.attributes["NORMAL"] = b.floats(o.normals, 3, kVec3, kArray, false);
    std::vector<float> rgb(o.rgb.size());  // COLOR_0 is linear
    for (size_t i = 0; i < rgb.size(); ++i) rgb[i] = srgb_to_linear(o.rgb[i]);
    prim.attributes["COLOR_0"] = b.floats(rgb, 3, kVec3, kArray, false);
    prim.material = b.material("outfit_points", {1.0f, 1.0f, 1.0f}, false);
    morph_nodes.push_back(add_mesh_node(b, prim, "outfit_points", o.points));
  }
  // Outfit mesh.
  if (with_mesh) {
    tinygltf::Primitive prim;
    prim.mode = TINYGLTF_MODE_TRIANGLES;
    prim.attributes["POSITION"] = b.floats(o.mesh_vertices[0], 3, kVec3, kArray, true);
    prim.indices = b.indices(std::vector<uint32_t>(o.mesh.faces.begin(), o.mesh.faces.end()),
                             uint32_t(o.mesh.num_vertices()));
    prim.material = b.material("outfit_mesh", o.mesh_color, true);
    morph_nodes.push_back(add_mesh_node(b, prim, "outfit_mesh", o.mesh_vertices));
  }

  // Animation.
  if (F > 1) {
    tinygltf::Animation anim;
    anim.name = "pose";
    std::vector<float> times(F);
    for (size_t f = 0; f < F; ++f) times[f] = float(double(f) / s.fps);
    const int input = b.floats(times, 1, TINYGLTF_TYPE_SCALAR, 0, true);
    auto channel = [&](int node, const std::string& path, int output, const std::string& interpolation) {
      tinygltf::AnimationSampler smp;
      smp.input = input;
      smp.output = output;
      smp.interpolation = interpolation;
      anim.samplers.push_back(smp);
      tinygltf::AnimationChannel ch;
      ch.sampler = int(anim.samplers.size()) - 1;
      ch.target_node = node;
      ch.target_path = path;
      anim.channels.push_back(ch);
    };
    for (int j = 0; j < kNumJoints; ++j) {
      std::vector<float> q(4 * F);
      for (size_t f = 0; f < F; ++f) {
        auto qf = quaternion_of(&s.frames[f].pose[3 * j]);
        // Same hemisphere as the previous key, so LINEAR (slerp) takes the short way.
        if (f > 0 && qf[0] * q[4 * f - 4] + qf[1] * q[4 * f - 3] + qf[2] * q[4 * f - 2] + qf[3] * q[4 * f - 1] < 0)
          for (float& c : qf) c = -c;
        std::copy(qf.begin(), qf.end(), q.begin() + 4 * f);
      }
      channel(j, "rotation", b.floats(q, 4, TINYGLTF_TYPE_VEC4, 0, false), "LINEAR");
    }
    std::vector<float> root(3 * F);
    for (size_t f = 0; f < F; ++f)
      for (int d = 0; d < 3; ++d) root[3 * f + d] = body.rest_joints[d] + s.frames[f].trans[d];
    channel(0, "translation", b.floats(root, 3, kVec3, 0, false), "LINEAR");
    // Morph weights: key f shows frame f (one-hot over the F-1 targets; frame 0 = all zero).
    std::vector<float> w(F * (F - 1), 0.0f);
    for (size_t f = 1; f < F; ++f) w[f * (F - 1) + (f - 1)] = 1.0f;
    for (int node : morph_nodes) channel(node, "weights", b.floats(w, 1, TINYGLTF_TYPE_SCALAR, 0, false), "STEP");
    m.animations.push_back(anim);
  }

  tinygltf::Scene scene;
  scene.name = "pointdrape";
  scene.nodes.push_back(0);
  for (int i = kNumJoints; i < int(m.nodes.size()); ++i) scene.nodes.push_back(i);
  m.scenes.push_back(scene);
  m.defaultScene = 0;

  std::ostringstream out;
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToStream(&m, out, false, true)) throw_error(where, "tinygltf could not serialise the scene");
  return out.str();
}

void write_glb(const std::string& path, const GlbScene& scene) { write_file_atomic(path, glb_bytes(scene, path)); }

}  // namespace pd
