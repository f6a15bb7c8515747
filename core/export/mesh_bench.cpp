// The outfit mesh against the true garment (see mesh_bench.h).
#include "core/export/mesh_bench.h"

#include <chrono>
#include <map>

#include <torch/torch.h>

#include "core/body/body.h"
#include "core/drape/losses.h"
#include "core/export/point_normals.h"
#include "core/garment/dataset_io.h"
#include "core/util/error.h"

namespace pd {

namespace {
double chamfer_m2(const std::vector<float>& a, const std::vector<float>& b) {
  return chamfer_squared(torch::tensor(a).view({1, -1, 3}), torch::tensor(b).view({1, -1, 3})).item<double>();
}
}  // namespace

nlohmann::json bench_export_mesh(const ExportMeshBenchOptions& o, JobContext* ctx) {
  torch::NoGradGuard ng;
  const DatasetInfo info = read_dataset_info(o.data);
  if (info.outfit_ids.empty()) throw_error(o.data, "no outfits in the dataset");
  const int outfits = o.max_outfits > 0 ? std::min<int>(o.max_outfits, int(info.outfit_ids.size()))
                                        : int(info.outfit_ids.size());
  Body body(default_body_path());
  struct Sum {
    double mesh = 0, points = 0;
    int n = 0;
  };
  std::map<std::string, Sum> per_class;
  Sum all;
  double seconds = 0, vertices = 0, faces = 0;
  for (int k = 0; k < outfits; ++k) {
    const GarmentFrame first = load_garment_frame(o.data, k, 0);
    const int poses = o.max_poses > 0 ? std::min(o.max_poses, first.num_samples) : first.num_samples;
    for (int j = 0; j < poses; ++j) {
      if (ctx) {
        ctx->check_cancelled();
        ctx->report(long(k) * poses + j, long(outfits) * poses, 0.0, first.outfit_id);
      }
      const GarmentFrame g = j == 0 ? first : load_garment_frame(o.data, k, j);
      BodyParams p;
      p.pose = g.pose;
      p.betas = g.betas;
      p.trans = g.trans;
      const PosedBody posed = body.pose(p);
      const auto t0 = std::chrono::steady_clock::now();
      const std::vector<float> normals =
          estimate_normals(g.points, o.mesh.normal_neighbours, outward_from_body(g.points, posed.vertices, posed.normals));
      const TriMesh mesh = reconstruct_outfit_mesh(g.points, normals, o.mesh);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (mesh.num_faces() == 0) throw_error(first.outfit_id, "the reconstruction left no triangle");
      vertices += mesh.num_vertices();
      faces += mesh.num_faces();
      const std::vector<float> truth = sample_surface(g.vertices, g.faces, kDatasetPoints, 1000003u + 31u * k + j);
      const std::vector<float> on_mesh = sample_surface(mesh.vertices, mesh.faces, kDatasetPoints, 7u + 31u * k + j);
      const double cm = chamfer_m2(on_mesh, truth), cp = chamfer_m2(g.points, truth);
      for (Sum* s : {&all, &per_class[g.garment_class]}) s->mesh += cm, s->points += cp, ++s->n;
    }
  }
  nlohmann::json classes = nlohmann::json::object();
  for (const auto& [c, s] : per_class) classes[c] = {{"mesh", s.mesh / s.n}, {"points", s.points / s.n}, {"samples", s.n}};
  return {{"data", o.data},
          {"samples", all.n},
          {"chamfer_mesh_m2", all.mesh / all.n},
          {"chamfer_points_m2", all.points / all.n},
          {"per_class", classes},
          {"mesh_vertices", vertices / all.n},
          {"mesh_faces", faces / all.n},
          {"seconds_per_mesh", seconds / all.n},
          {"trim_spacings", o.mesh.trim_spacings}};
}

}  // namespace pd
