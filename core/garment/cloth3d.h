// CLOTH3D reader (for users who have the data set; it cannot be shipped):
// one folder per sequence with info.mat (MATLAB v5: poses (72,F), shape (10),
// trans (3,F), gender, outfit struct whose field names are the garments),
// <Garment>.obj rest meshes and <Garment>.pc16 (float16) or .pc2 (float32)
// vertex caches. Garment vertices are relative to the root: `trans` is added.
// import_cloth3d converts sequences into the dataset format of dataset_io.h.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

namespace pd {

class JobContext;

// POINTCACHE2 vertex cache: 32-byte header ("POINTCACHE2\0", int32 version,
// int32 points, float32 start, float32 rate, int32 samples), then samples x
// points x 3 values (float16 for .pc16, float32 for .pc2).
struct PointCache {
  int num_points = 0, num_frames = 0;
  float start = 0, rate = 1;
  std::vector<float> xyz;  // frames * points * 3
};
PointCache read_point_cache(const std::string& path);  // .pc16 or .pc2 by extension
void write_point_cache(const std::string& path, const PointCache& cache);  // atomic; .pc16 rounds to half

struct Cloth3dInfo {
  int num_frames = 0;
  std::vector<float> poses;   // F*72
  std::vector<float> shape;   // 10
  std::vector<float> trans;   // F*3
  int gender = 0;
  std::vector<std::string> garments;  // outfit field names ("Top", "Trousers", ...)
};
// Read with core/io/mat5.h (our own MATLAB v5 reader). Throws pd::Error naming the file and the
// field when something is missing or malformed.
Cloth3dInfo read_cloth3d_info(const std::string& path);
// Writes an info.mat with a struct variable "info" (tests, round trips).
void write_cloth3d_info(const std::string& path, const Cloth3dInfo& info);

struct ImportCloth3dOptions {
  std::string src;       // a sequence folder or a folder of sequence folders
  std::string out;
  int every = 10;        // every n-th frame (the paper trains on every 10th)
  int max_sequences = 0; // 0 = all
  uint64_t seed = 0;     // point sampling
};
void import_cloth3d(const ImportCloth3dOptions& options, JobContext* ctx = nullptr);

}  // namespace pd
