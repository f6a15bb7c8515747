// The draping network's fused code-gradient path (see network.h,
// DrapeNetImpl::forward): with every weight frozen - the outfit-code fit - the
// only inputs that need a gradient are the AdaIN (gamma, beta) rows, which the
// code MLP produces. One custom autograd function runs the fused forward while
// keeping what its backward needs, and a hand-written backward returns
// d loss / d (gamma, beta) without weight gradients, autograd graph or per-op
// temporaries. A batch of codes (the fit's parallel starts) is split across the
// threads one sample each; a single sample uses the threads inside its kernels.
//
// Backward formulas, per sample, rows n = points:
//   AdaIN  y = relu(xhat (1 + gamma) + beta), xhat = (x - mean) rstd:
//          g = gy [y > 0];  dgamma = sum_n g xhat;  dbeta = sum_n g;
//          gx = rstd (1 + gamma) (g - dbeta / N - xhat dgamma / N)
//   slice  y = sum_t w_t(k) c[idx_t]:  gc = splat(gy);  gk = sum_t dw_t <c[idx_t], gy>
//   splat  c = sum_n sum_t w_t(k_n) v_n:  gv = slice(gc);  gk = sum_t dw_t <gc[idx_t], v>
//   3x3(x3) conv, zero padding: adjoint = the same conv with in/out swapped and the taps flipped
//   keys   k = (tanh(A (p + s delta) + b) + 1) (G - 1) / 2:  gdelta = s A^T (gk (G - 1) / 2 (1 - tanh^2))
#include <ATen/Parallel.h>
#include <ATen/record_function.h>
#include <torch/torch.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "core/drape/kernels.h"
#include "core/drape/network.h"
#include "core/drape/ops.h"
#include "core/util/error.h"

namespace pd {

using namespace drape_ops::kernels;
using torch::autograd::AutogradContext;
using torch::autograd::tensor_list;

namespace {

torch::Tensor empty2(int64_t r, int64_t c) { return torch::empty({r, c}, torch::kFloat32); }

// 3x3 / 3x3x3 convolution (zero padding 1) of one sample's channels-last grid (cells,f).
torch::Tensor grid_conv(const torch::Tensor& grid, const torch::Tensor& w, int dim, int64_t G, int64_t f) {
  if (dim == 2) {
    torch::Tensor img = grid.view({1, G, G, f}).permute({0, 3, 1, 2});
    torch::Tensor y = torch::conv2d(img, w, {}, 1, 1);
    return y.permute({0, 2, 3, 1}).reshape({G * G, f});
  }
  return drape_ops::conv3x3x3_channels_last(grid.view({1, G * G * G, f}), w, {}, 1, G, f).view({G * G * G, f});
}

// Saved tensors of one sample, pushed in forward order and popped in reverse by
// the backward (a stack: the backward visits the layers last to first).
struct Stack {
  std::vector<torch::Tensor> t;
  void push(torch::Tensor x) { t.push_back(std::move(x)); }
  torch::Tensor pop() {
    if (t.empty()) throw_error("drape code gradient", "saved-state stack underflow");
    torch::Tensor x = std::move(t.back());
    t.pop_back();
    return x;
  }
};

}  // namespace

// Friend of DrapeNetImpl: the per-sample forward and backward.
struct DrapeNetImpl::CodeGrad {
  struct Weights {  // contiguous copies in the layouts the kernels use
    torch::Tensor stem_t, out1_t, out2_t;
    std::vector<torch::Tensor> kv_t, union_t;            // transposed for x @ W^T
    std::vector<std::vector<torch::Tensor>> conv, conv_adj;  // forward and adjoint grid-conv weights
  };

  static Weights weights(DrapeNetImpl& net) {
    Weights w;
    w.stem_t = net.stem_w_.t().contiguous();
    w.out1_t = net.out1_w_.t().contiguous();
    w.out2_t = net.out2_w_.t().contiguous();
    for (Block& b : net.blocks_) {
      w.kv_t.push_back(b.kv_w.t().contiguous());
      w.union_t.push_back(b.union_w.t().contiguous());
      std::vector<torch::Tensor> c, ca;
      for (Head& h : b.heads) {
        if (h.spec.dim == 2) {
          c.push_back(h.conv_w.contiguous(at::MemoryFormat::ChannelsLast));
          ca.push_back(h.conv_w.transpose(0, 1).flip({2, 3}).contiguous(at::MemoryFormat::ChannelsLast));
        } else {
          c.push_back(h.conv_w.contiguous());
          ca.push_back(h.conv_w.transpose(0, 1).flip({2, 3, 4}).contiguous());
        }
      }
      w.conv.push_back(c);
      w.conv_adj.push_back(ca);
    }
    return w;
  }

  // One sample: p (N,3), ab (2T) -> out (N,3); pushes its saved state.
  static void forward(DrapeNetImpl& net, const Weights& W, const torch::Tensor& p, const float* ab, float* out,
                      Stack& st) {
    const int64_t N = p.size(0), C = net.config_.width, T = net.adain_total_;
    const float* pp = p.data_ptr<float>();
    torch::Tensor h0 = torch::mm(p, W.stem_t);
    torch::Tensor x = empty2(N, C);  // the trunk, updated in place by each block's residual
    st.push(adain_fwd(h0.data_ptr<float>(), C, N, C, ab + net.adain_stem_, ab + T + net.adain_stem_, Out::kRelu,
                      x.data_ptr<float>(), C));
    st.push(h0);
    for (size_t bi = 0; bi < net.blocks_.size(); ++bi) {
      Block& b = net.blocks_[bi];
      torch::Tensor kv = torch::mm(x, W.kv_t[bi]);  // (N,K)
      const int64_t K = kv.size(1);
      int64_t F = 0;
      for (Head& h : b.heads) F += h.spec.features;
      torch::Tensor U = empty2(N, F);
      const float* kvp = kv.data_ptr<float>();
      int64_t col = 0;
      for (size_t hi = 0; hi < b.heads.size(); ++hi) {
        Head& h = b.heads[hi];
        const int D = h.spec.dim, G = h.spec.grid, f = h.spec.features, TT = 1 << D;
        const int64_t off = h.kv_offset;
        torch::Tensor idx = torch::empty({N, TT}, torch::kInt32), w = empty2(N, TT);
        torch::Tensor dw = empty2(N, TT * D), th = empty2(N, D);
        int32_t* ip = idx.data_ptr<int32_t>();
        float* wp = w.data_ptr<float>();
        float* dwp = dw.data_ptr<float>();
        float* thp = th.data_ptr<float>();
        const float s = h.offset_scale.item<float>();
        const float* A = h.key_w.data_ptr<float>();
        const float* kb = h.key_b.data_ptr<float>();
        const float* db = h.delta_b.data_ptr<float>();
        const float half = 0.5f * static_cast<float>(G - 1);
        at::parallel_for(0, N, 1024, [&](int64_t n0, int64_t n1) {
          for (int64_t n = n0; n < n1; ++n) {
            const float* r = kvp + n * K + off;
            float q[3], g[3];
            for (int d = 0; d < 3; ++d) q[d] = pp[3 * n + d] + s * (r[d] + db[d]);
            for (int d = 0; d < D; ++d) {
              const float t = key_tanh(A[3 * d] * q[0] + A[3 * d + 1] * q[1] + A[3 * d + 2] * q[2] + kb[d]);
              thp[n * D + d] = t;
              g[d] = (t + 1.0f) * half;
            }
            point_taps(g, D, G, ip + n * TT, wp + n * TT, dwp + n * TT * D);
          }
        });
        torch::Tensor vn = empty2(N, f);
        torch::Tensor sv = adain_fwd(kvp + off + 3, K, N, f, ab + h.adain_values, ab + T + h.adain_values,
                                     Out::kPlain, vn.data_ptr<float>(), f);
        const int64_t cells = D == 2 ? int64_t(G) * G : int64_t(G) * G * G;
        torch::Tensor grid = torch::zeros({cells, f}, torch::kFloat32);
        splat_kernel(vn.data_ptr<float>(), ip, wp, N, TT, f, cells, grid.data_ptr<float>());
        torch::Tensor conv = grid_conv(grid, W.conv[bi][hi], D, G, f).contiguous();
        torch::Tensor y = empty2(N, f);
        slice_kernel(conv.data_ptr<float>(), ip, wp, N, TT, f, y.data_ptr<float>());
        torch::Tensor sy = adain_fwd(y.data_ptr<float>(), f, N, f, ab + h.adain_out, ab + T + h.adain_out, Out::kRelu,
                                     U.data_ptr<float>() + col, F);
        for (torch::Tensor t : {idx, w, dw, th, sv, vn, conv, y, sy}) st.push(t);
        col += f;
      }
      torch::Tensor u = torch::mm(U, W.union_t[bi]);  // (N,C)
      torch::Tensor su = adain_fwd(u.data_ptr<float>(), C, N, C, ab + b.adain_union, ab + T + b.adain_union,
                                   Out::kAddRelu, x.data_ptr<float>(), C);
      for (torch::Tensor t : {kv, u, su}) st.push(t);
    }
    const int64_t H = net.config_.output_hidden;
    torch::Tensor hh = torch::mm(x, W.out1_t);
    torch::Tensor o1 = empty2(N, H);
    torch::Tensor so = adain_fwd(hh.data_ptr<float>(), H, N, H, ab + net.adain_out_, ab + T + net.adain_out_,
                                 Out::kRelu, o1.data_ptr<float>(), H);
    torch::Tensor o = torch::addmm(net.out2_b_, o1, W.out2_t);
    if (net.config_.output_residual) o.add_(p);
    std::memcpy(out, o.data_ptr<float>(), sizeof(float) * N * 3);
    for (torch::Tensor t : {hh, so}) st.push(t);
  }

  // One sample: go (N,3) -> gab (2T), popping the state forward pushed.
  static void backward(DrapeNetImpl& net, const Weights& W, const float* ab, const float* go_p, int64_t N, float* gab,
                       Stack& st) {
    const int64_t C = net.config_.width, T = net.adain_total_, H = net.config_.output_hidden;
    torch::Tensor go = torch::from_blob(const_cast<float*>(go_p), {N, 3}, torch::kFloat32);
    torch::Tensor so = st.pop(), hh = st.pop();
    torch::Tensor go1 = torch::mm(go, net.out2_w_);  // (N,H)
    torch::Tensor gh = empty2(N, H);
    adain_bwd(hh.data_ptr<float>(), H, go1.data_ptr<float>(), H, N, H, so,
              ab + net.adain_out_, true, gab + net.adain_out_, gab + T + net.adain_out_, gh.data_ptr<float>(), H);
    torch::Tensor gx = torch::mm(gh, net.out1_w_);  // (N,C)
    for (int64_t bi = static_cast<int64_t>(net.blocks_.size()) - 1; bi >= 0; --bi) {
      Block& b = net.blocks_[bi];
      torch::Tensor su = st.pop(), u = st.pop(), kv = st.pop();
      const int64_t K = kv.size(1), F = b.union_w.size(1);
      torch::Tensor gu = empty2(N, C);
      adain_bwd(u.data_ptr<float>(), C, gx.data_ptr<float>(), C, N, C, su,
                ab + b.adain_union, true, gab + b.adain_union, gab + T + b.adain_union, gu.data_ptr<float>(), C);
      torch::Tensor gU = torch::mm(gu, b.union_w);  // (N,F)
      torch::Tensor gkv = empty2(N, K);
      int64_t col = F;
      for (int64_t hi = static_cast<int64_t>(b.heads.size()) - 1; hi >= 0; --hi) {
        Head& h = b.heads[hi];
        const int D = h.spec.dim, G = h.spec.grid, f = h.spec.features, TT = 1 << D;
        const int64_t off = h.kv_offset;
        col -= f;
        torch::Tensor sy = st.pop(), y = st.pop(), conv = st.pop(), vn = st.pop(), sv = st.pop();
        torch::Tensor th = st.pop(), dw = st.pop(), w = st.pop(), idx = st.pop();
        const int32_t* ip = idx.data_ptr<int32_t>();
        const float* wp = w.data_ptr<float>();
        const float* dwp = dw.data_ptr<float>();
        const int64_t cells = conv.size(0);
        torch::Tensor gy = empty2(N, f);
        adain_bwd(y.data_ptr<float>(), f, gU.data_ptr<float>() + col, F, N, f, sy,
                  ab + h.adain_out, true, gab + h.adain_out, gab + T + h.adain_out, gy.data_ptr<float>(), f);
        torch::Tensor gconv = torch::zeros({cells, f}, torch::kFloat32);
        torch::Tensor gk = empty2(N, D), gk2 = empty2(N, D);
        splat_key_grad_kernel(gy.data_ptr<float>(), conv.data_ptr<float>(), ip, wp, dwp, N, TT, D, f, cells,
                              gconv.data_ptr<float>(), gk.data_ptr<float>());
        torch::Tensor ggrid = grid_conv(gconv, W.conv_adj[bi][hi], D, G, f).contiguous();
        torch::Tensor gvn = empty2(N, f);
        slice_key_grad_kernel(ggrid.data_ptr<float>(), vn.data_ptr<float>(), ip, wp, dwp, N, TT, D, f,
                              gvn.data_ptr<float>(), gk2.data_ptr<float>());
        const float* kvp = kv.data_ptr<float>();
        float* gkvp = gkv.data_ptr<float>();
        adain_bwd(kvp + off + 3, K, gvn.data_ptr<float>(), f, N, f, sv, ab + h.adain_values, false,
                  gab + h.adain_values, gab + T + h.adain_values, gkvp + off + 3, K);
        const float s = h.offset_scale.item<float>();
        const float* A = h.key_w.data_ptr<float>();
        const float half = 0.5f * static_cast<float>(G - 1);
        const float* g1 = gk.data_ptr<float>();
        const float* g2 = gk2.data_ptr<float>();
        const float* thp = th.data_ptr<float>();
        at::parallel_for(0, N, 2048, [&](int64_t n0, int64_t n1) {
          for (int64_t n = n0; n < n1; ++n) {
            float q[3] = {0, 0, 0};
            for (int d = 0; d < D; ++d) {
              const float t = thp[n * D + d];
              const float k = (g1[n * D + d] + g2[n * D + d]) * half * (1.0f - t * t);
              for (int e = 0; e < 3; ++e) q[e] += A[3 * d + e] * k;
            }
            for (int e = 0; e < 3; ++e) gkvp[n * K + off + e] = s * q[e];
          }
        });
      }
      gx.add_(torch::mm(gkv, b.kv_w));
    }
    torch::Tensor h0 = st.pop(), s0 = st.pop();
    adain_bwd(h0.data_ptr<float>(), C, gx.data_ptr<float>(), C, N, C, s0,
              ab + net.adain_stem_, true, gab + net.adain_stem_, gab + T + net.adain_stem_, nullptr, 0);
  }
};

namespace {

struct CodeGradFn : public torch::autograd::Function<CodeGradFn> {
  static torch::Tensor forward(AutogradContext* ctx, const torch::Tensor& ab_in, const torch::Tensor& p_in,
                               DrapeNetImpl* net) {
    RECORD_FUNCTION("pd::drape_code_grad_forward", std::vector<c10::IValue>());
    // Plain data from here on: the per-sample threads do not inherit the grad mode.
    torch::Tensor ab = ab_in.detach().contiguous(), p = p_in.detach().contiguous();
    const int64_t B = p.size(0), N = p.size(1);
    const auto W = DrapeNetImpl::CodeGrad::weights(*net);
    torch::Tensor out = torch::empty({B, N, 3}, torch::kFloat32);
    std::vector<Stack> stacks(B);
    auto one = [&](int64_t b) {
      DrapeNetImpl::CodeGrad::forward(*net, W, p[b], ab[b].data_ptr<float>(), out[b].data_ptr<float>(), stacks[b]);
    };
    if (B == 1) {
      one(0);
    } else {
      at::parallel_for(0, B, 1, [&](int64_t b0, int64_t b1) {
        for (int64_t b = b0; b < b1; ++b) one(b);
      });
    }
    std::vector<torch::Tensor> saved{ab};
    std::vector<int64_t> counts;
    for (Stack& s : stacks) {
      counts.push_back(static_cast<int64_t>(s.t.size()));
      saved.insert(saved.end(), s.t.begin(), s.t.end());
    }
    ctx->save_for_backward(saved);
    ctx->saved_data["counts"] = counts;
    // The network outlives the graph of one fit step (the caller owns both).
    ctx->saved_data["net"] = reinterpret_cast<int64_t>(net);
    return out;
  }

  static tensor_list backward(AutogradContext* ctx, tensor_list grads) {
    RECORD_FUNCTION("pd::drape_code_grad_backward", std::vector<c10::IValue>());
    auto* net = reinterpret_cast<DrapeNetImpl*>(ctx->saved_data["net"].toInt());
    std::vector<torch::Tensor> saved = ctx->get_saved_variables();
    const std::vector<int64_t> counts = ctx->saved_data["counts"].toIntVector();
    torch::Tensor ab = saved[0];
    torch::Tensor go = grads[0].to(torch::kFloat32).contiguous();
    const int64_t B = go.size(0), N = go.size(1);
    const auto W = DrapeNetImpl::CodeGrad::weights(*net);
    std::vector<Stack> stacks(B);
    size_t at = 1;
    for (int64_t b = 0; b < B; ++b) {
      stacks[b].t.assign(saved.begin() + at, saved.begin() + at + counts[b]);
      at += counts[b];
    }
    torch::Tensor gab = torch::zeros_like(ab);
    auto one = [&](int64_t b) {
      DrapeNetImpl::CodeGrad::backward(*net, W, ab[b].data_ptr<float>(), go[b].data_ptr<float>(), N,
                                       gab[b].data_ptr<float>(), stacks[b]);
      if (!stacks[b].t.empty()) throw_error("drape code gradient", "saved state left over after the backward");
    };
    if (B == 1) {
      one(0);
    } else {
      at::parallel_for(0, B, 1, [&](int64_t b0, int64_t b1) {
        for (int64_t b = b0; b < b1; ++b) one(b);
      });
    }
    return {gab, torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

torch::Tensor DrapeNetImpl::forward_code_grad(const torch::Tensor& p, const torch::Tensor& ab) {
  return CodeGradFn::apply(ab, p, this);
}

bool DrapeNetImpl::weights_frozen() const {
  for (const auto& q : parameters())
    if (q.requires_grad()) return false;
  return true;
}

}  // namespace pd
