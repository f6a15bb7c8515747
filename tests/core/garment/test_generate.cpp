// make-garments end to end on a small, fast schedule: determinism, splits,
// a skirt on a standing body, check-data.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/body/body.h"
#include "core/garment/check_data.h"
#include "core/garment/dataset_io.h"
#include "core/garment/generate.h"
#include "core/garment/mesh_collider.h"
#include "core/garment/templates.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/core/garment/garment_test_body.h"
#include "tests/temp_dir.h"

using namespace pd;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) { return process_temp_dir("pd_gen_test_" + name); }

// The default config with a short schedule and small meshes.
std::string fast_config(const std::string& dir) {
  nlohmann::json c = load_garment_config();
  c["schedule"]["rest_settle_frames"] = 45;
  c["schedule"]["transition_frames"] = 12;
  c["schedule"]["settle_frames"] = 10;
  c["target_vertices"] = {3000, 3200};
  const std::string path = dir + "/garments_fast.json";
  write_file_atomic(path, c.dump());
  return path;
}

}  // namespace

TEST(Generate, SameSeedSameDatasetAndSplitsDiffer) {
  const std::string root = temp_dir("seed");
  const std::string cfg = fast_config(root);
  MakeGarmentsOptions o;
  o.outfits = 2;
  o.poses = 2;
  o.seed = 4;
  o.config_path = cfg;
  o.body_path = test::garment_test_body();
  o.out = root + "/a";
  o.threads = 2;
  make_garments(o);
  o.out = root + "/b";
  o.threads = 1;
  make_garments(o);
  for (const char* id : {"00000", "00001"}) {
    EXPECT_EQ(read_file(root + "/a/" + id + "/samples.bin"), read_file(root + "/b/" + id + "/samples.bin")) << id;
    EXPECT_EQ(read_file(root + "/a/" + id + "/outfit.json"), read_file(root + "/b/" + id + "/outfit.json")) << id;
  }
  EXPECT_NE(split_seed(4, "train"), split_seed(4, "val"));
  GarmentGenerator gen(cfg, o.body_path);
  OutfitData t = gen.generate(split_seed(4, "train"), 0, 1);
  OutfitData v = gen.generate(split_seed(4, "val"), 0, 1);
  EXPECT_NE(t.samples[0].betas, v.samples[0].betas);
  EXPECT_NE(t.samples[0].pose, v.samples[0].pose);
  EXPECT_THROW(make_garments([&] { auto x = o; x.split = "test"; return x; }()), Error);

  nlohmann::json j = check_garment_dataset(root + "/a");
  EXPECT_EQ(j["outfits"], 2);
  EXPECT_EQ(j["samples"], 4);
  EXPECT_EQ(j["nan_count"], 0);
  EXPECT_EQ(j["points_per_sample"], kDatasetPoints);
  long counted = 0;
  for (auto& [k, n] : j["classes"].items()) counted += n.get<long>();
  EXPECT_EQ(counted, 2);
  EXPECT_LE(j["penetration_frac"].get<double>(), 0.05);
  fs::remove_all(root);
}

TEST(Generate, SkirtOnAStandingBodyEndsOutsideTheBody) {
  const std::string root = temp_dir("skirt");
  const std::string body_path = test::garment_test_body();
  GarmentGenerator gen(fast_config(root), body_path);
  OutfitData o = gen.generate(split_seed(9, "train"), 3, 2, "skirt", "a-t");
  ASSERT_EQ(o.samples.size(), 2u);
  Body body(body_path);
  std::vector<int32_t> faces(body.faces().begin(), body.faces().end());
  for (const auto& s : o.samples) {
    ASSERT_TRUE(s.standing);
    BodyParams bp;
    bp.pose = s.pose;
    bp.betas = s.betas;
    PosedBody pb = body.pose(bp);
    MeshCollider col;
    col.build(pb.vertices.data(), static_cast<int>(pb.vertices.size() / 3), faces, 0.05f);
    const int nv = static_cast<int>(s.vertices.size() / 3);
    int inside = 0;
    for (int v = 0; v < nv; ++v) {
      SurfaceHit hit;
      if (col.closest(&s.vertices[3 * v], hit) && hit.signed_dist < -0.002f) ++inside;
    }
    EXPECT_LE(inside, 0.01 * nv);
    double hy = 0;
    for (int32_t h : o.hem_vertices) hy += s.vertices[3 * h + 1] / o.hem_vertices.size();
    EXPECT_LT(hy, 0.5 * (pb.joints[4] + pb.joints[7]));  // below the hip joints
    // Edges within 10% of their rest length.
    std::vector<int32_t> e = mesh_edges(o.rest.faces);
    float worst = 0;
    for (size_t k = 0; k < e.size(); k += 2) {
      auto len = [&](const std::vector<float>& x) {
        const float* a = &x[3 * e[k]];
        const float* b = &x[3 * e[k + 1]];
        return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
      };
      worst = std::max(worst, len(s.vertices) / len(o.rest.vertices) - 1);
    }
    EXPECT_LT(worst, 0.10f);
  }
  fs::remove_all(root);
}

// schedule.history: with "rest" a pose sample depends on its pose only (each pose is reached
// from the rest-settled drape), with "sequence" also on the pose before it. Same outfit, same
// second pose, two different first poses.
TEST(Generate, RestHistoryMakesASampleIndependentOfThePoseBefore) {
  const std::string root = temp_dir("history");
  const std::string body_path = test::garment_test_body();
  nlohmann::json c = nlohmann::json::parse(read_file(fast_config(root)));
  std::array<float, 72> arms_up{}, arms_down{}, lean{};
  arms_up[16 * 3 + 2] = -1.2f;  // left shoulder (z)
  arms_up[17 * 3 + 2] = 1.2f;
  arms_down[16 * 3 + 2] = 0.9f;
  arms_down[17 * 3 + 2] = -0.9f;
  lean[3 * 3 + 0] = 0.35f;      // spine forward
  lean[1 * 3 + 0] = -0.4f;      // left hip
  const auto sample_after = [&](const std::string& history, const std::array<float, 72>& first) {
    c["schedule"]["history"] = history;
    const std::string cfg = root + "/garments_" + history + ".json";
    write_file_atomic(cfg, c.dump());
    GarmentGenerator gen(cfg, body_path);
    OutfitData o = gen.generate(split_seed(3, "train"), 1, 2, "dress", "random", {first, lean});
    EXPECT_EQ(o.samples[1].pose, lean);
    return o.samples[1].vertices;
  };
  const std::vector<float> rest_a = sample_after("rest", arms_up), rest_b = sample_after("rest", arms_down);
  EXPECT_EQ(rest_a, rest_b);
  const std::vector<float> seq_a = sample_after("sequence", arms_up), seq_b = sample_after("sequence", arms_down);
  ASSERT_EQ(seq_a.size(), seq_b.size());
  double moved = 0;
  for (size_t i = 0; i < seq_a.size(); ++i) moved = std::max(moved, static_cast<double>(std::abs(seq_a[i] - seq_b[i])));
  EXPECT_GT(moved, 1e-4);
  c["schedule"]["history"] = "backwards";
  write_file_atomic(root + "/bad.json", c.dump());
  GarmentGenerator bad(root + "/bad.json", body_path);
  EXPECT_THROW(bad.generate(split_seed(3, "train"), 1, 1), Error);
  fs::remove_all(root);
}

TEST(Generate, OutfitParamsWithoutSimulationAreThoseGenerateRecords) {
  const std::string root = temp_dir("outfit_params");
  const std::string body_path = test::garment_test_body();
  GarmentGenerator gen(fast_config(root), body_path);
  const uint64_t eff = split_seed(4, "train");
  for (int index : {0, 5}) {
    const OutfitData o = gen.generate(eff, index, 1);
    nlohmann::json recorded = nlohmann::json::parse(o.params_json);
    recorded.erase("sequence");
    const nlohmann::json drawn = gen.outfit_params(eff, index);
    EXPECT_EQ(drawn, recorded) << "outfit " << index;
    EXPECT_EQ(drawn.value("class", std::string()), o.garment_class);
  }
  fs::remove_all(root);
}
