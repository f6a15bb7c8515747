// Dataset writer / readers: round trip, tensors, corrupt and truncated files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "core/garment/dataset.h"
#include "core/garment/dataset_io.h"
#include "core/util/error.h"
#include "core/util/files.h"

using namespace pd;
namespace fs = std::filesystem;

namespace {

std::string temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("pd_garment_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}

OutfitData small_outfit(const std::string& id, int samples) {
  OutfitData o;
  o.id = id;
  o.garment_class = "skirt";
  o.params_json = R"({"pieces":[{"type":"skirt","length":0.5}]})";
  o.rest.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  o.rest.faces = {0, 1, 2, 1, 3, 2};
  o.pieces = {{"skirt", 0, 4}};
  o.hem_vertices = {0, 1};
  for (int s = 0; s < samples; ++s) {
    PoseSampleData d;
    d.pose[5] = 0.1f * s;
    d.betas[0] = 1.0f + s;
    d.trans[1] = -0.5f * s;
    d.vertices = o.rest.vertices;
    for (float& v : d.vertices) v += s;
    d.points = sample_surface(d.vertices, o.rest.faces, kDatasetPoints, s);
    d.sequence = "walk";
    d.standing = s % 2 == 0;
    o.samples.push_back(d);
  }
  return o;
}

}  // namespace

TEST(DatasetIO, RoundTripPlainAndTensor) {
  const std::string dir = temp_dir("roundtrip");
  DatasetInfo info;
  info.split = "val";
  info.seed = 7;
  info.effective_seed = 99;
  for (int k = 0; k < 2; ++k) {
    OutfitData o = small_outfit("0000" + std::to_string(k), 3);
    write_outfit(dir, o);
    info.outfit_ids.push_back(o.id);
  }
  write_dataset_info(dir, info);

  OutfitData r = read_outfit(dir, "00001", true, true);
  OutfitData ref = small_outfit("00001", 3);
  EXPECT_EQ(r.garment_class, "skirt");
  EXPECT_EQ(r.rest.faces, ref.rest.faces);
  EXPECT_EQ(r.hem_vertices, ref.hem_vertices);
  ASSERT_EQ(r.samples.size(), 3u);
  for (int s = 0; s < 3; ++s) {
    EXPECT_EQ(r.samples[s].pose, ref.samples[s].pose);
    EXPECT_EQ(r.samples[s].betas, ref.samples[s].betas);
    EXPECT_EQ(r.samples[s].trans, ref.samples[s].trans);
    EXPECT_EQ(r.samples[s].vertices, ref.samples[s].vertices);
    EXPECT_EQ(r.samples[s].points, ref.samples[s].points);
    EXPECT_EQ(r.samples[s].standing, s % 2 == 0);
  }
  // Points-only read leaves vertices empty.
  OutfitData p = read_outfit(dir, "00000", true, false);
  EXPECT_TRUE(p.samples[0].vertices.empty());
  EXPECT_EQ(p.samples[2].points.size(), 3u * kDatasetPoints);

  GarmentDataset ds = load_garment_dataset(dir, true);
  ASSERT_EQ(ds.outfits.size(), 2u);
  EXPECT_EQ(ds.num_samples(), 6u);
  EXPECT_EQ(ds.outfits[0].samples[1].points.sizes(), (std::vector<int64_t>{kDatasetPoints, 3}));
  EXPECT_EQ(ds.outfits[0].samples[1].vertices.sizes(), (std::vector<int64_t>{4, 3}));
  EXPECT_FLOAT_EQ(ds.outfits[0].samples[2].vertices[3][1].item<float>(), 3.0f);
  EXPECT_FLOAT_EQ(ds.outfits[1].samples[1].betas[0], 2.0f);

  GarmentFrame f = load_garment_frame(dir, 1, 2);
  EXPECT_EQ(f.num_samples, 3);
  EXPECT_EQ(f.vertices, ref.samples[2].vertices);
  EXPECT_THROW(load_garment_frame(dir, 5, 0), Error);
  EXPECT_THROW(load_garment_frame(dir, 0, 3), Error);
  fs::remove_all(dir);
}

TEST(DatasetIO, SamplesAreUniformOnTheSurface) {
  // Two unit triangles of area 0.5 and 0.125: the bigger gets ~4/5 of the points.
  std::vector<float> v = {0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 5.5f, 0, 0, 5, 0.5f, 0};
  std::vector<int32_t> f = {0, 1, 2, 3, 4, 5};
  std::vector<float> pts = sample_surface(v, f, 10000, 3);
  int big = 0;
  for (int i = 0; i < 10000; ++i) big += pts[3 * i] < 2;
  EXPECT_NEAR(big / 10000.0, 0.8, 0.02);
  EXPECT_EQ(sample_surface(v, f, 100, 3), sample_surface(v, f, 100, 3));
}

// The sites of sample_surface put on another drape of the same mesh: every point follows its
// triangle (here the mesh moved 1 m along z and the big triangle stretched 2x along x).
TEST(DatasetIO, SurfaceSitesFollowTheMesh) {
  std::vector<float> v = {0, 0, 0, 1, 0, 0, 0, 1, 0, 5, 0, 0, 5.5f, 0, 0, 5, 0.5f, 0};
  std::vector<int32_t> f = {0, 1, 2, 3, 4, 5};
  const SurfaceSites sites = sample_surface_sites(v, f, 500, 3);
  ASSERT_EQ(sites.face.size(), 500u);
  const std::vector<float> pts = sample_surface(v, f, 500, 3);
  EXPECT_EQ(surface_points(v, f, sites), pts);
  std::vector<float> w = v;
  for (size_t i = 2; i < w.size(); i += 3) w[i] += 1.0f;
  for (int i = 0; i < 3; ++i) w[3 * i] *= 2.0f;
  const std::vector<float> moved = surface_points(w, f, sites);
  for (int i = 0; i < 500; ++i) {
    const bool big = sites.face[i] == 0;
    EXPECT_EQ(big, pts[3 * i] < 2);
    EXPECT_FLOAT_EQ(moved[3 * i], big ? 2 * pts[3 * i] : pts[3 * i]);
    EXPECT_FLOAT_EQ(moved[3 * i + 1], pts[3 * i + 1]);
    EXPECT_FLOAT_EQ(moved[3 * i + 2], pts[3 * i + 2] + 1.0f);
  }
  EXPECT_THROW(surface_points(v, {0, 1, 2}, sites), pd::Error);  // a site on a face the mesh lacks
  // A zero-area mesh: the vertex centroid, as sample_surface gives.
  const std::vector<float> flat = {0, 0, 0, 1, 0, 0, 2, 0, 0};
  EXPECT_EQ(surface_points(flat, {0, 1, 2}, sample_surface_sites(flat, {0, 1, 2}, 4, 1)),
            std::vector<float>({1, 0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0}));
}

TEST(DatasetIO, TruncatedOrCorruptFilesAreClearErrors) {
  const std::string dir = temp_dir("corrupt");
  write_outfit(dir, small_outfit("00000", 2));
  const std::string bin = dir + "/00000/samples.bin";
  std::string bytes = read_file(bin);
  // Truncated.
  write_file_atomic(bin, bytes.substr(0, bytes.size() - 100));
  try {
    read_outfit(dir, "00000", true, true);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("samples.bin"), std::string::npos) << e.what();
  }
  // Bad magic.
  std::string bad = bytes;
  bad[0] = 'X';
  write_file_atomic(bin, bad);
  EXPECT_THROW(read_outfit(dir, "00000", true, false), Error);
  // Header shorter than 32 bytes.
  write_file_atomic(bin, bytes.substr(0, 10));
  EXPECT_THROW(read_outfit(dir, "00000", false, false), Error);
  // Broken outfit.json.
  write_file_atomic(bin, bytes);
  write_file_atomic(dir + "/00000/outfit.json", "{\"id\": ");
  try {
    read_outfit(dir, "00000", true, false);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("outfit.json"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_dataset_info(dir + "/missing"), Error);
  fs::remove_all(dir);
}

TEST(DatasetIO, FolderWithoutIndexIsScanned) {
  const std::string dir = temp_dir("scan");
  write_outfit(dir, small_outfit("00003", 1));
  write_outfit(dir, small_outfit("00001", 1));
  DatasetInfo info = read_dataset_info(dir);
  EXPECT_EQ(info.outfit_ids, (std::vector<std::string>{"00001", "00003"}));
  fs::remove_all(dir);
}
