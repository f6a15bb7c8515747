// Differentiable point rasteriser (see point_raster.h).
//
// Opacity of a point at a pixel whose centre lies at squared distance d^2 (px^2) from the
// point's screen position: a = opacity * (1 - d^2 / r^2) (a parabolic falloff: `opacity` at
// the centre, 0 at the rim r = radius_px; pixels beyond r are not drawn at all).
//
// Forward: the fragments of every point (raster_point discs) are inserted, serially, into a
// per-pixel list of the K nearest by camera depth; the lists are then composited front to
// back in parallel over pixels (at::parallel_for). The list is kept for backward: per pixel
// the K (point id, weight T_k a_k); grad_descriptors[id] += weight * grad_features[pixel].
#include "core/appearance/point_raster.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include "core/util/error.h"

namespace pd {

namespace {

constexpr double kNearDepth = 1e-3;  // metres: points / body vertices nearer the camera are skipped

// Per-pixel composited fragment lists of one rasterisation (the forward's saved state).
// Held in tensors so that the autograd context can save them.
struct FragmentLists {
  int width = 0, height = 0, K = 0;
  torch::Tensor count_t, ids_t, weights_t;  // (H*W) int32, (H*W*K) int32, (H*W*K) float32
  int32_t* count = nullptr;   // fragments kept per pixel (<= K)
  int32_t* ids = nullptr;     // point ids, nearest first
  float* weights = nullptr;   // opacities a_k, then (after compositing) weights T_k a_k
  void allocate(int w, int h, int k) {
    width = w, height = h, K = k;
    const int64_t P = int64_t(w) * h;
    count_t = torch::zeros({P}, torch::kInt32);
    ids_t = torch::empty({P * k}, torch::kInt32);
    weights_t = torch::empty({P * k}, torch::kFloat32);
    bind();
  }
  void bind() {
    count = count_t.data_ptr<int32_t>();
    ids = ids_t.data_ptr<int32_t>();
    weights = weights_t.data_ptr<float>();
  }
};

// Builds the K-nearest fragment lists; weights[] holds the opacities a_k on return.
void collect_fragments(const Camera& camera, const std::vector<float>& points, const DepthBuffer* body_depth,
                       const PointRasterSettings& s, FragmentLists& L) {
  const int W = camera.width, H = camera.height, K = L.K;
  const size_t P = size_t(W) * H;
  std::unique_ptr<float[]> depth(new float[P * K]);  // camera z of the kept fragments
  const ScreenPoints screen = project_points(camera, points);
  const double r = s.radius_px, inv_r2 = 1.0 / (r * r);
  for (size_t i = 0; i < screen.size(); ++i) {
    const double z = screen.z[i];
    if (!(z > kNearDepth)) continue;
    const double u = screen.u[i], v = screen.v[i];
    const float zf = float(z);
    raster_point(u, v, r, W, H, [&](int x, int y, size_t pixel) {
      if (body_depth && zf > body_depth->depth[pixel] + float(s.occlusion_eps)) return;
      const double ex = x - u, ey = y - v;
      const float a = float(s.opacity * (1.0 - (ex * ex + ey * ey) * inv_r2));
      if (!(a > 0.f)) return;
      int n = L.count[pixel];
      float* d = &depth[pixel * K];
      int32_t* id = &L.ids[pixel * K];
      float* al = &L.weights[pixel * K];
      if (n == K) {
        if (!(zf < d[K - 1])) return;
        n = K - 1;  // the farthest is replaced
      } else {
        L.count[pixel] = n + 1;
      }
      int k = n;  // insertion, nearest first
      while (k > 0 && d[k - 1] > zf) {
        d[k] = d[k - 1];
        id[k] = id[k - 1];
        al[k] = al[k - 1];
        --k;
      }
      d[k] = zf;
      id[k] = int32_t(i);
      al[k] = a;
    });
  }
}

// Front-to-back compositing: turns the opacities into weights T_k a_k in place, writes the
// features (H*W, p) and coverage (H*W).
void composite(FragmentLists& L, const float* desc, int64_t p, float* features, float* coverage) {
  const int K = L.K;
  const int64_t P = int64_t(L.width) * L.height;
  at::parallel_for(0, P, 2048, [&](int64_t begin, int64_t end) {
    for (int64_t px = begin; px < end; ++px) {
      const int n = L.count[px];
      float* out = features + px * p;
      if (n == 0) {
        coverage[px] = 0.f;
        continue;
      }
      float T = 1.f;
      float* w = &L.weights[px * K];
      const int32_t* id = &L.ids[px * K];
      for (int k = 0; k < n; ++k) {
        const float a = w[k];
        const float wk = T * a;
        w[k] = wk;
        const float* f = desc + int64_t(id[k]) * p;
        for (int64_t c = 0; c < p; ++c) out[c] += wk * f[c];
        T *= 1.f - a;
      }
      coverage[px] = 1.f - T;
    }
  });
}

struct PointRasterFunction : torch::autograd::Function<PointRasterFunction> {
  // Returns {features (H,W,p), coverage (H,W,1)}; coverage is not differentiable.
  static torch::autograd::variable_list forward(torch::autograd::AutogradContext* ctx, torch::Tensor descriptors,
                                                const Camera& camera, const std::vector<float>& points,
                                                const DepthBuffer* body_depth, const PointRasterSettings& settings) {
    FragmentLists L;
    L.allocate(camera.width, camera.height, settings.max_per_pixel);
    collect_fragments(camera, points, body_depth, settings, L);
    const torch::Tensor desc = descriptors.contiguous();
    const int64_t p = desc.size(1);
    torch::Tensor features = torch::zeros({camera.height, camera.width, p}, torch::kFloat32);
    torch::Tensor coverage = torch::empty({camera.height, camera.width, 1}, torch::kFloat32);
    composite(L, desc.data_ptr<float>(), p, features.data_ptr<float>(), coverage.data_ptr<float>());
    ctx->saved_data["num_points"] = desc.size(0);
    ctx->saved_data["size"] = std::vector<int64_t>{L.width, L.height, L.K};
    ctx->saved_data["count"] = L.count_t;
    ctx->saved_data["ids"] = L.ids_t;
    ctx->saved_data["weights"] = L.weights_t;
    ctx->mark_non_differentiable({coverage});
    return {features, coverage};
  }

  static torch::autograd::variable_list backward(torch::autograd::AutogradContext* ctx,
                                                 torch::autograd::variable_list grads) {
    const int64_t N = ctx->saved_data["num_points"].toInt();
    FragmentLists L;
    const std::vector<int64_t> size = ctx->saved_data["size"].toIntVector();
    L.width = int(size[0]), L.height = int(size[1]), L.K = int(size[2]);
    L.count_t = ctx->saved_data["count"].toTensor();
    L.ids_t = ctx->saved_data["ids"].toTensor();
    L.weights_t = ctx->saved_data["weights"].toTensor();
    L.bind();
    const torch::Tensor g = grads[0].contiguous();
    const int64_t p = g.size(2);
    torch::Tensor grad_desc = torch::zeros({N, p}, torch::kFloat32);
    float* gd = grad_desc.data_ptr<float>();
    const float* gf = g.data_ptr<float>();
    const int K = L.K;
    const int64_t P = int64_t(L.width) * L.height;
    // Scatter-add, parallel over channel ranges (each thread owns its channels: no races).
    at::parallel_for(0, p, 1, [&](int64_t c0, int64_t c1) {
      for (int64_t px = 0; px < P; ++px) {
        const int n = L.count[px];
        if (n == 0) continue;
        const float* gp = gf + px * p;
        for (int k = 0; k < n; ++k) {
          const float w = L.weights[px * K + k];
          float* dst = gd + int64_t(L.ids[px * K + k]) * p;
          for (int64_t c = c0; c < c1; ++c) dst[c] += w * gp[c];
        }
      }
    });
    return {grad_desc, torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

PointRaster rasterize_points(const Camera& camera, const std::vector<float>& points, const torch::Tensor& descriptors,
                             const DepthBuffer* body_depth, const PointRasterSettings& settings) {
  const std::string where = "rasterize_points";
  if (camera.width < 1 || camera.height < 1) throw_error(where + ": camera", "a positive image size");
  if (points.size() % 3 != 0) throw_error(where + ": points", "N*3 floats");
  const int64_t N = int64_t(points.size() / 3);
  if (!descriptors.defined() || descriptors.dim() != 2 || descriptors.size(0) != N)
    throw_error(where + ": descriptors", "(N,p) with N = " + std::to_string(N) + " points");
  if (descriptors.scalar_type() != torch::kFloat32) throw_error(where + ": descriptors", "float32");
  if (body_depth && (body_depth->width != camera.width || body_depth->height != camera.height ||
                     body_depth->depth.size() != size_t(camera.width) * camera.height))
    throw_error(where + ": body depth", "a buffer of the camera's size " + std::to_string(camera.width) + "x" +
                                            std::to_string(camera.height));
  if (settings.max_per_pixel < 1) throw_error(where + ": max_per_pixel", ">= 1");
  if (!(settings.radius_px > 0)) throw_error(where + ": radius_px", "> 0");
  if (!(settings.opacity > 0 && settings.opacity < 1)) throw_error(where + ": opacity", "in (0,1)");
  torch::autograd::variable_list out =
      PointRasterFunction::apply(descriptors.cpu(), camera, points, body_depth, settings);
  return {out[0], out[1]};
}

BodyRaster raster_body(const Camera& camera, const std::vector<float>& vertices, const std::vector<unsigned>& faces) {
  if (vertices.size() % 3 != 0) throw_error("raster_body: vertices", "V*3 floats");
  BodyRaster b;
  b.width = camera.width;
  b.height = camera.height;
  const size_t P = size_t(b.width) * b.height;
  b.depth = DepthBuffer(b.width, b.height);
  b.ids.assign(P * 3, 0);
  b.weights.assign(P * 3, 0.f);
  b.covered.assign(P, 0);
  const ScreenPoints screen = project_points(camera, vertices);
  raster_mesh(screen, faces, b.width, b.height, kNearDepth, "raster_body: faces", [&](const MeshFragment& m) {
    if (!b.depth.test_and_set(m.pixel, m.depth)) return;
    const std::array<double, 3> w = m.triangle->attribute_weights(m.w);
    for (int k = 0; k < 3; ++k) {
      b.ids[m.pixel * 3 + k] = m.ids[k];
      b.weights[m.pixel * 3 + k] = float(w[k]);
    }
    b.covered[m.pixel] = 1;
  });
  return b;
}

PointRaster body_descriptor_image(const BodyRaster& body, const torch::Tensor& vertex_descriptors) {
  const std::string where = "body_descriptor_image";
  const int64_t P = int64_t(body.width) * body.height;
  if (body.ids.size() != size_t(P) * 3 || body.weights.size() != size_t(P) * 3 || body.covered.size() != size_t(P))
    throw_error(where + ": body raster", "ids/weights H*W*3 and covered H*W");
  if (!vertex_descriptors.defined() || vertex_descriptors.dim() != 2)
    throw_error(where + ": vertex descriptors", "(V,p)");
  const int64_t V = vertex_descriptors.size(0), p = vertex_descriptors.size(1);
  // The covered pixels' indices, vertex ids (M*3) and weights (M,3,1).
  int64_t M = 0;
  for (int64_t px = 0; px < P; ++px) M += body.covered[px] ? 1 : 0;
  torch::Tensor pix = torch::empty({M}, torch::kInt64), idx = torch::empty({M * 3}, torch::kInt64);
  torch::Tensor w = torch::empty({M, 3, 1}, torch::kFloat32);
  int64_t* pp = pix.data_ptr<int64_t>();
  int64_t* ip = idx.data_ptr<int64_t>();
  float* wp = w.data_ptr<float>();
  for (int64_t px = 0, m = 0; px < P; ++px) {
    if (!body.covered[px]) continue;
    pp[m] = px;
    for (int k = 0; k < 3; ++k) {
      const int64_t id = body.ids[size_t(px) * 3 + k];
      if (id < 0 || id >= V)
        throw_error(where + ": vertex descriptors", "a row for every body vertex (vertex id " + std::to_string(id) +
                                                        ", " + std::to_string(V) + " rows)");
      ip[3 * m + k] = id;
      wp[3 * m + k] = body.weights[size_t(px) * 3 + k];
    }
    ++m;
  }
  torch::Tensor covered = torch::zeros({P}, torch::kFloat32);
  torch::Tensor features = torch::zeros({P, p}, vertex_descriptors.options());
  if (M > 0) {
    const torch::Tensor gathered = vertex_descriptors.index_select(0, idx).view({M, 3, p});
    features.index_put_({pix}, (gathered * w.to(vertex_descriptors.scalar_type())).sum(1));
    covered.index_fill_(0, pix, 1.f);
  }
  return {features.view({body.height, body.width, p}), covered.view({body.height, body.width, 1})};
}

torch::Tensor renderer_input(const PointRaster& points, const PointRaster& body) {
  const std::string where = "renderer_input";
  if (!body.features.defined() || body.features.dim() != 3 || !body.coverage.defined())
    throw_error(where + ": body layer", "features (H,W,p) and coverage (H,W,1)");
  const int64_t H = body.features.size(0), W = body.features.size(1);
  if (!points.features.defined()) {
    torch::Tensor zero = torch::zeros({H, W, 1}, body.features.options());
    return torch::cat({body.features, zero, body.coverage}, 2);
  }
  if (points.features.sizes() != body.features.sizes() || !points.coverage.defined() ||
      points.coverage.sizes() != body.coverage.sizes())
    throw_error(where + ": point layer", "the body layer's size and descriptor count");
  torch::Tensor f = torch::addcmul(points.features, body.features, 1 - points.coverage);
  return torch::cat({f, points.coverage, body.coverage}, 2);
}

}  // namespace pd
