// Hostile garment inputs: CLOTH3D files that are empty or carry NaN/inf, point caches with
// absurd headers, datasets check-data must fail (NaN poses, meshes without or with
// degenerate faces, no outfits, no samples), including the command's exit status.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/garment/check_data.h"
#include "core/garment/cloth3d.h"
#include "core/garment/dataset.h"
#include "core/garment/dataset_io.h"
#include "core/util/error.h"
#include "core/util/files.h"
#include "tests/test_util.h"

using pd_test::error_of;
#include "tests/temp_dir.h"

using namespace pd;
namespace fs = std::filesystem;

namespace {

const float kNan = std::numeric_limits<float>::quiet_NaN();

Cloth3dInfo small_info(int frames) {
  Cloth3dInfo in;
  in.num_frames = frames;
  for (int f = 0; f < frames; ++f) {
    for (int k = 0; k < 72; ++k) in.poses.push_back(0.01f * k);
    in.trans.insert(in.trans.end(), {0.0f, 0.9f, 0.0f});
  }
  in.shape.assign(10, 0.0f);
  in.garments = {"Top"};
  return in;
}

// One outfit: a unit quad (two triangles), `samples` pose samples; body "none" (no body checks).
OutfitData quad_outfit(const std::string& id, int samples) {
  OutfitData o;
  o.id = id;
  o.garment_class = "top";
  o.body_path = "none";
  o.rest.vertices = {0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0, 0.1f, 0.1f, 0};
  o.rest.faces = {0, 1, 2, 1, 3, 2};
  for (int s = 0; s < samples; ++s) {
    PoseSampleData d;
    d.vertices = o.rest.vertices;
    d.points.assign(3 * kDatasetPoints, 0.05f);
    d.sequence = "test";
    o.samples.push_back(d);
  }
  return o;
}

std::string dataset_with(const std::string& name, const std::vector<OutfitData>& outfits) {
  const std::string dir = process_temp_dir(std::string("pd_garment_robust_") + name);
  DatasetInfo di;
  for (const auto& o : outfits) {
    write_outfit(dir, o);
    di.outfit_ids.push_back(o.id);
  }
  write_dataset_info(dir, di);
  return dir;
}

bool has_failure(const nlohmann::json& j, const std::string& text) {
  for (const auto& f : j["failures"])
    if (f.get<std::string>().find(text) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST(GarmentRobust, EmptyOrNonFiniteInfoMatIsAClearError) {
  const std::string dir = process_temp_dir("pd_garment_robust_mat");
  write_file_atomic(dir + "/info.mat", "");
  std::string e = error_of([&] { read_cloth3d_info(dir + "/info.mat"); });
  EXPECT_NE(e.find("info.mat"), std::string::npos) << e;
  EXPECT_NE(e.find("empty"), std::string::npos) << e;  // was "field 'poses' missing"
  EXPECT_EQ(e.find("missing"), std::string::npos) << e;
  write_file_atomic(dir + "/short.mat", std::string(200, '\0'));
  e = error_of([&] { read_cloth3d_info(dir + "/short.mat"); });
  EXPECT_NE(e.find("not a MATLAB v5 .mat file"), std::string::npos) << e;
  fs::create_directories(dir + "/folder.mat");
  EXPECT_NE(error_of([&] { read_cloth3d_info(dir + "/folder.mat"); }).find("is a directory"), std::string::npos);
  Cloth3dInfo in = small_info(3);
  in.poses[80] = kNan;
  write_cloth3d_info(dir + "/nan.mat", in);
  e = error_of([&] { read_cloth3d_info(dir + "/nan.mat"); });
  EXPECT_NE(e.find("nan.mat: field 'poses'"), std::string::npos) << e;
  EXPECT_NE(e.find("NaN or infinite"), std::string::npos) << e;
  in = small_info(3);
  in.trans[4] = std::numeric_limits<float>::infinity();
  write_cloth3d_info(dir + "/inf.mat", in);
  EXPECT_NE(error_of([&] { read_cloth3d_info(dir + "/inf.mat"); }).find("field 'trans'"), std::string::npos);
}

TEST(GarmentRobust, PointCachesWithNonFiniteValuesOrAbsurdHeadersAreErrors) {
  const std::string dir = process_temp_dir("pd_garment_robust_pc");
  PointCache pc;
  pc.num_points = 2;
  pc.num_frames = 2;
  pc.xyz.assign(12, 0.5f);
  pc.xyz[9] = kNan;
  write_point_cache(dir + "/nan.pc2", pc);
  std::string e = error_of([&] { read_point_cache(dir + "/nan.pc2"); });
  EXPECT_NE(e.find("nan.pc2"), std::string::npos) << e;
  EXPECT_NE(e.find("frame 1, point 1"), std::string::npos) << e;
  pc.xyz[9] = 1e6f;  // above half precision's range: inf in a .pc16
  write_point_cache(dir + "/big.pc16", pc);
  EXPECT_NE(error_of([&] { read_point_cache(dir + "/big.pc16"); }).find("NaN or infinite"), std::string::npos);
  // Header declaring 50M points x 10M frames over a 32-byte file: refused before allocating.
  std::string b = read_file(dir + "/nan.pc2").substr(0, 32);
  int32_t np = 50000000, ns = 10000000;
  std::memcpy(&b[16], &np, 4);
  std::memcpy(&b[28], &ns, 4);
  write_file_atomic(dir + "/huge.pc2", b);
  EXPECT_NE(error_of([&] { read_point_cache(dir + "/huge.pc2"); }).find("truncated"), std::string::npos);
}

TEST(GarmentRobust, ImportCloth3dRefusesNaNVertices) {
  const std::string src = process_temp_dir("pd_garment_robust_imp"), out = process_temp_dir("pd_garment_robust_impout");
  const std::string seq = src + "/00001";
  fs::create_directories(seq);
  write_cloth3d_info(seq + "/info.mat", small_info(3));
  TriMesh quad;
  quad.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  quad.faces = {0, 1, 2, 1, 3, 2};
  write_obj(seq + "/Top.obj", quad);
  PointCache pc;
  pc.num_points = 4;
  pc.num_frames = 3;
  pc.xyz.assign(36, 0.25f);
  pc.xyz[20] = kNan;
  write_point_cache(seq + "/Top.pc2", pc);
  ImportCloth3dOptions opt;
  opt.src = src;
  opt.out = out;
  opt.every = 1;
  std::string e = error_of([&] { import_cloth3d(opt); });
  EXPECT_NE(e.find("Top.pc2"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(out + "/dataset.json"));
}

TEST(GarmentRobust, CheckDataFailsNaNPosesFacelessOrDegenerateMeshesAndEmptyData) {
  // A clean dataset passes.
  nlohmann::json j = check_garment_dataset(dataset_with("ok", {quad_outfit("a", 2)}));
  EXPECT_TRUE(j["pass"].get<bool>()) << j.dump();
  EXPECT_EQ(j["degenerate_faces"], 0);
  // NaN pose: fails, counted.
  OutfitData o = quad_outfit("a", 2);
  o.samples[1].pose[7] = kNan;
  j = check_garment_dataset(dataset_with("nanpose", {o}));
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_EQ(j["nan_count"], 1);
  EXPECT_TRUE(has_failure(j, "NaN")) << j.dump();
  // A rest mesh with no faces.
  o = quad_outfit("a", 1);
  o.rest.faces.clear();
  j = check_garment_dataset(dataset_with("nofaces", {o}));
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_TRUE(has_failure(j, "no faces")) << j.dump();
  // Degenerate faces: a repeated vertex, and three collinear vertices.
  o = quad_outfit("a", 1);
  o.rest.faces = {0, 1, 2, 1, 1, 2};
  j = check_garment_dataset(dataset_with("degen", {o}));
  EXPECT_EQ(j["degenerate_faces"], 1);
  EXPECT_FALSE(j["pass"].get<bool>());
  o = quad_outfit("a", 1);
  o.rest.vertices = {0, 0, 0, 0.1f, 0, 0, 0.2f, 0, 0, 0.1f, 0.1f, 0};
  o.samples[0].vertices = o.rest.vertices;
  j = check_garment_dataset(dataset_with("collinear", {o}));
  EXPECT_EQ(j["degenerate_faces"], 1);
  // An empty outfit list, and outfits without samples.
  j = check_garment_dataset(dataset_with("empty", {}));
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_TRUE(has_failure(j, "outfit list is empty")) << j.dump();
  j = check_garment_dataset(dataset_with("nosamples", {quad_outfit("a", 0)}));
  EXPECT_FALSE(j["pass"].get<bool>());
  EXPECT_TRUE(has_failure(j, "no samples")) << j.dump();
}

TEST(GarmentRobust, CheckDataCommandExitsNonZeroWhenItFails) {
  OutfitData o = quad_outfit("a", 1);
  o.samples[0].pose[0] = kNan;
  const std::string bad = dataset_with("cli_bad", {o});
  const std::string good = dataset_with("cli_good", {quad_outfit("a", 1)});
  const std::string bin = PD_TEST_BINARY;
  const int rc_bad = std::system((bin + " check-data --json " + bad + " > " + bad + "/out.txt 2>&1").c_str());
  const int rc_good = std::system((bin + " check-data --json " + good + " > " + good + "/out.txt 2>&1").c_str());
  EXPECT_NE(rc_bad, 0) << read_file(bad + "/out.txt");
  EXPECT_EQ(rc_good, 0) << read_file(good + "/out.txt");
  const std::string text = read_file(bad + "/out.txt");
  EXPECT_NE(text.find("\"pass\":false"), std::string::npos) << text;
  EXPECT_NE(text.find("check-data failed"), std::string::npos) << text;
}

TEST(GarmentRobust, TrainingDataWithNaNIsRefusedAtLoad) {
  OutfitData o = quad_outfit("a", 2);
  o.samples[1].points[100] = kNan;
  const std::string dir = dataset_with("nantrain", {o});
  std::string e = error_of([&] { load_garment_dataset(dir); });
  EXPECT_NE(e.find("a/samples.bin"), std::string::npos) << e;
  EXPECT_NE(e.find("sample 1: points"), std::string::npos) << e;
}

TEST(GarmentRobust, OutfitJsonWithBadPiecesOrHemIsAnErrorNamingTheFile) {
  const std::string dir = dataset_with("meta", {quad_outfit("a", 1)});
  const std::string meta_path = dir + "/a/outfit.json";
  nlohmann::json meta = nlohmann::json::parse(read_file(meta_path));
  nlohmann::json good = meta;
  meta["pieces"] = nlohmann::json::array({nlohmann::json{{"name", "top"}, {"first_vertex", 2}, {"num_vertices", 5}}});
  write_file_atomic(meta_path, meta.dump());
  std::string e = error_of([&] { read_outfit(dir, "a", false, false); });
  EXPECT_NE(e.find("outfit.json: pieces"), std::string::npos) << e;
  EXPECT_NE(e.find("outside the 4 vertices"), std::string::npos) << e;
  meta = good;
  meta["hem_vertices"] = nlohmann::json::array({"x"});
  write_file_atomic(meta_path, meta.dump());
  e = error_of([&] { read_outfit(dir, "a", false, false); });
  EXPECT_NE(e.find("outfit.json"), std::string::npos) << e;
  EXPECT_NE(e.find("hem_vertices"), std::string::npos) << e;
  meta = good;
  meta["num_samples"] = -3;
  write_file_atomic(meta_path, meta.dump());
  EXPECT_NE(error_of([&] { read_outfit(dir, "a", false, false); }).find("num_samples"), std::string::npos);
}
