// Garment templates: parameter ranges, rest meshes around the T-posed body.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "core/body/body.h"
#include "core/body/body_model.h"
#include "core/garment/mesh_collider.h"
#include "core/garment/templates.h"
#include "core/util/error.h"
#include "tests/core/garment/garment_test_body.h"

using namespace pd;
using nlohmann::json;

namespace {
// The body at rest (T-pose) as the templates take it; `rest` gets its posed vertices and joints.
TemplateBody rest_template_body(const Body& body, PosedBody& rest) {
  rest = body.pose(BodyParams{});
  return TemplateBody{rest.vertices, std::vector<int32_t>(body.faces().begin(), body.faces().end()), body.parts(), rest.joints};
}
}  // namespace

TEST(Templates, SampledParametersStayWithinDocumentedRanges) {
  const json cfg = load_garment_config();
  std::mt19937_64 rng(11);
  for (const auto& cls : outfit_classes()) {
    for (int k = 0; k < 200; ++k) {
      json p = sample_outfit_params(cls, cfg, rng);
      ASSERT_TRUE(p["pieces"].is_array());
      for (const auto& piece : p["pieces"]) {
        const std::string type = piece["type"];
        const json& r = cfg["pieces"][type];
        for (auto it = piece.begin(); it != piece.end(); ++it) {
          if (it.key() == "type") continue;
          ASSERT_TRUE(r.contains(it.key())) << type << "." << it.key();
          const json& range = r[it.key()];
          if (it.value().is_string()) {
            bool found = false;
            for (const auto& s : range) found |= s == it.value();
            EXPECT_TRUE(found) << type << "." << it.key() << " = " << it.value();
            continue;
          }
          // Numeric: a plain [min, max] or one keyed by a categorical field.
          json mm = range;
          if (range.is_object())
            for (auto c = piece.begin(); c != piece.end(); ++c)
              if (c.value().is_string() && range.contains(c.value().get<std::string>())) mm = range[c.value().get<std::string>()];
          ASSERT_TRUE(mm.is_array()) << type << "." << it.key();
          const double v = it.value().get<double>();
          EXPECT_GE(v, mm[0].get<double>()) << type << "." << it.key();
          EXPECT_LE(v, mm[1].get<double>()) << type << "." << it.key();
        }
      }
      const double tv = p["target_vertices"];
      EXPECT_GE(tv, cfg["target_vertices"][0].get<double>());
      EXPECT_LE(tv, cfg["target_vertices"][1].get<double>());
    }
  }
  EXPECT_THROW(sample_outfit_params("cape", cfg, rng), Error);
}

TEST(Templates, RestMeshesFitAroundTheTPosedBody) {
  Body body(test::garment_test_body());
  PosedBody rest;
  const TemplateBody tb = rest_template_body(body, rest);
  MeshCollider col;
  col.build(tb.vertices.data(), static_cast<int>(tb.vertices.size() / 3), tb.faces, 0.05f);
  const json cfg = load_garment_config();
  std::mt19937_64 rng(5);
  const double hip_y = 0.5 * (rest.joints[3 * 1 + 1] + rest.joints[3 * 2 + 1]);
  for (const auto& cls : outfit_classes()) {
    json p = sample_outfit_params(cls, cfg, rng);
    GarmentBuild g = build_outfit(p, tb);
    const int nv = g.mesh.num_vertices();
    EXPECT_GE(nv, 3000) << cls;
    EXPECT_LE(nv, 10000) << cls;
    int inside = 0;
    for (int v = 0; v < nv; ++v) {
      for (int k = 0; k < 3; ++k) ASSERT_TRUE(std::isfinite(g.mesh.vertices[3 * v + k]));
      SurfaceHit hit;
      if (col.closest(&g.mesh.vertices[3 * v], hit) && hit.signed_dist < -0.002f) ++inside;
    }
    EXPECT_LT(inside, 0.03 * nv) << cls << ": rest mesh vertices inside the body";
    for (int32_t f : g.mesh.faces) ASSERT_TRUE(f >= 0 && f < nv);
    int pieces_total = 0;
    for (const auto& pc : g.pieces) pieces_total += pc.num_vertices;
    EXPECT_EQ(pieces_total, nv);
    const bool skirtlike = outfit_has_hem(cls);
    EXPECT_EQ(!g.hem.empty(), skirtlike) << cls;
    if (skirtlike) {
      double hy = 0;
      for (int32_t h : g.hem) hy += g.mesh.vertices[3 * h + 1] / g.hem.size();
      EXPECT_LT(hy, hip_y) << cls;
      // A tube of cloth: the hem is one ring around both legs, no hem vertex between them.
      int between = 0;
      for (int32_t h : g.hem) between += std::abs(g.mesh.vertices[3 * h] - rest.joints[0]) < 0.03f &&
                                         std::abs(g.mesh.vertices[3 * h + 2] - rest.joints[2]) < 0.05f;
      EXPECT_EQ(between, 0) << cls;
    }
  }
}

TEST(Templates, FlareWidensTheHem) {
  Body body(test::garment_test_body());
  PosedBody rest;
  const TemplateBody tb = rest_template_body(body, rest);
  auto hem_radius = [&](double flare) {
    json p = {{"pieces", json::array({{{"type", "skirt"}, {"style", "a-line"}, {"length", 0.6}, {"flare_deg", flare},
                                       {"waist_pos", 0.5}, {"ease", 0.01}}})},
              {"target_vertices", 4000}};
    GarmentBuild g = build_outfit(p, tb);
    double r = 0;
    for (int32_t h : g.hem)
      r += std::hypot(g.mesh.vertices[3 * h] - rest.joints[0], g.mesh.vertices[3 * h + 2] - rest.joints[2]) / g.hem.size();
    return r;
  };
  const double r5 = hem_radius(5), r20 = hem_radius(20), r45 = hem_radius(45);
  EXPECT_GT(r20, r5 + 0.05);
  EXPECT_GT(r45, r20 + 0.1);
  EXPECT_THROW(build_outfit(json{{"pieces", json::array({{{"type", "cape"}}})}}, tb), Error);
}

// A top hangs from the shoulders: its neck opening is narrower than the shoulders (else it slides
// off one when an arm moves) and it has shoulder-seam vertices for the simulation to bind.
TEST(Templates, NeckOpeningsAreNarrowerThanTheShoulders) {
  Body body(test::garment_test_body());
  PosedBody rest;
  const TemplateBody tb = rest_template_body(body, rest);
  const double cx = rest.joints[0];
  const double x_shoulder = 0.5 * (std::abs(rest.joints[3 * 16] - cx) + std::abs(rest.joints[3 * 17] - cx));
  const json cfg = load_garment_config();
  std::mt19937_64 rng(9);
  for (const std::string cls : {"tshirt", "top", "dress", "jumpsuit"}) {
    for (int k = 0; k < 3; ++k) {
      GarmentBuild g = build_outfit(sample_outfit_params(cls, cfg, rng), tb);
      EXPECT_FALSE(g.shoulder.empty()) << cls;
      // Open (boundary) edges: used by one face.
      std::map<std::pair<int, int>, int> uses;
      for (size_t f = 0; f + 2 < g.mesh.faces.size(); f += 3)
        for (int e = 0; e < 3; ++e) {
          int a = g.mesh.faces[f + e], b = g.mesh.faces[f + (e + 1) % 3];
          ++uses[{std::min(a, b), std::max(a, b)}];
        }
      float ymax = -1e9f;
      for (size_t v = 1; v < g.mesh.vertices.size(); v += 3) ymax = std::max(ymax, g.mesh.vertices[v]);
      // The neck ring is the open edge along the garment's top.
      double neck = 0;
      for (const auto& [e, n] : uses) {
        if (n != 1) continue;
        for (int v : {e.first, e.second})
          if (g.mesh.vertices[3 * v + 1] > ymax - 0.005f) neck = std::max(neck, std::abs(g.mesh.vertices[3 * v] - cx));
      }
      EXPECT_GT(neck, 0.03) << cls;
      EXPECT_LT(neck, 0.7 * x_shoulder) << cls << ": neck half-width " << neck << " m, shoulder joints at " << x_shoulder;
    }
  }
}

namespace {
float lowest_y(const std::vector<float>& v) {
  float y = 1e9f;
  for (size_t k = 1; k < v.size(); k += 3) y = std::min(y, v[k]);
  return y;
}
double mean_hem(const GarmentBuild& g, int axis) {
  double m = 0;
  for (int32_t h : g.hem) m += g.mesh.vertices[3 * h + axis] / g.hem.size();
  return m;
}
}  // namespace

// Gowns: dresses to the floor, their hems wide (ball gowns), never below the soles.
TEST(Templates, GownsReachTheFloorWithAWideHem) {
  Body body(test::garment_test_body());
  PosedBody rest;
  const TemplateBody tb = rest_template_body(body, rest);
  const double floor = lowest_y(rest.vertices), ankle = std::min(rest.joints[3 * 7 + 1], rest.joints[3 * 8 + 1]);
  auto build = [&](const std::string& type, double length, double flare) {
    return build_outfit(json{{"pieces", json::array({{{"type", type}, {"sleeves", "none"}, {"length", length},
                                                       {"flare_deg", flare}, {"looseness", 0.01}}})},
                             {"target_vertices", 4000}},
                        tb);
  };
  const GarmentBuild gown = build("gown", 1.5, 35), dress = build("dress", 1.0, 35);
  const double hem_gown = mean_hem(gown, 1), hem_dress = mean_hem(dress, 1);
  EXPECT_GT(hem_gown, floor + 0.005);
  EXPECT_LT(hem_gown, floor + 0.04) << "floor " << floor;
  EXPECT_GT(hem_dress, ankle) << "a dress of length 1 ends at the ankle";
  float lowest = lowest_y(gown.mesh.vertices);
  EXPECT_GE(lowest, floor + 0.005f);
  double r = 0;
  for (int32_t h : gown.hem) r += std::hypot(gown.mesh.vertices[3 * h] - rest.joints[0], gown.mesh.vertices[3 * h + 2] - rest.joints[2]) / gown.hem.size();
  EXPECT_GT(r, 0.5) << "a 35-degree gown's hem radius";
  EXPECT_LE(gown.mesh.num_vertices(), 10000);
}

// Coats: long sleeves, a hem from the hips to below the knee, hanging clear of trousers beneath
// (wide-leg ones here: regular legs lie within the hips' envelope anyway, so only these show the
// coat's extra ease at work); an open coat is cut along the front centre from the hem to the neck.
TEST(Templates, CoatsHangOverTrousersAndOpenOnesAreCutAtTheFront) {
  Body body(test::garment_test_body());
  PosedBody rest;
  const TemplateBody tb = rest_template_body(body, rest);
  const double cx = rest.joints[0], cz = rest.joints[2], knee = 0.5 * (rest.joints[3 * 4 + 1] + rest.joints[3 * 5 + 1]);
  auto build = [&](const std::string& front, double length) {
    return build_outfit(json{{"pieces", json::array({{{"type", "coat"}, {"front", front}, {"length", length}, {"sleeve_length", 0.95},
                                                       {"flare_deg", 4.0}, {"looseness", 0.03}},
                                                      {{"type", "trousers"}, {"style", "wide"}, {"length", 0.95},
                                                       {"width", 0.13}, {"waist_pos", 0.5}}})},
                             {"target_vertices", 4500}},
                        tb);
  };
  for (const std::string front : {"open", "closed"}) {
    const GarmentBuild g = build(front, 1.0);
    ASSERT_EQ(g.pieces.size(), 2u);
    EXPECT_LT(mean_hem(g, 1), knee) << front << ": a long coat's hem is below the knee";
    // Boundary edges on the front centre line.
    std::map<std::pair<int, int>, int> uses;
    const int coat_end = g.pieces[0].first_vertex + g.pieces[0].num_vertices;
    for (size_t f = 0; f + 2 < g.mesh.faces.size(); f += 3)
      for (int e = 0; e < 3; ++e) {
        int a = g.mesh.faces[f + e], b = g.mesh.faces[f + (e + 1) % 3];
        ++uses[{std::min(a, b), std::max(a, b)}];
      }
    int front_edges = 0;
    for (const auto& [e, n] : uses) {
      const float* p = &g.mesh.vertices[3 * e.first];
      const float* q = &g.mesh.vertices[3 * e.second];
      if (n == 1 && e.second < coat_end && std::abs(p[0] - cx) < 1e-5 && std::abs(q[0] - cx) < 1e-5 && p[2] > cz && q[2] > cz)
        ++front_edges;
    }
    if (front == "open") {
      EXPECT_GT(front_edges, 2 * 40) << "both edges of a slit from below the knee to the neck, 2 cm apart";
    } else {
      EXPECT_EQ(front_edges, 0);
    }
    // Clear of the trousers: in each 10-degree sector of each 4 cm band below the crotch, the coat
    // lies farther out than the trousers.
    const auto& tr = g.pieces[1];
    std::map<std::pair<int, int>, std::pair<double, double>> sector;  // (band, angle) -> (coat min r, trousers max r)
    auto key = [&](const float* p) {
      return std::make_pair(static_cast<int>(std::floor(p[1] / 0.04)),
                            static_cast<int>(std::floor((std::atan2(p[2] - cz, p[0] - cx) + 3.2) / (3.14159265 / 18))));
    };
    for (int v = 0; v < g.mesh.num_vertices(); ++v) {
      const float* p = &g.mesh.vertices[3 * v];
      if (p[1] > rest.joints[3 * 1 + 1] - 0.15 || p[1] < mean_hem(g, 1) + 0.05) continue;
      const double r = std::hypot(p[0] - cx, p[2] - cz);
      auto& s = sector.try_emplace(key(p), 1e9, 0.0).first->second;
      if (v < coat_end) s.first = std::min(s.first, r);
      else if (v >= tr.first_vertex) s.second = std::max(s.second, r);
    }
    int both = 0, clear = 0;
    for (const auto& [k, s] : sector)
      if (s.first < 1e9 && s.second > 0) {
        ++both;
        clear += s.first > s.second;
      }
    EXPECT_GT(both, 50) << front;
    EXPECT_GE(clear, 0.95 * both) << front << ": coat sectors clear of the trousers";
  }
  // A short coat (a jacket) ends near the hips, above the knee.
  EXPECT_GT(mean_hem(build("open", 0.0), 1), knee + 0.2);
  EXPECT_THROW(build("ajar", 0.5), Error);
}

// Wide-leg trousers are wider at the knee than regular ones.
TEST(Templates, WideTrousersAreWiderAtTheKnee) {
  Body body(test::garment_test_body());
  PosedBody rest;
  const TemplateBody tb = rest_template_body(body, rest);
  const double cx = rest.joints[0], knee = 0.5 * (rest.joints[3 * 4 + 1] + rest.joints[3 * 5 + 1]);
  auto half_width = [&](double width) {
    GarmentBuild g = build_outfit(json{{"pieces", json::array({{{"type", "trousers"}, {"style", "wide"}, {"length", 0.95},
                                                                 {"width", width}, {"waist_pos", 0.5}}})},
                                       {"target_vertices", 4000}},
                                  tb);
    double w = 0;
    for (int v = 0; v < g.mesh.num_vertices(); ++v)
      if (std::abs(g.mesh.vertices[3 * v + 1] - knee) < 0.02) w = std::max(w, std::abs(g.mesh.vertices[3 * v] - cx));
    return w;
  };
  EXPECT_GT(half_width(0.12), half_width(0.02) + 0.07);
}
