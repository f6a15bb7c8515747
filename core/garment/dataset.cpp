#include "core/garment/dataset.h"

#include <cmath>

#include "core/garment/dataset_io.h"
#include "core/util/error.h"

namespace pd {

size_t GarmentDataset::num_samples() const {
  size_t n = 0;
  for (const auto& o : outfits) n += o.samples.size();
  return n;
}

static torch::Tensor to_tensor(const std::vector<float>& v, int64_t rows) {
  return torch::from_blob(const_cast<float*>(v.data()), {rows, 3}, torch::kFloat32).clone();
}

GarmentDataset load_garment_dataset(const std::string& dir, bool with_vertices) {
  GarmentDataset ds;
  ds.root = dir;
  DatasetInfo info = read_dataset_info(dir);
  ds.outfits.reserve(info.outfit_ids.size());
  for (const auto& id : info.outfit_ids) {
    OutfitData o = read_outfit(dir, id, true, with_vertices);
    OutfitRecord r;
    r.id = o.id;
    r.garment_class = o.garment_class;
    r.params_json = o.params_json;
    r.body_path = o.body_path;
    r.samples.reserve(o.samples.size());
    for (size_t k = 0; k < o.samples.size(); ++k) {
      const auto& s = o.samples[k];
      // Training data with NaN or infinite values would train a NaN model: refused here.
      auto check = [&](const float* v, size_t n, const char* what) {
        for (size_t i = 0; i < n; ++i)
          if (!std::isfinite(v[i]))
            throw_error(dir + "/" + id + "/samples.bin", "sample " + std::to_string(k) + ": " + what +
                                                              " value " + std::to_string(i) + " is NaN or infinite");
      };
      check(s.pose.data(), s.pose.size(), "pose");
      check(s.betas.data(), s.betas.size(), "betas");
      check(s.trans.data(), s.trans.size(), "trans");
      check(s.points.data(), s.points.size(), "points");
      check(s.vertices.data(), s.vertices.size(), "vertices");
      GarmentSample g;
      g.pose = s.pose;
      g.betas = s.betas;
      g.trans = s.trans;
      g.points = to_tensor(s.points, kDatasetPoints);
      if (with_vertices) g.vertices = to_tensor(s.vertices, static_cast<int64_t>(s.vertices.size() / 3));
      r.samples.push_back(std::move(g));
    }
    ds.outfits.push_back(std::move(r));
  }
  return ds;
}

}  // namespace pd
