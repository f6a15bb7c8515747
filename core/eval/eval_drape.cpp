// Held-out evaluation of the draping network (see eval_drape.h).
#include "core/eval/eval_drape.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>

#include "core/drape/drape_data.h"
#include "core/geom/cloud_surface.h"
#include "core/util/error.h"
#include "core/util/job.h"

namespace pd {

using nlohmann::json;

namespace {
std::vector<float> cloud_vector(const torch::Tensor& c) {  // (1,N,3) -> N*3
  const torch::Tensor x = c.reshape({-1}).to(torch::kFloat32).contiguous();
  return std::vector<float>(x.data_ptr<float>(), x.data_ptr<float>() + x.numel());
}
// The key path of the first null or non-finite number in `j` ("" when there is none).
std::string first_non_finite(const json& j, const std::string& at = "") {
  if (j.is_null()) return at.empty() ? "(the result)" : at;
  if (j.is_number_float() && !std::isfinite(j.get<double>())) return at;
  if (j.is_object())
    for (const auto& [k, v] : j.items())
      if (std::string b = first_non_finite(v, at.empty() ? k : at + "." + k); !b.empty()) return b;
  if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i)
      if (std::string b = first_non_finite(j[i], at + "[" + std::to_string(i) + "]"); !b.empty()) return b;
  return "";
}
}  // namespace

void check_eval_drape_finite(const std::string& result_json, const std::string& model_path) {
  if (const std::string bad = first_non_finite(json::parse(result_json)); !bad.empty())
    throw_error(model_path, "the draping network's output is not finite (NaN/inf; metric '" + bad + "'): corrupt weights?");
}

std::string eval_drape(DrapeModel& model, const DrapeData& holdout, const DrapeEvalOptions& opt, JobContext* ctx) {
  if (holdout.num_samples() == 0) throw_error("eval-drape", "the held-out data has no samples");
  DrapeNet& net = model.net;
  net->eval();
  auto groups = rows_by_outfit(holdout);
  std::map<std::string, std::pair<double, int64_t>> per_class, per_class_fit;
  std::map<std::string, std::pair<double, double>> per_class_thickness;  // summed over samples: prediction, truth
  json per_outfit = json::array();
  double chamfer_sum = 0, emd_sum = 0, fit_chamfer_sum = 0;
  int64_t samples = 0, outfits = 0, fit_samples = 0;
  const int64_t G = static_cast<int64_t>(groups.size());
  for (int64_t k = 0; k < G; ++k) {
    if (opt.max_outfits > 0 && outfits >= opt.max_outfits) break;
    if (ctx) {
      ctx->check_cancelled();
      ctx->report(static_cast<long>(k), static_cast<long>(G), samples ? chamfer_sum / samples : 0.0, "outfit " + holdout.outfit_ids[k]);
    }
    const auto& rows = groups[k];
    if (static_cast<int>(rows.size()) <= opt.fit_poses) continue;
    ++outfits;
    std::vector<int64_t> fit_rows(rows.begin(), rows.begin() + opt.fit_poses);
    CodeFitOptions fo = opt.fit;
    fo.seed = opt.fit.seed + static_cast<uint64_t>(k);
    torch::Tensor z = fit_code_3d(model, holdout, fit_rows, fo);
    torch::NoGradGuard ng;
    // The fitting poses at every point: how well the network can drape this outfit at all
    // (against the unseen poses' figure: how well the fitted code carries to new poses).
    double fit_sum = 0;
    for (int64_t r : fit_rows) {
      DrapeBatch b = make_drape_batch(holdout, torch::tensor({r}, torch::kInt64), 0, false);
      fit_sum += chamfer_squared(b.frame.to_world(net->forward(b.body_c, z.unsqueeze(0))), b.target).item<double>();
    }
    fit_chamfer_sum += fit_sum;
    fit_samples += static_cast<int64_t>(fit_rows.size());
    auto& fc = per_class_fit[holdout.outfit_classes[k]];
    fc.first += fit_sum;
    fc.second += static_cast<int64_t>(fit_rows.size());
    double outfit_sum = 0;
    for (size_t r = opt.fit_poses; r < rows.size(); ++r) {
      DrapeBatch b = make_drape_batch(holdout, torch::tensor({rows[r]}, torch::kInt64), 0, false);
      torch::Tensor pred = b.frame.to_world(net->forward(b.body_c, z.unsqueeze(0)));
      const double c = chamfer_squared(pred, b.target).item<double>();
      chamfer_sum += c;
      outfit_sum += c;
      auto& pc = per_class[holdout.outfit_classes[k]];
      pc.first += c;
      pc.second += 1;
      if (opt.thickness_neighbours > 0 && torch::isfinite(pred).all().item<bool>()) {  // NaN: flagged by the Chamfer
        auto& th = per_class_thickness[holdout.outfit_classes[k]];
        th.first += cloud_thickness(cloud_vector(pred), opt.thickness_neighbours);
        th.second += cloud_thickness(cloud_vector(b.target), opt.thickness_neighbours);
      }
      if (opt.emd) {
        const int64_t P = std::min<int64_t>({pred.size(1), b.target.size(1), static_cast<int64_t>(opt.emd_points)});
        torch::Tensor a = pred.size(1) > P ? pred.index_select(1, torch::randperm(pred.size(1)).narrow(0, 0, P)) : pred;
        torch::Tensor t = b.target.size(1) > P ? b.target.index_select(1, torch::randperm(b.target.size(1)).narrow(0, 0, P))
                                               : b.target;
        emd_sum += emd_loss(a, t, opt.emd_eval).item<double>();
      }
      ++samples;
    }
    const int64_t measured = static_cast<int64_t>(rows.size()) - opt.fit_poses;
    per_outfit.push_back({{"id", holdout.outfit_ids[k]},
                          {"class", holdout.outfit_classes[k]},
                          {"chamfer_m2", outfit_sum / measured},
                          {"fit_chamfer_m2", fit_sum / static_cast<double>(fit_rows.size())},
                          {"poses", measured}});
  }
  if (samples == 0) throw_error("eval-drape", "no outfit has more poses than the fitting poses (" + std::to_string(opt.fit_poses) + ")");
  json out;
  out["chamfer_m2"] = chamfer_sum / samples;
  out["chamfer_convention"] = "mean over samples of (mean squared NN distance pred->gt + gt->pred), m^2";
  json pc = json::object(), pn = json::object();
  double worst = 0;
  for (auto& [cls, v] : per_class) {
    pc[cls] = v.first / v.second;
    pn[cls] = v.second;
    worst = std::max(worst, v.first / v.second);
  }
  out["per_class_chamfer_m2"] = pc;
  json pf = json::object();
  for (auto& [cls, v] : per_class_fit) pf[cls] = v.first / v.second;
  out["fit_chamfer_m2"] = fit_chamfer_sum / fit_samples;
  out["per_class_fit_chamfer_m2"] = pf;
  out["per_class_samples"] = pn;
  if (opt.thickness_neighbours > 0) {
    json tp = json::object(), tt = json::object(), tr = json::object();
    for (auto& [cls, v] : per_class_thickness) {
      const double n = double(per_class.at(cls).second);
      tp[cls] = v.first / n;
      tt[cls] = v.second / n;
      tr[cls] = v.second > 0 ? v.first / v.second : 0.0;
    }
    out["per_class_thickness_m"] = tp;
    out["per_class_true_thickness_m"] = tt;
    out["per_class_thickness_ratio"] = tr;
    out["thickness_convention"] = "median over points of the RMS distance of each point's " +
                                  std::to_string(opt.thickness_neighbours) +
                                  " nearest points (itself included) to their best-fit plane; mean over samples";
  }
  out["worst_class_chamfer_m2"] = worst;
  out["per_outfit"] = per_outfit;
  if (opt.emd) {
    out["emd_m"] = emd_sum / samples;
    out["emd_convention"] = "mean over samples of mean matched distance (auction, eps " +
                            std::to_string(opt.emd_eval.eps) + " m^2, " + std::to_string(opt.emd_eval.iterations) +
                            " rounds, " + std::to_string(opt.emd_points) + " points), m";
  }
  out["samples"] = samples;
  out["outfits"] = outfits;
  out["fit_poses"] = opt.fit_poses;
  out["fit_steps"] = opt.fit.steps;
  return out.dump(2);
}

}  // namespace pd
