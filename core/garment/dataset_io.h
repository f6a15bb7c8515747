// Torch-free dataset files (format: docs/FORMATS.md, "Garment dataset"):
// the writer used by make-garments / import-cloth3d, and plain-array readers
// for the GUI dataset browser. The torch reader is core/garment/dataset.h.
#pragma once
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/garment/garment_mesh.h"

namespace pd {

constexpr int kDatasetPoints = 8192;  // points per sample
constexpr int kDatasetVersion = 1;

// One pose sample of one outfit.
struct PoseSampleData {
  std::array<float, 72> pose{};
  std::array<float, 10> betas{};
  std::array<float, 3> trans{};
  std::vector<float> vertices;  // Vg*3 draped garment vertices, world frame
  std::vector<float> points;    // kDatasetPoints*3, uniform on the draped surface
  std::string sequence;         // pose sequence it came from ("walk", "squat", "cloth3d", ...)
  bool standing = false;        // both feet down, hips not flexed (hem checks use these)
};

// A garment piece inside the outfit mesh (vertices [first, first+count)).
struct GarmentPiece {
  std::string name;  // "skirt", "top", "trousers", ...
  int first_vertex = 0;
  int num_vertices = 0;
};

struct OutfitData {
  std::string id;
  std::string garment_class;
  std::string params_json = "{}";  // sampled template parameters (a JSON object)
  std::string body_path = "default";
  TriMesh rest;                    // rest mesh (T-posed body), faces shared by all samples
  std::vector<GarmentPiece> pieces;
  std::vector<int32_t> hem_vertices;  // skirt / dress hem loop (empty for other classes)
  std::vector<PoseSampleData> samples;
};

struct DatasetInfo {
  std::string split = "train";
  uint64_t seed = 0;
  uint64_t effective_seed = 0;
  std::string generator = "make-garments";  // or "import-cloth3d"
  std::string config_json = "{}";           // generator settings (JSON object)
  std::vector<std::string> outfit_ids;
};

// Writes DIR/<id>/{outfit.json, rest.obj, samples.bin} atomically.
void write_outfit(const std::string& dataset_dir, const OutfitData& outfit);
// Writes DIR/dataset.json (the outfit list; written last, after all outfits).
void write_dataset_info(const std::string& dataset_dir, const DatasetInfo& info);

DatasetInfo read_dataset_info(const std::string& dataset_dir);  // lists folders when dataset.json is absent
// Reads DIR/<id>. Points / vertices blocks are read only when asked for.
OutfitData read_outfit(const std::string& dataset_dir, const std::string& id, bool with_points, bool with_vertices);

// GUI browser helper: outfit k, pose j as plain arrays.
struct GarmentFrame {
  std::string outfit_id, garment_class, params_json;
  std::vector<float> rest_vertices;  // Vg*3
  std::vector<int32_t> faces;        // F*3
  std::vector<float> vertices;       // Vg*3 draped
  std::vector<float> points;         // 8192*3
  std::array<float, 72> pose{};
  std::array<float, 10> betas{};
  std::array<float, 3> trans{};
  int num_samples = 0;
};
GarmentFrame load_garment_frame(const std::string& dataset_dir, int outfit_index, int pose_index);

}  // namespace pd
