// Garment dataset -> DrapeData (see drape_data.h).
#include "core/drape/drape_data.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include "core/body/body_model.h"
#include "core/garment/dataset.h"
#include "core/geom/cloud_surface.h"
#include "core/util/error.h"
#include "core/util/log.h"

namespace pd {

DrapeData load_drape_data(const std::string& dir, const BodyModel& body, int max_outfits) {
  GarmentDataset ds = load_garment_dataset(dir, false);
  DrapeData d;
  std::vector<torch::Tensor> targets, poses, betas, trans;
  std::vector<int64_t> outfit;
  for (const OutfitRecord& o : ds.outfits) {
    if (max_outfits > 0 && static_cast<int>(d.outfit_ids.size()) >= max_outfits) break;
    if (o.samples.empty()) continue;
    const int64_t k = static_cast<int64_t>(d.outfit_ids.size());
    d.outfit_ids.push_back(o.id);
    d.outfit_classes.push_back(o.garment_class);
    for (const GarmentSample& s : o.samples) {
      if (!s.points.defined() || s.points.dim() != 2 || s.points.size(1) != 3)
        throw_error(dir + "/" + o.id, "sample points must be (M,3)");
      targets.push_back(s.points.to(torch::kFloat32));
      poses.push_back(torch::from_blob(const_cast<float*>(s.pose.data()), {72}, torch::kFloat32).clone());
      betas.push_back(torch::from_blob(const_cast<float*>(s.betas.data()), {10}, torch::kFloat32).clone());
      trans.push_back(torch::from_blob(const_cast<float*>(s.trans.data()), {3}, torch::kFloat32).clone());
      outfit.push_back(k);
    }
  }
  if (targets.empty()) throw_error(dir, "the dataset has no samples");
  const int64_t M = targets[0].size(0);
  for (auto& t : targets)
    if (t.size(0) != M) throw_error(dir, "all samples must have the same number of points (" + std::to_string(M) + ")");
  d.targets = torch::stack(targets);
  torch::Tensor pose = torch::stack(poses), beta = torch::stack(betas), tr = torch::stack(trans);
  const int64_t S = pose.size(0);
  const int64_t B = std::min<int64_t>(10, body.num_betas());
  std::vector<torch::Tensor> pts;
  torch::NoGradGuard ng;
  for (int64_t s0 = 0; s0 < S; s0 += 32) {
    const int64_t n = std::min<int64_t>(32, S - s0);
    LbsOutput out = lbs(body, beta.narrow(0, s0, n).narrow(1, 0, B), pose.narrow(0, s0, n), tr.narrow(0, s0, n));
    pts.push_back(drape_points(body, out.vertices));
  }
  d.body_points = torch::cat(pts).contiguous();
  // The posed bodies feed the network: a non-finite one (extreme betas or poses posing
  // through the body model) would train or evaluate NaN.
  if (!torch::isfinite(d.body_points).all().item<bool>())
    throw_error(dir, "posing the body model (" + body.source + ") on the samples' pose/betas/trans gave NaN or infinite points");
  d.global_orient = pose.narrow(1, 0, 3).contiguous();
  d.outfit = torch::tensor(outfit, torch::kInt64);
  log_info("drape data: ", dir, ": ", d.num_outfits(), " outfits, ", S, " samples, ", d.body_points.size(1),
           " body points, ", M, " garment points");
  return d;
}

DrapeBatch make_drape_batch(const DrapeData& d, const torch::Tensor& rows, int64_t P, bool sample_targets) {
  DrapeBatch b;
  torch::Tensor body = d.body_points.index_select(0, rows);
  b.frame = canonical_frame(body, d.global_orient.index_select(0, rows));
  const int64_t N = body.size(1);
  torch::Tensor tgt = d.targets.index_select(0, rows);
  if (P > 0 && P < N) {
    torch::Tensor idx = torch::randperm(N, torch::kInt64).narrow(0, 0, P);
    body = body.index_select(1, idx);
  }
  const int64_t M = tgt.size(1);
  torch::Tensor nrm = d.target_normals.defined() ? d.target_normals.index_select(0, rows) : torch::Tensor();
  if (sample_targets && P > 0 && P < M) {
    const torch::Tensor tidx = torch::randperm(M, torch::kInt64).narrow(0, 0, P);
    tgt = tgt.index_select(1, tidx);
    if (nrm.defined()) nrm = nrm.index_select(1, tidx);
  }
  b.body_c = b.frame.to_canonical(body);
  b.target = tgt;
  b.target_normal = nrm;
  return b;
}

void compute_target_normals(DrapeData& d, int k) {
  const int64_t S = d.targets.size(0), M = d.targets.size(1);
  torch::Tensor t = d.targets.contiguous();
  torch::Tensor out = torch::empty_like(t);
  at::parallel_for(0, S, 1, [&](int64_t s0, int64_t s1) {
    for (int64_t s = s0; s < s1; ++s) {
      const float* p = t[s].data_ptr<float>();
      const std::vector<float> n = cloud_normals(std::vector<float>(p, p + 3 * M), k);
      std::copy(n.begin(), n.end(), out[s].data_ptr<float>());
    }
  });
  d.target_normals = out;
}

std::vector<std::vector<int64_t>> rows_by_outfit(const DrapeData& d) {
  std::vector<std::vector<int64_t>> r(d.num_outfits());
  auto acc = d.outfit.accessor<int64_t, 1>();
  for (int64_t i = 0; i < d.num_samples(); ++i) r[acc[i]].push_back(i);
  return r;
}

}  // namespace pd
