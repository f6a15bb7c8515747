#include "core/eval/make_capture.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <queue>
#include <random>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/fit/body_fit.h"
#include "core/fit/soft_render.h"
#include "core/garment/generate.h"
#include "core/garment/pose_sequences.h"
#include "core/garment/templates.h"
#include "core/geom/camera.h"
#include "core/geom/raster.h"
#include "core/geom/rotation.h"
#include "core/garment/garment_mesh.h"
#include "core/io/image.h"
#include "core/io/ply.h"
#include "core/io/keypoints.h"
#include "core/io/mask.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"
#include "core/util/log.h"
#include "core/util/parallel.h"
#include "core/util/runtime.h"

namespace pd {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kSupersample = 2;          // frames are rendered at 2x and box-filtered
constexpr double kKeypointNoisePx = 1.0;  // OpenPose-like jitter of the projected joints
constexpr double kFrameFill = 0.85;       // person height / frame height (training camera)
constexpr double kDistance = 10.0;        // training camera distance, metres (long lens)
constexpr double kHeldoutElevationDeg = 20.0, kHeldoutDistanceScale = 1.25;
constexpr int kSwayKeys = 6;              // A-pose sway keyframes over the turn (a loop)
constexpr int kSlowStep = 4;              // slow split: frames per keyframe step
constexpr double kSlowYawDeg = 30.0;      // slow split: the body turned a little to the camera's left
constexpr int kTruthGarmentPoints = 8192;   // truth_garment/*.ply: surface points of the simulated garment

uint64_t mix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

// Integer lattice hash -> [0,1).
double hash01(int64_t a, int64_t b, int64_t c, uint64_t salt) {
  uint64_t h = mix(salt ^ mix(uint64_t(a) * 0x9E3779B1ull ^ mix(uint64_t(b) * 0x85EBCA77ull ^ mix(uint64_t(c)))));
  return double(h >> 11) * (1.0 / 9007199254740992.0);
}

void set_joint(std::array<float, 72>& p, int j, double x, double y, double z) {
  p[3 * j] = float(x * kDeg);
  p[3 * j + 1] = float(y * kDeg);
  p[3 * j + 2] = float(z * kDeg);
}

std::array<float, 3> hsv(double h, double s, double v) {
  h = std::fmod(std::fmod(h, 1.0) + 1.0, 1.0) * 6.0;
  const int i = int(h);
  const double f = h - i, p = v * (1 - s), q = v * (1 - s * f), t = v * (1 - s * (1 - f));
  double r, g, b;
  switch (i) {
    case 0: r = v, g = t, b = p; break;
    case 1: r = q, g = v, b = p; break;
    case 2: r = p, g = v, b = t; break;
    case 3: r = p, g = q, b = v; break;
    case 4: r = t, g = p, b = v; break;
    default: r = v, g = p, b = q; break;
  }
  return {float(r), float(g), float(b)};
}

// One fabric: a pattern over rest-pose garment coordinates (metres) in two seeded colours.
struct Fabric {
  enum Kind { Solid, Stripes, Checks, Print } kind = Solid;
  std::array<float, 3> base{}, second{};
  double period = 0.05;     // stripes / checks: metres; print: lattice cell size
  double dot_radius = 0.01;  // print
  int stripe_axis = 1;       // 1 = horizontal bands (rest height), 0 = vertical (rest x)
  uint64_t salt = 0;

  static const char* name(Kind k) {
    static const char* n[] = {"solid", "stripes", "checks", "print"};
    return n[k];
  }
  std::array<float, 3> colour(const float* rest) const {
    const double x = rest[0], y = rest[1], z = rest[2];
    switch (kind) {
      case Solid: return base;
      case Stripes: {
        const double s = (stripe_axis == 1 ? y : x + 0.35 * z) / period;
        return s - std::floor(s) < 0.35 ? second : base;
      }
      case Checks: {
        const int64_t par = int64_t(std::floor(x / period)) + int64_t(std::floor(y / period)) +
                            int64_t(std::floor(z / period));
        return (par & 1) ? second : base;
      }
      case Print: {
        // A jittered lattice of dots (or four-petal flowers) in 3D: the cell's own dot only.
        const int64_t ix = int64_t(std::floor(x / period)), iy = int64_t(std::floor(y / period)),
                      iz = int64_t(std::floor(z / period));
        const double m = 0.5 * period - dot_radius;
        const double cx = (ix + 0.5) * period + (2 * hash01(ix, iy, iz, salt) - 1) * m;
        const double cy = (iy + 0.5) * period + (2 * hash01(ix, iy, iz, salt + 1) - 1) * m;
        const double cz = (iz + 0.5) * period + (2 * hash01(ix, iy, iz, salt + 2) - 1) * m;
        const double dx = x - cx, dy = y - cy, dz = z - cz;
        const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        const double petal = 0.75 + 0.25 * std::cos(4.0 * std::atan2(dy, dx + dz));
        return r < dot_radius * petal ? second : base;
      }
    }
    return base;
  }
};

Fabric random_fabric(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  Fabric f;
  f.kind = Fabric::Kind(std::min(3, int(U(rng) * 4)));
  const double hue = U(rng);
  // Each colour's draws are made one statement at a time, value first, then saturation, then hue:
  // the order GCC gave the arguments of the hsv() calls these were (a call's arguments are
  // unsequenced, and clang, drawing them the other way round, made another capture from a seed).
  {
    const double v = 0.35 + 0.5 * U(rng);
    const double s = 0.35 + 0.5 * U(rng);
    f.base = hsv(hue, s, v);
  }
  // The second colour: a contrasting hue or a light/dark version of the base.
  if (U(rng) < 0.5) {
    const double v = 0.55 + 0.4 * U(rng);
    const double s = 0.2 + 0.6 * U(rng);
    const double h = hue + 0.35 + 0.3 * U(rng);
    f.second = hsv(h, s, v);
  } else {
    const double v = 0.9 + 0.08 * U(rng);
    const double s = 0.1 + 0.2 * U(rng);
    f.second = hsv(hue, s, v);
  }
  f.period = f.kind == Fabric::Print ? 0.035 + 0.03 * U(rng) : 0.03 + 0.06 * U(rng);
  f.dot_radius = f.period * (0.18 + 0.12 * U(rng));
  f.stripe_axis = U(rng) < 0.7 ? 1 : 0;
  f.salt = rng();
  return f;
}

// Rest-mesh distance (metres, along edges) of every vertex to the mesh boundary
// (hems, necklines, cuffs, waistbands): where the seams are sewn.
std::vector<float> seam_distance(const std::vector<float>& V, const std::vector<int32_t>& F) {
  const size_t nv = V.size() / 3;
  std::vector<std::vector<std::pair<int, float>>> adj(nv);
  std::vector<int64_t> keys;
  keys.reserve(F.size());
  for (size_t f = 0; f + 2 < F.size(); f += 3)
    for (int k = 0; k < 3; ++k) {
      int64_t a = F[f + k], b = F[f + (k + 1) % 3];
      if (a > b) std::swap(a, b);
      keys.push_back(a * int64_t(nv) + b);
    }
  std::sort(keys.begin(), keys.end());
  std::vector<float> dist(nv, std::numeric_limits<float>::infinity());
  using Item = std::pair<float, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    const int a = int(keys[i] / int64_t(nv)), b = int(keys[i] % int64_t(nv));
    const float dx = V[3 * a] - V[3 * b], dy = V[3 * a + 1] - V[3 * b + 1], dz = V[3 * a + 2] - V[3 * b + 2];
    const float l = std::sqrt(dx * dx + dy * dy + dz * dz);
    adj[a].push_back({b, l});
    adj[b].push_back({a, l});
    if (j - i == 1)  // a boundary edge
      for (int v : {a, b})
        if (dist[v] != 0.0f) {
          dist[v] = 0.0f;
          queue.push({0.0f, v});
        }
    i = j;
  }
  while (!queue.empty()) {
    auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v]) continue;
    for (auto [w, l] : adj[v])
      if (d + l < dist[w]) {
        dist[w] = d + l;
        queue.push({dist[w], w});
      }
  }
  for (auto& d : dist) d = std::min(d, 1.0f);
  return dist;
}

// Per vertex: the share of a directional light (world direction of travel `L`) reaching
// it, from a shadow map of all meshes with 7x7 percentage-closer filtering (soft edges).
std::vector<std::vector<float>> light_visibility(const std::vector<const std::vector<float>*>& meshes,
                                                 const std::vector<const std::vector<unsigned>*>& faces,
                                                 const std::array<double, 3>& L,
                                                 const std::array<double, 3>& centre) {
  const int S = 320;
  const double far = 20.0, span = 2.6;  // metres seen across the map
  const std::array<double, 3> eye{centre[0] - far * L[0], centre[1] - far * L[1], centre[2] - far * L[2]};
  const Camera cam = Camera::look_at(S, S, S * far / span, eye, centre);
  DepthBuffer map(S, S);
  std::vector<ScreenPoints> screens;
  for (size_t m = 0; m < meshes.size(); ++m) {
    screens.push_back(project_points(cam, *meshes[m]));
    raster_mesh(screens.back(), *faces[m], S, S, 1e-3, "make-capture shadow map",
                [&](const MeshFragment& f) { map.test_and_set(f.pixel, f.depth); });
  }
  const double bias = 0.012;  // metres
  std::vector<std::vector<float>> out(meshes.size());
  for (size_t m = 0; m < meshes.size(); ++m) {
    const ScreenPoints& s = screens[m];
    out[m].resize(s.size());
    for (size_t i = 0; i < s.size(); ++i) {
      const int u = int(std::lround(s.u[i])), v = int(std::lround(s.v[i]));
      int lit = 0, n = 0;
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) {
          const int x = u + dx, y = v + dy;
          ++n;
          if (x < 0 || y < 0 || x >= S || y >= S || s.z[i] <= map.at(x, y) + bias) ++lit;
        }
      out[m][i] = float(lit) / float(n);
    }
  }
  return out;
}

// The state of one frame before the turn: body pose (pelvis orientation zero) and the
// garment vertices the simulator draped on it.
struct Drape {
  std::array<float, 72> pose{};
  std::vector<float> garment;
};

Drape lerp(const Drape& a, const Drape& b, double t) {
  Drape d;
  for (int c = 0; c < 72; ++c) d.pose[c] = float((1 - t) * a.pose[c] + t * b.pose[c]);
  d.garment.resize(a.garment.size());
  for (size_t i = 0; i < a.garment.size(); ++i) d.garment[i] = float((1 - t) * a.garment[i] + t * b.garment[i]);
  return d;
}

struct FramePlan {
  std::string name, split;
  Drape drape;
  double yaw = 0;  // radians about +Y through the root joint
  const Camera* camera = nullptr;
};

double wrap_angle(double a) {
  a = std::fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

std::string frame_name(const std::string& split, int i) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%04d", i);
  return split + "/" + buf;
}

}  // namespace

nlohmann::json make_capture(const MakeCaptureOptions& o, JobContext* ctx) {
  if (o.out.empty()) throw_error("make-capture --out", "an output folder is required");
  if (o.outfit < 0 && !o.random) throw_error("make-capture --outfit", "expected --outfit N (N >= 0) or --random");
  if (o.outfit >= 0 && o.random) throw_error("make-capture --outfit", "give either --outfit N or --random, not both");
  if (o.size < 64 || o.size > 4096) throw_error("make-capture --size", "expected 64..4096 pixels");
  if (o.frames < 1) throw_error("make-capture --frames", "expected at least 1 training frame");
  if (o.heldout_camera < 0 || o.heldout_pose < 0 || o.slow < 0)
    throw_error("make-capture", "--heldout-camera, --heldout-pose and --slow must be >= 0");
  if (!o.outfit_class.empty()) {
    const auto& classes = outfit_classes();
    if (std::find(classes.begin(), classes.end(), o.outfit_class) == classes.end())
      throw_error("make-capture --class", "unknown outfit class '" + o.outfit_class + "'");
  }

  // ---- The outfit, simulated through every keyframe the capture needs (one generator call).
  GarmentGenerator gen(o.garment_config, o.body_path);
  const Body& body = *gen.body;
  const uint64_t eff = split_seed(o.seed, "capture");
  const int outfit_index = o.random ? int(mix(o.seed ^ 0x5eedull) % 100000) : o.outfit;
  std::mt19937_64 rng(mix(eff ^ 0xc0ffeeull));
  std::uniform_real_distribution<double> U(0.0, 1.0);

  // A-pose with sway: a loop of keyframes (arms, hips, spine and head a few degrees).
  std::vector<std::array<float, 72>> keys;
  {
    const double ph[8] = {U(rng) * 2 * kPi, U(rng) * 2 * kPi, U(rng) * 2 * kPi, U(rng) * 2 * kPi,
                          U(rng) * 2 * kPi, U(rng) * 2 * kPi, U(rng) * 2 * kPi, U(rng) * 2 * kPi};
    const double arm_down = 40 + 10 * U(rng);
    for (int k = 0; k < kSwayKeys; ++k) {
      const double a = 2 * kPi * k / kSwayKeys;
      auto s = [&](int i) { return std::sin(a + ph[i]); };
      std::array<float, 72> p{};
      set_joint(p, 16, 0, -3 * s(0), -(arm_down + 4 * s(1)));  // l_shoulder
      set_joint(p, 17, 0, 3 * s(2), arm_down + 4 * s(3));      // r_shoulder
      set_joint(p, 18, 0, -(6 + 4 * s(4)), 0);                 // l_elbow
      set_joint(p, 19, 0, 6 + 4 * s(5), 0);                    // r_elbow
      set_joint(p, 1, 2 * s(6), 0, 3 + 1.5 * s(7));           // l_hip
      set_joint(p, 2, -2 * s(6), 0, -3 - 1.5 * s(7));         // r_hip
      set_joint(p, 3, 1.5 * s(1), 2.5 * s(6), 1.5 * s(3));    // spine1
      set_joint(p, 15, 4 * s(2), 5 * s(0), 2 * s(5));        // head
      keys.push_back(p);
    }
  }
  const int n_train_keys = int(keys.size());
  // Held-out poses: the scripted sequences other than A <-> T, turn and random, in turn.
  const std::vector<std::string> heldout_sequences = {"walk", "arm-raise", "squat", "leg-lift"};
  std::string slow_sequence = heldout_sequences[size_t(U(rng) * heldout_sequences.size()) % heldout_sequences.size()];
  auto zero_pelvis = [](std::array<float, 72> p) {
    p[0] = p[1] = p[2] = 0.0f;  // the turn gives the orientation
    return p;
  };
  {
    const int per = (o.heldout_pose + int(heldout_sequences.size()) - 1) / int(heldout_sequences.size());
    std::vector<std::vector<SequencePose>> seqs;
    for (const auto& name : heldout_sequences) seqs.push_back(make_pose_sequence(name, std::max(per, 1), rng));
    for (int j = 0; j < o.heldout_pose; ++j)
      keys.push_back(zero_pelvis(seqs[j % seqs.size()][j / seqs.size()].pose));
  }
  const int n_slow_keys = o.slow > 0 ? (o.slow - 1) / kSlowStep + 2 : 0;
  if (n_slow_keys > 0)
    for (const auto& p : make_pose_sequence(slow_sequence, n_slow_keys, rng)) keys.push_back(zero_pelvis(p.pose));

  if (ctx) ctx->report(0, 1, 0.0, "simulating the outfit");
  OutfitData outfit = gen.generate(eff, outfit_index, int(keys.size()), o.outfit_class, "a-t", keys);
  if (ctx) ctx->check_cancelled();
  std::vector<Drape> drapes(keys.size());
  for (size_t k = 0; k < keys.size(); ++k) {
    drapes[k].pose = keys[k];
    drapes[k].garment = outfit.samples[k].vertices;
  }
  BodyParams shape;
  shape.betas = outfit.samples[0].betas;
  const PosedBody rest_body = body.pose(shape);
  const std::array<double, 3> root{rest_body.joints[0], rest_body.joints[1], rest_body.joints[2]};

  // ---- Look: fabrics per garment piece, seams, skin, hair, shoes, backdrop, light.
  std::mt19937_64 look(mix(eff ^ mix(uint64_t(outfit_index) + 0x10c4ull)));
  std::vector<Fabric> fabrics;
  for (size_t i = 0; i < std::max<size_t>(1, outfit.pieces.size()); ++i) fabrics.push_back(random_fabric(look));
  const size_t Vg = outfit.rest.vertices.size() / 3;
  std::vector<int> piece_of(Vg, 0);
  for (size_t i = 0; i < outfit.pieces.size(); ++i)
    for (int v = outfit.pieces[i].first_vertex; v < outfit.pieces[i].first_vertex + outfit.pieces[i].num_vertices; ++v)
      if (v >= 0 && size_t(v) < Vg) piece_of[v] = int(i);
  const std::vector<float> seam = seam_distance(outfit.rest.vertices, outfit.rest.faces);
  // Garment attributes per vertex: rest x, y, z (metres), seam distance, piece index.
  std::vector<float> garment_attr(Vg * 5);
  for (size_t v = 0; v < Vg; ++v) {
    for (int c = 0; c < 3; ++c) garment_attr[5 * v + c] = outfit.rest.vertices[3 * v + c];
    garment_attr[5 * v + 3] = seam[v];
    garment_attr[5 * v + 4] = float(piece_of[v]);
  }
  const double seam_width = 0.006 + 0.006 * U(look), stitch_at = 0.012 + 0.01 * U(look);
  const float seam_dark = float(0.55 + 0.15 * U(look));
  auto garment_texture = [&fabrics, seam_width, stitch_at, seam_dark](const float* a) {
    const int piece = std::clamp(int(std::lround(a[4])), 0, int(fabrics.size()) - 1);
    std::array<float, 3> c = fabrics[piece].colour(a);
    const double d = a[3];
    // The hemmed edge and a stitch line a little inside it are darker than the cloth.
    const bool in_seam = d < seam_width || std::abs(d - stitch_at) < 0.0025;
    if (in_seam)
      for (auto& q : c) q *= seam_dark;
    return c;
  };

  const std::array<float, 3> skin = [&] {
    const double t = U(look);  // light to dark skin tones
    return std::array<float, 3>{float(0.93 - 0.55 * t), float(0.76 - 0.5 * t), float(0.64 - 0.45 * t)};
  }();
  // Value, saturation, hue: one draw a statement, in random_fabric's order.
  auto draw_hsv = [&](double h0, double hr, double s0, double sr, double v0, double vr) {
    const double v = v0 + vr * U(look);
    const double s = s0 + sr * U(look);
    const double h = h0 + hr * U(look);
    return hsv(h, s, v);
  };
  const std::array<float, 3> hair = draw_hsv(0.05, 0.06, 0.5, 0.3, 0.08, 0.4);
  const std::array<float, 3> shoes = draw_hsv(0, 1, 0, 0.3, 0.1, 0.25);
  const size_t Vb = size_t(body.num_vertices());
  std::vector<float> body_colours(Vb * 3);
  {
    const float hx = rest_body.joints[3 * 15], hy = rest_body.joints[3 * 15 + 1], hz = rest_body.joints[3 * 15 + 2];
    const auto& parts = body.parts();
    for (size_t v = 0; v < Vb; ++v) {
      const float x = rest_body.vertices[3 * v], y = rest_body.vertices[3 * v + 1], z = rest_body.vertices[3 * v + 2];
      std::array<float, 3> c = skin;
      const int part = parts.empty() ? -1 : parts[v];
      if (part == int(BodyPart::Head)) {
        // The scalp: above the forehead, and the back of the head down to the nape.
        const bool scalp = y > hy + 0.085f || (z < hz - 0.01f && y > hy - 0.02f) ||
                           (std::abs(x - hx) > 0.06f && y > hy + 0.04f && z < hz + 0.05f);
        if (scalp) c = hair;
      } else if (part == int(BodyPart::LeftFoot) || part == int(BodyPart::RightFoot)) {
        c = shoes;
      }
      for (int q = 0; q < 3; ++q) body_colours[3 * v + q] = c[q];
    }
  }
  const std::array<float, 3> backdrop = draw_hsv(0, 1, 0.05, 0.15, 0.55, 0.3);
  // Light: travels right, down and away from the training camera (a key light from the
  // upper front), fixed in the world while the person turns.
  std::array<double, 3> light_world{0.3 + 0.3 * (U(look) - 0.5), -0.5 - 0.2 * U(look), -1.0};
  {
    const double l = std::sqrt(light_world[0] * light_world[0] + light_world[1] * light_world[1] + 1.0);
    for (auto& q : light_world) q /= l;
  }

  // ---- Cameras: framed on the A-posed body.
  BodyParams apose = shape;
  apose.pose = keys[0];
  const PosedBody apose_body = body.pose(apose);
  float ymin = 1e9f, ymax = -1e9f;
  for (size_t i = 1; i < apose_body.vertices.size(); i += 3) {
    ymin = std::min(ymin, apose_body.vertices[i]);
    ymax = std::max(ymax, apose_body.vertices[i]);
  }
  const std::array<double, 3> centre{root[0], 0.5 * (ymin + ymax), root[2]};
  const double focal = kFrameFill * o.size * kDistance / double(ymax - ymin);
  const Camera train_cam =
      Camera::look_at(o.size, o.size, focal, {centre[0], centre[1], centre[2] + kDistance}, centre);
  const double el = kHeldoutElevationDeg * kDeg, dist2 = kHeldoutDistanceScale * kDistance;
  const Camera heldout_cam = Camera::look_at(
      o.size, o.size, focal, {centre[0], centre[1] + dist2 * std::sin(el), centre[2] + dist2 * std::cos(el)}, centre);

  // ---- The frame plan.
  std::vector<FramePlan> plan;
  auto train_drape = [&](double f) {  // f: position in the turn, in training frames
    const double s = f * n_train_keys / o.frames;
    const int i = int(std::floor(s)) % n_train_keys;
    return lerp(drapes[i], drapes[(i + 1) % n_train_keys], s - std::floor(s));
  };
  for (int f = 0; f < o.frames; ++f)
    plan.push_back({frame_name("train", f), "train", train_drape(f), 2 * kPi * f / o.frames, &train_cam});
  for (int j = 0; j < o.heldout_camera; ++j) {
    const double f = (j + 0.5) * o.frames / o.heldout_camera;
    plan.push_back({frame_name("heldout_camera", j), "heldout_camera", train_drape(f), 2 * kPi * f / o.frames,
                    &heldout_cam});
  }
  for (int j = 0; j < o.heldout_pose; ++j)
    plan.push_back({frame_name("heldout_pose", j), "heldout_pose", drapes[n_train_keys + j],
                    2 * kPi * (j + 0.25) / o.heldout_pose, &train_cam});
  for (int j = 0; j < o.slow; ++j) {
    const int base = n_train_keys + o.heldout_pose, i = j / kSlowStep;
    plan.push_back({frame_name("slow", j), "slow",
                    lerp(drapes[base + i], drapes[base + i + 1], double(j % kSlowStep) / kSlowStep),
                    kSlowYawDeg * kDeg, &train_cam});
  }

  // ---- Posed bodies (serially: the body model is shared) and the turn.
  const size_t N = plan.size();
  std::vector<BodyParams> params(N);
  std::vector<PosedBody> bodies(N);
  for (size_t i = 0; i < N; ++i) {
    params[i] = shape;
    params[i].pose = plan[i].drape.pose;
    params[i].pose[1] = float(wrap_angle(plan[i].yaw));
    bodies[i] = body.pose(params[i]);
    const auto R = axis_angle_to_matrix(0.0, plan[i].yaw, 0.0);
    auto& g = plan[i].drape.garment;
    for (size_t v = 0; v + 2 < g.size(); v += 3) {
      const double p[3] = {g[v] - root[0], g[v + 1] - root[1], g[v + 2] - root[2]};
      for (int r = 0; r < 3; ++r)
        g[v + r] = float(R[3 * r] * p[0] + R[3 * r + 1] * p[1] + R[3 * r + 2] * p[2] + root[r]);
    }
  }
  std::vector<std::array<std::array<double, 2>, kBody25Count>> keypoints(N);
  for (size_t i = 0; i < N; ++i) keypoints[i] = project_body_keypoints(body, params[i], *plan[i].camera);

  // ---- Render and write, frames in parallel (each frame's noise has its own seed).
  std::filesystem::create_directories(o.out);
  for (const char* split : {"train", "heldout_camera", "heldout_pose", "slow"})
    std::filesystem::create_directories(o.out + "/" + split);
  const std::vector<unsigned> body_faces = body.faces();
  const std::vector<unsigned> garment_faces(outfit.rest.faces.begin(), outfit.rest.faces.end());
  const int W = o.size, SW = o.size * kSupersample;
  std::atomic<size_t> done{0};
  auto render_frame = [&](size_t i) {
    const FramePlan& fp = plan[i];
    const Camera cam = fp.camera->transformed(kSupersample, 0.5 * (kSupersample - 1), 0.5 * (kSupersample - 1), SW, SW);
    const auto vis = light_visibility({&bodies[i].vertices, &fp.drape.garment}, {&body_faces, &garment_faces},
                                      light_world, centre);
    SoftMesh bm;
    bm.vertices = &bodies[i].vertices;
    bm.faces = &body_faces;
    bm.colors = body_colours;
    bm.light_visibility = vis[0];
    SoftMesh gm;
    gm.vertices = &fp.drape.garment;
    gm.faces = &garment_faces;
    gm.attributes = &garment_attr;
    gm.attribute_dim = 5;
    gm.texture = garment_texture;
    gm.light_visibility = vis[1];
    SoftLight light;
    const auto& R = cam.R;
    light.direction = {float(R[0] * light_world[0] + R[1] * light_world[1] + R[2] * light_world[2]),
                       float(R[3] * light_world[0] + R[4] * light_world[1] + R[5] * light_world[2]),
                       float(R[6] * light_world[0] + R[7] * light_world[1] + R[8] * light_world[2])};
    light.ambient = 0.38f;
    light.diffuse = 0.72f;
    ImageU8 bg;
    bg.width = bg.height = SW;
    bg.channels = 3;
    bg.data.resize(size_t(SW) * SW * 3);
    for (int y = 0; y < SW; ++y) {
      const float shade = 1.06f - 0.14f * float(y) / SW;  // a slight vertical gradient
      for (int x = 0; x < SW; ++x)
        for (int c = 0; c < 3; ++c) bg.at(x, y, c) = uint8_t(std::clamp(backdrop[c] * shade * 255.f, 0.f, 255.f));
    }
    const SoftFrame fr = soft_render(cam, {bm, gm}, {}, &bg, {0, 0, 0}, light);

    // Box-filter down to the frame size; masks: at least half the sub-pixels covered.
    std::mt19937_64 noise(mix(eff ^ mix(i + 0xf00dull)));
    std::normal_distribution<float> px_noise(0.f, 2.0f);
    ImageU8 rgb;
    rgb.width = rgb.height = W;
    rgb.channels = 3;
    rgb.data.resize(size_t(W) * W * 3);
    Mask cloth, person;
    cloth.width = person.width = cloth.height = person.height = W;
    cloth.data.assign(size_t(W) * W, 0);
    person.data.assign(size_t(W) * W, 0);
    const int S2 = kSupersample * kSupersample;
    for (int y = 0; y < W; ++y)
      for (int x = 0; x < W; ++x) {
        int sum[3] = {0, 0, 0}, n_person = 0, n_cloth = 0;
        for (int dy = 0; dy < kSupersample; ++dy)
          for (int dx = 0; dx < kSupersample; ++dx) {
            const size_t p = size_t(y * kSupersample + dy) * SW + (x * kSupersample + dx);
            for (int c = 0; c < 3; ++c) sum[c] += fr.rgb.data[3 * p + c];
            n_person += fr.id[p] >= 0;
            n_cloth += fr.id[p] == 1;
          }
        for (int c = 0; c < 3; ++c)
          rgb.at(x, y, c) = uint8_t(std::clamp(float(sum[c]) / S2 + px_noise(noise), 0.f, 255.f) + 0.5f);
        person.at(x, y) = 2 * n_person >= S2;
        cloth.at(x, y) = 2 * n_cloth >= S2;
      }
    PersonKeypoints kp;
    kp.layout = KeypointLayout::Body25;
    std::normal_distribution<double> kn(0.0, kKeypointNoisePx);
    std::uniform_real_distribution<float> conf(0.8f, 0.95f);
    for (int k = 0; k < kBody25Count; ++k) {
      const auto& q = keypoints[i][k];
      const double nx = kn(noise), ny = kn(noise);
      const float cf = conf(noise);
      if (!std::isfinite(q[0]) || !std::isfinite(q[1])) continue;
      kp.points[k] = {float(q[0] + nx), float(q[1] + ny), cf};
    }
    const std::string base = o.out + "/" + fp.name;
    save_image(base + ".png", rgb);
    save_mask(base + "_cloth.png", cloth);
    save_mask(base + "_person.png", person);
    write_openpose(base + "_keypoints.json", {kp});
    if (person.count() == 0) throw_error(base + "_person.png", "the person is not visible in the frame");
  };
  run_parallel_tasks(
      int(N), std::min<int>(runtime_threads(), int(N)),
      [&](int i) {
        render_frame(size_t(i));
        const size_t d = ++done;
        if (ctx) ctx->report(long(d), long(N), 0.0, plan[i].name);
      },
      ctx);

  // ---- truth.json, then capture.json last (a finished capture is one with capture.json).
  nlohmann::json outfit_params = nlohmann::json::parse(outfit.params_json);
  outfit_params.erase("sequence");  // the generator's placeholder: the keyframes are the capture's own
  nlohmann::json truth;
  truth["version"] = 1;
  truth["comment"] = "Synthetic capture made by `pointdrape make-capture`: the true body (default body frame) and "
                     "camera of every frame.";
  truth["betas"] = std::vector<float>(shape.betas.begin(), shape.betas.end());
  truth["frames"] = nlohmann::json::object();
  for (size_t i = 0; i < N; ++i) {
    nlohmann::json f;
    f["pose"] = std::vector<float>(params[i].pose.begin(), params[i].pose.end());
    f["trans"] = std::vector<float>(params[i].trans.begin(), params[i].trans.end());
    f["camera"] = camera_to_json(*plan[i].camera);
    truth["frames"][plan[i].name] = f;
  }
  // The true garment of some frames as surface points (what a fitted outfit code is scored
  // against): every held-out pose and four frames of the turn.
  std::filesystem::create_directories(o.out + "/truth_garment");
  truth["garment_points"] = nlohmann::json::object();
  for (size_t i = 0; i < N; ++i) {
    const bool turn_key = plan[i].split == "train" && o.frames >= 4 && int(i) % std::max(1, o.frames / 4) == 0;
    if (plan[i].split != "heldout_pose" && !turn_key) continue;
    std::string file = plan[i].name;
    std::replace(file.begin(), file.end(), '/', '_');
    file = "truth_garment/" + file + ".ply";
    write_points_ply(o.out + "/" + file,
                     sample_surface(plan[i].drape.garment, outfit.rest.faces, kTruthGarmentPoints, o.seed * 7919 + i));
    truth["garment_points"][plan[i].name] = file;
  }
  write_file_atomic(o.out + "/truth.json", truth.dump(1) + "\n");

  nlohmann::json info;
  info["version"] = 1;
  info["kind"] = "pointdrape-capture";
  info["width"] = W;
  info["height"] = W;
  info["body_model"] = gen.body_name;
  info["outfit_class"] = outfit.garment_class;
  info["seed"] = o.seed;
  info["generator"] = "make-capture";
  info["outfit_index"] = outfit_index;
  info["outfit_params"] = outfit_params;
  nlohmann::json fab = nlohmann::json::array();
  for (const auto& f : fabrics) fab.push_back(Fabric::name(f.kind));
  info["fabrics"] = fab;
  info["slow_sequence"] = n_slow_keys > 0 ? slow_sequence : "";
  info["keypoint_noise_px"] = kKeypointNoisePx;
  info["frames"] = nlohmann::json::array();
  for (const auto& fp : plan) info["frames"].push_back({{"name", fp.name}, {"split", fp.split}});
  write_file_atomic(o.out + "/capture.json", info.dump(1) + "\n");
  log_info("make-capture: wrote ", N, " frames (", W, "x", W, ", ", outfit.garment_class, ") to ", o.out);
  return info;
}

}  // namespace pd
