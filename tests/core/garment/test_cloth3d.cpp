// CLOTH3D reader: synthetic info.mat / .pc16 / .pc2 / .obj written and read back,
// corrupt and truncated files, import into the dataset format.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/garment/cloth3d.h"
#include "core/garment/dataset.h"
#include "core/garment/dataset_io.h"
#include "core/util/error.h"
#include "core/util/files.h"

using namespace pd;
namespace fs = std::filesystem;

namespace {
std::string temp_dir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("pd_c3d_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p.string();
}
PointCache cache(int points, int frames) {
  PointCache pc;
  pc.num_points = points;
  pc.num_frames = frames;
  pc.rate = 30;
  for (int f = 0; f < frames; ++f)
    for (int v = 0; v < points; ++v)
      for (int k = 0; k < 3; ++k) pc.xyz.push_back(0.25f * v + 0.5f * k + 0.125f * f - 0.75f);
  return pc;
}
}  // namespace

TEST(Cloth3d, PointCacheRoundTrip) {
  const std::string dir = temp_dir("pc");
  PointCache pc = cache(7, 4);
  pc.xyz[5] = 0.3333f;  // not exactly representable in half precision
  write_point_cache(dir + "/a.pc2", pc);
  write_point_cache(dir + "/a.pc16", pc);
  PointCache r2 = read_point_cache(dir + "/a.pc2");
  EXPECT_EQ(r2.num_points, 7);
  EXPECT_EQ(r2.num_frames, 4);
  EXPECT_FLOAT_EQ(r2.rate, 30.f);
  EXPECT_EQ(r2.xyz, pc.xyz);
  PointCache r16 = read_point_cache(dir + "/a.pc16");
  ASSERT_EQ(r16.xyz.size(), pc.xyz.size());
  for (size_t i = 0; i < pc.xyz.size(); ++i) EXPECT_NEAR(r16.xyz[i], pc.xyz[i], 1e-3f * (1 + std::abs(pc.xyz[i])));
  EXPECT_EQ(r16.xyz[0], pc.xyz[0]);  // exact where half can represent it
  EXPECT_EQ(read_file(dir + "/a.pc16").size(), 32u + 7 * 4 * 3 * 2);
  fs::remove_all(dir);
}

TEST(Cloth3d, CorruptPointCachesAreClearErrors) {
  const std::string dir = temp_dir("pcbad");
  write_point_cache(dir + "/a.pc2", cache(5, 3));
  std::string bytes = read_file(dir + "/a.pc2");
  write_file_atomic(dir + "/t.pc2", bytes.substr(0, bytes.size() - 4));
  try {
    read_point_cache(dir + "/t.pc2");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  std::string bad = bytes;
  bad[0] = 'Q';
  write_file_atomic(dir + "/b.pc2", bad);
  EXPECT_THROW(read_point_cache(dir + "/b.pc2"), Error);
  write_file_atomic(dir + "/h.pc2", bytes.substr(0, 20));
  EXPECT_THROW(read_point_cache(dir + "/h.pc2"), Error);
  EXPECT_THROW(read_point_cache(dir + "/a.txt"), Error);
  fs::remove_all(dir);
}

TEST(Cloth3d, InfoMatRoundTripAndErrors) {
  const std::string dir = temp_dir("mat");
  Cloth3dInfo in;
  in.num_frames = 5;
  for (int f = 0; f < 5; ++f) {
    for (int k = 0; k < 72; ++k) in.poses.push_back(0.01f * k + f);
    in.trans.insert(in.trans.end(), {0.1f * f, 1.0f, -0.2f * f});
  }
  for (int k = 0; k < 10; ++k) in.shape.push_back(0.5f * k - 2);
  in.gender = 1;
  in.garments = {"Top", "Skirt"};
  write_cloth3d_info(dir + "/info.mat", in);
  Cloth3dInfo r = read_cloth3d_info(dir + "/info.mat");
  EXPECT_EQ(r.num_frames, 5);
  ASSERT_EQ(r.poses.size(), in.poses.size());
  for (size_t i = 0; i < in.poses.size(); ++i) EXPECT_FLOAT_EQ(r.poses[i], in.poses[i]);
  for (size_t i = 0; i < in.trans.size(); ++i) EXPECT_FLOAT_EQ(r.trans[i], in.trans[i]);
  EXPECT_EQ(r.shape, in.shape);
  EXPECT_EQ(r.gender, 1);
  EXPECT_EQ(r.garments, in.garments);

  std::string bytes = read_file(dir + "/info.mat");
  write_file_atomic(dir + "/trunc.mat", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(read_cloth3d_info(dir + "/trunc.mat"), Error);
  write_file_atomic(dir + "/junk.mat", "this is not a mat file at all, just text");
  EXPECT_THROW(read_cloth3d_info(dir + "/junk.mat"), Error);
  EXPECT_THROW(read_cloth3d_info(dir + "/none.mat"), Error);
  fs::remove_all(dir);
}

TEST(Cloth3d, ImportWritesTheDatasetFormat) {
  const std::string src = temp_dir("src"), out = temp_dir("out");
  const std::string seq = src + "/00017";
  fs::create_directories(seq);
  Cloth3dInfo in;
  in.num_frames = 21;
  for (int f = 0; f < in.num_frames; ++f) {
    for (int k = 0; k < 72; ++k) in.poses.push_back(0.001f * k * f);
    in.trans.insert(in.trans.end(), {0.0f, 0.9f, 0.01f * f});
  }
  in.shape.assign(10, 0.25f);
  in.garments = {"Tshirt", "Trousers"};
  write_cloth3d_info(seq + "/info.mat", in);
  TriMesh quad;
  quad.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
  quad.faces = {0, 1, 2, 1, 3, 2};
  write_obj(seq + "/Tshirt.obj", quad);
  write_obj(seq + "/Trousers.obj", quad);
  write_point_cache(seq + "/Tshirt.pc16", cache(4, 21));
  write_point_cache(seq + "/Trousers.pc2", cache(4, 21));
  ImportCloth3dOptions opt;
  opt.src = src;
  opt.out = out;
  opt.every = 10;
  import_cloth3d(opt);
  GarmentDataset ds = load_garment_dataset(out, true);
  ASSERT_EQ(ds.outfits.size(), 1u);
  EXPECT_EQ(ds.outfits[0].id, "00017");
  EXPECT_EQ(ds.outfits[0].garment_class, "tshirt+trousers");
  ASSERT_EQ(ds.outfits[0].samples.size(), 3u);  // frames 0, 10, 20
  const auto& s = ds.outfits[0].samples[2];
  EXPECT_NEAR(s.pose[71], 0.001f * 71 * 20, 1e-5f);
  EXPECT_FLOAT_EQ(s.trans[2], 0.2f);
  EXPECT_EQ(s.vertices.size(0), 8);
  // Vertex = cache value + trans (frame 20, vertex 1, z).
  EXPECT_NEAR(s.vertices[1][2].item<float>(), 0.25f + 1.0f + 0.125f * 20 - 0.75f + 0.2f, 2e-3f);
  EXPECT_EQ(s.points.size(0), kDatasetPoints);
  // A cache with the wrong vertex count is an error naming the file.
  write_point_cache(seq + "/Trousers.pc2", cache(5, 21));
  try {
    import_cloth3d(opt);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Trousers.pc2"), std::string::npos) << e.what();
  }
  fs::remove_all(src);
  fs::remove_all(out);
}
