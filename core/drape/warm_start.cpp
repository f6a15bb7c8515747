// Warm start of a draping model from another (see warm_start.h).
#include "core/drape/warm_start.h"

#include <torch/torch.h>

#include <algorithm>
#include <map>
#include <sstream>

#include "core/drape/code_fit.h"
#include "core/util/error.h"
#include "core/util/job.h"

namespace pd {

InitFromModel init_from_model(DrapeModel& model, const DrapeModel& src, const std::string& where,
                              const DrapeData* train, JobContext* ctx) {
  // Same parameter shapes are not enough: grid sizes and the output mode change the function.
  const DrapeConfig &c = model.config, &o = src.config;
  const auto heads = [](const DrapeConfig& k) {
    std::ostringstream s;
    for (const auto& block : k.blocks) {
      s << '[';
      for (const auto& h : block) s << h.dim << "D/" << h.grid << '/' << h.features << ' ';
      s << ']';
    }
    return s.str();
  };
  const bool same_trunk = c.code_dim == o.code_dim && c.width == o.width && c.output_hidden == o.output_hidden &&
                          c.output_residual == o.output_residual && c.style_mlp == o.style_mlp;
  const std::string hc = heads(c), ho = heads(o);
  const bool appended = c.blocks.size() > o.blocks.size() && hc.compare(0, ho.size(), ho) == 0;
  if (!same_trunk || (hc != ho && !appended))
    throw_error(where, "network config '" + o.name + "' (width " + std::to_string(o.width) + ", blocks " + ho +
                           ") differs from '" + c.name + "' (width " + std::to_string(c.width) + ", blocks " + hc +
                           "), and is not it with blocks appended");
  InitFromModel r;
  if (appended) {
    model.net->grow_from(*src.net, kGrowGain, where);
    r.grown_blocks = static_cast<int>(c.blocks.size() - o.blocks.size());
  } else {
    torch::NoGradGuard ng;
    // The same config builds the same parameters (names and shapes).
    auto from = src.net->named_parameters();
    for (auto& p : model.net->named_parameters()) p.value().copy_(from[p.key()]);
  }
  torch::NoGradGuard ng;
  const auto class_of = [](const DrapeModel& m, size_t k) {
    return k < m.outfit_classes.size() ? m.outfit_classes[k] : std::string();
  };
  std::map<std::string, int64_t> src_row;
  for (size_t i = 0; i < src.outfit_ids.size(); ++i) src_row[src.outfit_ids[i]] = static_cast<int64_t>(i);
  std::vector<int64_t> fresh;
  for (size_t i = 0; i < model.outfit_ids.size(); ++i) {
    auto it = src_row.find(model.outfit_ids[i]);
    // Ids restart at 00000 in every dataset: an outfit of another set must not take a code.
    if (it == src_row.end() || it->second >= src.codes.size(0) ||
        class_of(src, static_cast<size_t>(it->second)) != class_of(model, i)) {
      fresh.push_back(static_cast<int64_t>(i));
      continue;
    }
    model.codes[static_cast<int64_t>(i)].copy_(src.codes[it->second]);
    ++r.copied;
  }
  if (!train || fresh.empty() || src.codes.size(0) == 0) return r;
  if (train->num_outfits() != model.codes.size(0))
    throw_error(where, "the training data has " + std::to_string(train->num_outfits()) + " outfits for " +
                           std::to_string(model.codes.size(0)) + " codes");
  // Candidates: the source codes of outfits of the same class; when it has none, at most
  // kInitAnyClassCandidates of all codes, evenly spaced (each candidate is a forward pass).
  std::map<std::string, torch::Tensor> by_class;
  const auto candidates_for = [&](const std::string& cls) {
    auto it = by_class.find(cls);
    if (it != by_class.end()) return it->second;
    std::vector<int64_t> rows;
    const int64_t n = src.codes.size(0);
    for (size_t k = 0; k < src.outfit_classes.size() && k < static_cast<size_t>(n); ++k)
      if (src.outfit_classes[k] == cls) rows.push_back(static_cast<int64_t>(k));
    if (rows.empty()) {
      const int64_t m = std::min<int64_t>(n, kInitAnyClassCandidates);
      for (int64_t k = 0; k < m; ++k) rows.push_back(k * n / m);
    }
    torch::Tensor c = src.codes.index_select(0, torch::tensor(rows, torch::kInt64));
    by_class[cls] = c;
    return c;
  };
  const auto groups = rows_by_outfit(*train);
  for (size_t j = 0; j < fresh.size(); ++j) {
    if (ctx) {
      ctx->check_cancelled();
      ctx->report(static_cast<long>(j), static_cast<long>(fresh.size()), 0.0, "initial codes of the new outfits");
    }
    const auto& rows = groups[static_cast<size_t>(fresh[j])];
    if (rows.empty()) continue;
    torch::manual_seed(static_cast<uint64_t>(fresh[j]));
    const torch::Tensor cand = candidates_for(class_of(model, static_cast<size_t>(fresh[j])));
    const CodeFitOptions fit;  // the start selection of fit_code_3d, no steps
    torch::Tensor z = best_fitting_codes(model.net, *train, rows[0], cand, 1, fit.points);
    model.codes[fresh[j]].copy_(project_to_unit_ball(z).squeeze(0));
    ++r.nearest;
  }
  return r;
}

}  // namespace pd
