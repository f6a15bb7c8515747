// Chamfer and auction-EMD kernels (see losses.h). Compiled with OpenMP.
#include "core/drape/losses.h"

#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/util/error.h"

namespace pd {
namespace {

using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

void check_cloud(const torch::Tensor& t, const char* name) {
  if (!t.defined() || t.dim() != 3 || t.size(2) != 3 || t.scalar_type() != torch::kFloat32)
    throw_error(std::string("point-cloud loss argument '") + name + "'", "expected a float32 (B,N,3) tensor");
}

// Structure-of-arrays copy of one cloud (N,3).
struct Soa {
  std::vector<float> x, y, z;
  explicit Soa(const float* p, int64_t n) : x(n), y(n), z(n) {
    for (int64_t i = 0; i < n; ++i) {
      x[i] = p[3 * i];
      y[i] = p[3 * i + 1];
      z[i] = p[3 * i + 2];
    }
  }
};

// For each query point: squared distance and index of its nearest target.
__attribute__((target_clones("avx2", "default"))) void nn_block(const float* q, int64_t i0, int64_t i1,
                                                                 const float* tx, const float* ty, const float* tz,
                                                                 int64_t M, float* dist, int64_t* index) {
  constexpr int64_t kChunk = 256;
  float buf[kChunk];
  for (int64_t i = i0; i < i1; ++i) {
    const float qx = q[3 * i], qy = q[3 * i + 1], qz = q[3 * i + 2];
    float best = std::numeric_limits<float>::max();
    int64_t besti = 0;
    for (int64_t j0 = 0; j0 < M; j0 += kChunk) {
      const int64_t len = std::min(kChunk, M - j0);
      float m = std::numeric_limits<float>::max();
#pragma omp simd reduction(min : m)
      for (int64_t j = 0; j < len; ++j) {
        const float dx = qx - tx[j0 + j], dy = qy - ty[j0 + j], dz = qz - tz[j0 + j];
        const float d = dx * dx + dy * dy + dz * dz;
        buf[j] = d;
        m = std::min(m, d);
      }
      if (m < best) {
        best = m;
        for (int64_t j = 0; j < len; ++j)
          if (buf[j] == m) {
            besti = j0 + j;
            break;
          }
      }
    }
    dist[i] = best;
    index[i] = besti;
  }
}

void nearest_one(const float* q, int64_t N, const float* t, int64_t M, float* dist, int64_t* index) {
  Soa s(t, M);
  at::parallel_for(0, N, 64, [&](int64_t b, int64_t e) {
    nn_block(q, b, e, s.x.data(), s.y.data(), s.z.data(), M, dist, index);
  });
}

struct ChamferFn : public torch::autograd::Function<ChamferFn> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& a_in, const torch::Tensor& b_in) {
    torch::Tensor a = a_in.contiguous(), b = b_in.contiguous();
    auto [dab, iab] = nearest_squared(a, b);
    auto [dba, iba] = nearest_squared(b, a);
    ctx->save_for_backward({a, b, iab, iba});
    return dab.mean(1) + dba.mean(1);
  }
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    auto s = ctx->get_saved_variables();
    torch::Tensor a = s[0], b = s[1], iab = s[2], iba = s[3];
    const int64_t N = a.size(1), M = b.size(1);
    torch::Tensor g = grads[0].view({-1, 1, 1});
    // d/da of mean_i |a_i - b_nn(i)|^2 and of mean_j |b_j - a_nn(j)|^2.
    torch::Tensor bn = torch::gather(b, 1, iab.unsqueeze(2).expand({-1, -1, 3}));
    torch::Tensor an = torch::gather(a, 1, iba.unsqueeze(2).expand({-1, -1, 3}));
    torch::Tensor d1 = (a - bn) * (2.0 / N);  // (B,N,3)
    torch::Tensor d2 = (b - an) * (2.0 / M);  // (B,M,3)
    torch::Tensor ga = d1.clone();
    ga.scatter_add_(1, iba.unsqueeze(2).expand({-1, -1, 3}), -d2);
    torch::Tensor gb = d2.clone();
    gb.scatter_add_(1, iab.unsqueeze(2).expand({-1, -1, 3}), -d1);
    return {ga * g, gb * g};
  }
};

// ---------------------------------------------------------------- auction
// Assignment of bidders x (n) to objects y (n) maximising -sum |x_i - y_a(i)|^2.
void auction_one(const float* x, const float* y, int64_t n, const AuctionOptions& opt, int64_t* assign) {
  Soa ys(y, n);
  std::vector<float> price(n, 0.0f);
  std::vector<int64_t> owner(n, -1);
  std::vector<int64_t> unassigned(n);
  for (int64_t i = 0; i < n; ++i) {
    unassigned[i] = i;
    assign[i] = -1;
  }
  std::vector<int64_t> bid_obj(n);
  std::vector<float> bid_val(n);
  std::vector<float> best_bid(n);
  std::vector<int64_t> best_bidder(n);
  for (int it = 0; it < opt.iterations && !unassigned.empty(); ++it) {
    const int64_t U = static_cast<int64_t>(unassigned.size());
    at::parallel_for(0, U, 16, [&](int64_t b, int64_t e) {
      for (int64_t u = b; u < e; ++u) {
        const int64_t i = unassigned[u];
        const float qx = x[3 * i], qy = x[3 * i + 1], qz = x[3 * i + 2];
        float v1 = -std::numeric_limits<float>::max(), v2 = v1;
        int64_t j1 = 0;
        for (int64_t j = 0; j < n; ++j) {
          const float dx = qx - ys.x[j], dy = qy - ys.y[j], dz = qz - ys.z[j];
          const float v = -(dx * dx + dy * dy + dz * dz) - price[j];
          if (v > v1) {
            v2 = v1;
            v1 = v;
            j1 = j;
          } else if (v > v2) {
            v2 = v;
          }
        }
        if (n == 1) v2 = v1;
        bid_obj[u] = j1;
        bid_val[u] = price[j1] + (v1 - v2) + opt.eps;
      }
    });
    // Resolve: each object goes to its highest bidder of this round (ties: first bidder).
    std::vector<int64_t> touched;
    touched.reserve(U);
    for (int64_t u = 0; u < U; ++u) best_bidder[bid_obj[u]] = -1;
    for (int64_t u = 0; u < U; ++u) {
      const int64_t j = bid_obj[u];
      if (best_bidder[j] < 0) {
        best_bidder[j] = unassigned[u];
        best_bid[j] = bid_val[u];
        touched.push_back(j);
      } else if (bid_val[u] > best_bid[j]) {
        best_bidder[j] = unassigned[u];
        best_bid[j] = bid_val[u];
      }
    }
    std::vector<int64_t> next;
    for (int64_t j : touched) {
      if (owner[j] >= 0) {
        assign[owner[j]] = -1;
        next.push_back(owner[j]);
      }
      owner[j] = best_bidder[j];
      assign[best_bidder[j]] = j;
      price[j] = best_bid[j];
    }
    for (int64_t u = 0; u < U; ++u)
      if (assign[unassigned[u]] < 0) next.push_back(unassigned[u]);
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    unassigned.swap(next);
  }
  // Force-assign leftovers to the nearest free object.
  if (!unassigned.empty()) {
    std::vector<int64_t> free_objs;
    for (int64_t j = 0; j < n; ++j)
      if (owner[j] < 0) free_objs.push_back(j);
    for (int64_t i : unassigned) {
      float best = std::numeric_limits<float>::max();
      size_t bk = 0;
      for (size_t k = 0; k < free_objs.size(); ++k) {
        const int64_t j = free_objs[k];
        const float dx = x[3 * i] - ys.x[j], dy = x[3 * i + 1] - ys.y[j], dz = x[3 * i + 2] - ys.z[j];
        const float d = dx * dx + dy * dy + dz * dz;
        if (d < best) {
          best = d;
          bk = k;
        }
      }
      assign[i] = free_objs[bk];
      owner[free_objs[bk]] = i;
      free_objs[bk] = free_objs.back();
      free_objs.pop_back();
    }
  }
}

struct EmdFn : public torch::autograd::Function<EmdFn> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& pred, const torch::Tensor& gt,
                               double eps, int64_t iterations) {
    AuctionOptions opt;
    opt.eps = static_cast<float>(eps);
    opt.iterations = static_cast<int>(iterations);
    torch::Tensor a = emd_assignment(pred, gt, opt);
    torch::Tensor y = torch::gather(gt.detach(), 1, a.unsqueeze(2).expand({-1, -1, 3}));
    torch::Tensor diff = pred.detach() - y;
    ctx->save_for_backward({diff});
    return diff.pow(2).sum(2);
  }
  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    torch::Tensor diff = ctx->get_saved_variables()[0];
    return {2.0 * diff * grads[0].unsqueeze(2), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

std::pair<torch::Tensor, torch::Tensor> nearest_squared(const torch::Tensor& a_in, const torch::Tensor& b_in) {
  check_cloud(a_in, "a");
  check_cloud(b_in, "b");
  if (a_in.size(0) != b_in.size(0)) throw_error("nearest_squared", "batch sizes differ");
  if (b_in.size(1) == 0) throw_error("nearest_squared", "target cloud is empty");
  torch::Tensor a = a_in.detach().contiguous(), b = b_in.detach().contiguous();
  const int64_t B = a.size(0), N = a.size(1), M = b.size(1);
  torch::Tensor d = torch::empty({B, N}, a.options());
  torch::Tensor idx = torch::empty({B, N}, a.options().dtype(torch::kInt64));
  for (int64_t k = 0; k < B; ++k)
    nearest_one(a[k].data_ptr<float>(), N, b[k].data_ptr<float>(), M, d[k].data_ptr<float>(),
                idx[k].data_ptr<int64_t>());
  return {d, idx};
}

torch::Tensor chamfer_squared(const torch::Tensor& a, const torch::Tensor& b) {
  check_cloud(a, "a");
  check_cloud(b, "b");
  return ChamferFn::apply(a, b);
}

torch::Tensor surface_squared(const torch::Tensor& pred, const torch::Tensor& target, const torch::Tensor& normals) {
  check_cloud(pred, "pred");
  check_cloud(target, "target");
  check_cloud(normals, "normals");
  if (!normals.sizes().equals(target.sizes())) throw_error("surface_squared", "normals must have the target's shape");
  auto [d2, idx] = nearest_squared(pred, target);
  (void)d2;
  const torch::Tensor gather = idx.unsqueeze(2).expand({idx.size(0), idx.size(1), 3});
  const torch::Tensor t = target.detach().gather(1, gather), n = normals.detach().gather(1, gather);
  const torch::Tensor across = ((pred - t) * n).sum(2);  // (B,N) signed distance to the local plane
  return across.square().mean(1);
}

torch::Tensor emd_assignment(const torch::Tensor& pred_in, const torch::Tensor& gt_in, const AuctionOptions& opt) {
  check_cloud(pred_in, "pred");
  check_cloud(gt_in, "gt");
  if (pred_in.sizes() != gt_in.sizes())
    throw_error("emd", "pred and gt must have the same shape (B,N,3), got " + std::to_string(pred_in.size(1)) +
                           " vs " + std::to_string(gt_in.size(1)) + " points");
  torch::Tensor p = pred_in.detach().contiguous(), g = gt_in.detach().contiguous();
  const int64_t B = p.size(0), N = p.size(1);
  torch::Tensor a = torch::empty({B, N}, p.options().dtype(torch::kInt64));
  for (int64_t k = 0; k < B; ++k) auction_one(p[k].data_ptr<float>(), g[k].data_ptr<float>(), N, opt, a[k].data_ptr<int64_t>());
  return a;
}

torch::Tensor emd_assigned_squared(const torch::Tensor& pred, const torch::Tensor& gt, const AuctionOptions& opt) {
  return EmdFn::apply(pred, gt, static_cast<double>(opt.eps), static_cast<int64_t>(opt.iterations));
}

torch::Tensor emd_loss(const torch::Tensor& pred, const torch::Tensor& gt, const AuctionOptions& opt) {
  return torch::sqrt(emd_assigned_squared(pred, gt, opt) + 1e-12).mean(1);
}

}  // namespace pd
