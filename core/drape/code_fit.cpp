// 3D code fitting with the network frozen (see code_fit.h).
#include "core/drape/code_fit.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>

#include "core/drape/losses.h"
#include "core/util/error.h"

namespace pd {

torch::Tensor best_fitting_codes(DrapeNet& net, const DrapeData& data, int64_t row, const torch::Tensor& cand,
                                 int64_t count, int points) {
  torch::NoGradGuard ng;
  DrapeBatch b = make_drape_batch(data, torch::tensor({row}, torch::kInt64), std::min(points, 1024), true);
  std::vector<torch::Tensor> losses;
  for (int64_t k0 = 0; k0 < cand.size(0); k0 += 16) {
    const int64_t k = std::min<int64_t>(16, cand.size(0) - k0);
    torch::Tensor pc = net->forward(b.body_c.expand({k, -1, -1}).contiguous(), cand.narrow(0, k0, k));
    torch::Tensor pw = torch::bmm(pc, b.frame.R.expand({k, -1, -1}).transpose(1, 2)) + b.frame.t;
    losses.push_back(chamfer_squared(pw, b.target.expand({k, -1, -1}).contiguous()));
  }
  torch::Tensor l = torch::cat(losses);
  return cand.index_select(0, std::get<1>(l.topk(std::min<int64_t>(count, l.size(0)), 0, false)));
}

torch::Tensor fit_code_3d(DrapeModel& model, const DrapeData& data, const std::vector<int64_t>& rows_in,
                          const CodeFitOptions& opt) {
  if (rows_in.empty()) throw_error("fit_code_3d", "no samples to fit");
  torch::manual_seed(opt.seed);
  DrapeNet& net = model.net;
  for (auto& p : net->parameters()) p.set_requires_grad(false);
  torch::Tensor rows = torch::tensor(rows_in, torch::kInt64);
  const int64_t R = rows.size(0);
  const int d = model.config.code_dim;
  // Starting points: the training codes that fit the first sample best.
  torch::Tensor cand = model.codes.defined() && model.codes.size(0) > 0 ? model.codes.detach()
                                                                      : torch::randn({8, d}) * 0.1;
  const torch::Tensor start = best_fitting_codes(net, data, rows_in[0], cand, opt.starts, opt.points);
  const int64_t S = start.size(0);
  torch::Tensor z = start.clone().requires_grad_(true);
  torch::optim::Adam adam({z}, torch::optim::AdamOptions(opt.lr).betas({0.5, 0.9}).eps(1e-4));
  torch::Tensor best = project_to_unit_ball(start.narrow(0, 0, 1)).squeeze(0);
  double best_loss = INFINITY;
  for (int step = 0; step <= opt.steps; ++step) {
    DrapeBatch b = make_drape_batch(data, rows, opt.points, true);
    // (S*R) forward: every start on every row.
    torch::Tensor zc = z.repeat_interleave(R, 0);
    torch::Tensor bc = b.body_c.repeat({S, 1, 1});
    torch::Tensor pc = net->forward(bc, zc);
    torch::Tensor pw = torch::bmm(pc, b.frame.R.repeat({S, 1, 1}).transpose(1, 2)) + b.frame.t.repeat({S, 1, 1});
    torch::Tensor per = chamfer_squared(pw, b.target.repeat({S, 1, 1})).view({S, R}).mean(1);  // (S)
    {
      torch::NoGradGuard ng;
      auto [v, i] = per.min(0);
      if (v.item<double>() < best_loss) {
        best_loss = v.item<double>();
        best = project_to_unit_ball(z.detach().index_select(0, i.view({1}))).squeeze(0).clone();
      }
    }
    if (step == opt.steps) break;
    adam.zero_grad();
    per.sum().backward();
    adam.step();
  }
  for (auto& p : net->parameters()) p.set_requires_grad(true);
  return best;
}

}  // namespace pd
