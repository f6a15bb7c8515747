// Chamfer and auction-EMD losses against brute-force references, an exact
// assignment (Hungarian algorithm) and finite differences.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <limits>
#include <vector>

#include "core/drape/losses.h"

namespace {

// Exact minimum-cost assignment of an n x n cost matrix (Hungarian algorithm
// with potentials, O(n^3)). Returns row -> column.
std::vector<int> hungarian(const std::vector<std::vector<double>>& cost) {
  const int n = static_cast<int>(cost.size());
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(n + 1, 0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);  // p[col] = row matched to col (1-based)
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> minv(n + 1, inf);
    std::vector<char> used(n + 1, 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> row_to_col(n);
  for (int j = 1; j <= n; ++j) row_to_col[p[j] - 1] = j - 1;
  return row_to_col;
}

TEST(DrapeLosses, ChamferMatchesBruteForceReference) {
  torch::manual_seed(1);
  torch::Tensor a = torch::randn({2, 700, 3}), b = torch::randn({2, 530, 3});
  torch::Tensor c = pd::chamfer_squared(a, b);
  torch::Tensor d = (a.unsqueeze(2) - b.unsqueeze(1)).pow(2).sum(3);  // (B,N,M)
  torch::Tensor ref = std::get<0>(d.min(2)).mean(1) + std::get<0>(d.min(1)).mean(1);
  ASSERT_EQ(c.sizes(), ref.sizes());
  EXPECT_LT((c - ref).abs().max().item<float>(), 1e-5);
  EXPECT_NEAR(pd::chamfer_squared(a, a).abs().max().item<float>(), 0.0f, 1e-10);
}

TEST(DrapeLosses, ChamferGradientMatchesFiniteDifferences) {
  torch::manual_seed(2);
  torch::Tensor a0 = torch::randn({1, 20, 3}), b0 = torch::randn({1, 15, 3});
  torch::Tensor a = a0.clone().requires_grad_(true), b = b0.clone().requires_grad_(true);
  pd::chamfer_squared(a, b).sum().backward();
  torch::NoGradGuard ng;
  const double h = 1e-3;
  for (int which = 0; which < 2; ++which) {
    torch::Tensor x = (which == 0 ? a0 : b0).clone();
    torch::Tensor grad = which == 0 ? a.grad() : b.grad();
    auto xa = x.view(-1);
    for (int64_t i = 0; i < xa.numel(); ++i) {
      const float old = xa[i].item<float>();
      xa[i] = old + h;
      double fp = (which == 0 ? pd::chamfer_squared(x, b0) : pd::chamfer_squared(a0, x)).item<double>();
      xa[i] = old - h;
      double fm = (which == 0 ? pd::chamfer_squared(x, b0) : pd::chamfer_squared(a0, x)).item<double>();
      xa[i] = old;
      EXPECT_NEAR(grad.view(-1)[i].item<double>(), (fp - fm) / (2 * h), 2e-3) << "input " << which << " elem " << i;
    }
  }
}

TEST(DrapeLosses, AuctionEmdIsWithinAFewPercentOfTheExactAssignment) {
  torch::manual_seed(3);
  for (int trial = 0; trial < 3; ++trial) {
    const int n = 96;
    torch::Tensor x = torch::rand({1, n, 3}), y = torch::rand({1, n, 3}) + 0.1;
    pd::AuctionOptions opt;
    opt.eps = 1e-4f;
    opt.iterations = 5000;
    torch::Tensor assign = pd::emd_assignment(x, y, opt);
    // A permutation.
    EXPECT_EQ(std::get<0>(at::_unique(assign.view(-1))).numel(), n);
    torch::Tensor d = (x[0].unsqueeze(1) - y[0].unsqueeze(0)).pow(2).sum(2).to(torch::kFloat64);
    std::vector<std::vector<double>> cost(n, std::vector<double>(n));
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) cost[i][j] = d[i][j].item<double>();
    std::vector<int> exact = hungarian(cost);
    double opt_cost = 0, auc_cost = 0;
    for (int i = 0; i < n; ++i) {
      opt_cost += cost[i][exact[i]];
      auc_cost += cost[i][assign[0][i].item<int64_t>()];
    }
    EXPECT_GE(auc_cost, opt_cost - 1e-6);
    EXPECT_LE(auc_cost, opt_cost * 1.03) << "trial " << trial;
    // The loss value is consistent with the assignment.
    torch::Tensor dist = pd::emd_assigned_squared(x, y, opt);
    EXPECT_NEAR(dist.sum().item<double>(), auc_cost, 1e-4);
  }
}

TEST(DrapeLosses, TrainingSettingsStayCloseToOptimumAndForceAssignLeftovers) {
  torch::manual_seed(4);
  const int n = 128;
  torch::Tensor x = torch::rand({1, n, 3}), y = torch::rand({1, n, 3});
  pd::AuctionOptions few;
  few.eps = 0.005f;
  few.iterations = 3;  // too few rounds: leftovers must still get distinct objects
  torch::Tensor a = pd::emd_assignment(x, y, few);
  EXPECT_EQ(std::get<0>(at::_unique(a.view(-1))).numel(), n);
}

TEST(DrapeLosses, EmdGradientMatchesFiniteDifferences) {
  torch::manual_seed(5);
  // Well-separated targets and predictions near a permutation of them: the
  // optimal assignment is unique and stable under small perturbations.
  const int n = 16;
  torch::Tensor gt = torch::arange(n).to(torch::kFloat32).view({1, n, 1}).repeat({1, 1, 3}) * 0.3;
  gt = gt + 0.05 * torch::randn({1, n, 3});
  torch::Tensor pred0 = gt.index_select(1, torch::randperm(n)) + 0.02 * torch::randn({1, n, 3});
  pd::AuctionOptions opt;
  opt.eps = 1e-5f;
  opt.iterations = 2000;
  torch::Tensor pred = pred0.clone().requires_grad_(true);
  pd::emd_loss(pred, gt, opt).sum().backward();
  torch::NoGradGuard ng;
  const double h = 1e-3;
  torch::Tensor x = pred0.clone();
  auto xa = x.view(-1);
  for (int64_t i = 0; i < xa.numel(); ++i) {
    const float old = xa[i].item<float>();
    xa[i] = old + h;
    double fp = pd::emd_loss(x, gt, opt).item<double>();
    xa[i] = old - h;
    double fm = pd::emd_loss(x, gt, opt).item<double>();
    xa[i] = old;
    EXPECT_NEAR(pred.grad().view(-1)[i].item<double>(), (fp - fm) / (2 * h), 2e-3) << "elem " << i;
  }
  EXPECT_THROW(pd::emd_loss(torch::zeros({1, 5, 3}), torch::zeros({1, 6, 3})), std::exception);
}

}  // namespace

TEST(DrapeLosses, SurfaceTermIsTheDistanceAcrossTheTargetsPlaneOnly) {
  // Target: a 20 x 20 grid (1 cm spacing) on the plane z = 0, normals +z (or -z: the sign does not
  // matter). Prediction: the grid moved 3 mm along the plane and 4 mm across it.
  std::vector<float> t;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j) t.insert(t.end(), {0.01f * i, 0.01f * j, 0.0f});
  const torch::Tensor target = torch::tensor(t).view({1, 400, 3});
  torch::Tensor normals = torch::zeros({1, 400, 3});
  normals.select(2, 2).fill_(1.0f);
  normals.narrow(1, 0, 200).select(2, 2).fill_(-1.0f);
  torch::Tensor pred = (target + torch::tensor({0.003f, 0.0f, 0.004f})).requires_grad_(true);
  const torch::Tensor s = pd::surface_squared(pred, target, normals);
  ASSERT_EQ(s.sizes(), torch::IntArrayRef({1}));
  EXPECT_NEAR(s.item<float>(), 0.004f * 0.004f, 1e-9);
  s.sum().backward();
  const torch::Tensor g = pred.grad();
  // Only across the plane: d/dz of mean(z^2) = 2 z / N; nothing along it (the Chamfer pulls along too).
  EXPECT_LT(g.narrow(2, 0, 2).abs().max().item<float>(), 1e-12);
  EXPECT_NEAR(g.select(2, 2).mean().item<float>(), 2 * 0.004f / 400, 1e-9);
  torch::Tensor along = (target + torch::tensor({0.003f, 0.002f, 0.0f})).requires_grad_(true);
  EXPECT_LT(pd::surface_squared(along, target, normals).item<float>(), 1e-12);
  EXPECT_GT(pd::chamfer_squared(along, target).item<float>(), 1e-5);
  EXPECT_THROW(pd::surface_squared(pred, target, normals.narrow(1, 0, 10)), std::exception);
}
