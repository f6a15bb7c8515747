// Visibility and outfit-code fitting on a synthetic scene: an analytic "skirt"
// draping function of the code stands in for the network (frozen, differentiable),
// a cylinder stands in for the body.
#include <gtest/gtest.h>
#include <ATen/Parallel.h>
#include <torch/torch.h>

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include "core/fit/outfit_fit.h"
#include "core/fit/visibility.h"
#include "core/util/error.h"

using namespace pd;

namespace {

// Cylinder around the Y axis, radius r, y in [y0, y1], closed caps omitted.
void cylinder(double r, double y0, double y1, int seg, int rings, std::vector<float>& v, std::vector<unsigned>& f) {
  for (int j = 0; j <= rings; ++j)
    for (int i = 0; i < seg; ++i) {
      double a = 2 * M_PI * i / seg, y = y0 + (y1 - y0) * j / rings;
      v.insert(v.end(), {float(r * std::cos(a)), float(y), float(r * std::sin(a))});
    }
  for (int j = 0; j < rings; ++j)
    for (int i = 0; i < seg; ++i) {
      unsigned a = j * seg + i, b = j * seg + (i + 1) % seg, c = a + seg, d = b + seg;
      f.insert(f.end(), {a, b, d, a, d, c});
    }
}

// A skirt from the waist: length, top radius, flare and sideways shift come from the
// (ball-projected) code; the remaining code dimensions are unused.
torch::Tensor skirt(const torch::Tensor& codes_in, int rings = 48, int seg = 96) {
  auto codes = codes_in / codes_in.norm(2, 1, true).clamp_min(1.0);
  auto L = 0.45 + 0.15 * torch::tanh(2 * codes.select(1, 0));
  auto r0 = 0.17 + 0.04 * torch::tanh(2 * codes.select(1, 1));
  auto fl = 0.15 + 0.12 * torch::tanh(2 * codes.select(1, 2));
  auto sh = 0.06 * torch::tanh(2 * codes.select(1, 3));
  auto s = torch::linspace(0, 1, rings).view({1, rings, 1});
  auto th = torch::linspace(0, 2 * M_PI * (seg - 1) / seg, seg).view({1, 1, seg});
  auto r = r0.view({-1, 1, 1}) + fl.view({-1, 1, 1}) * s;
  auto x = r * torch::cos(th) + sh.view({-1, 1, 1});
  auto y = -L.view({-1, 1, 1}) * s + 0 * th;
  auto z = r * torch::sin(th);
  return torch::stack({x, y, z}, -1).reshape({codes.size(0), -1, 3});
}

Camera test_camera(int size) {
  Camera c = Camera::front_view(size, size, 600.0, 6.0);
  c.t[1] = -0.25;  // look slightly below the waist
  return c;
}

// The stand-in body (a cylinder from the knees to the chest) as a depth map through `cam`.
DepthMap body_depth(const Camera& cam) {
  std::vector<float> v;
  std::vector<unsigned> f;
  cylinder(0.14, -0.9, 0.3, 48, 12, v, f);
  return rasterize_depth(v, f, cam);
}

// The code the synthetic renders are made with (8,).
torch::Tensor known_code() { return torch::tensor({0.5f, -0.3f, 0.6f, 0.25f, 0.1f, 0.0f, -0.1f, 0.0f}); }

std::vector<float> flat(const torch::Tensor& t) {
  auto c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

TEST(Visibility, PointsBehindTheBodyAreDropped) {
  std::vector<float> v;
  std::vector<unsigned> f;
  cylinder(0.15, -0.6, 0.3, 48, 8, v, f);
  Camera cam = test_camera(128);
  DepthMap dm = rasterize_depth(v, f, cam);
  ASSERT_GT(dm.covered(), 500u);
  // Depth at the image of the cylinder axis = camera depth of the front surface.
  auto c = cam.project({0, -0.2, 0});
  float d = dm.at(int(std::lround(c[0])), int(std::lround(c[1])));
  EXPECT_NEAR(d, 6.0 - 0.15, 0.01);  // front surface faces the camera (world +Z)
  std::vector<float> pts = {
      0.0f, -0.2f, 0.20f,   // in front of the body
      0.0f, -0.2f, -0.20f,  // behind it
      0.0f, -0.2f, 0.1505f, // on the surface (within tolerance)
      1.5f, -0.2f, -0.5f,   // beside it (no body at that pixel)
      0.0f, -0.2f, 7.0f,    // behind the camera
  };
  auto vis = visible_points(pts, dm, cam, 2.5e-3);
  EXPECT_EQ(vis, (std::vector<uint8_t>{1, 0, 1, 1, 0}));
}

TEST(OutfitFit, SlerpAverageAndChamferBasics) {
  auto codes = torch::tensor({1.0f, 0.0f, 0.0f, 2.0f}).view({2, 2});
  auto avg = average_codes_slerp(codes);
  EXPECT_NEAR(avg[0].item<float>(), 1.5f * std::cos(M_PI / 4), 1e-5);
  EXPECT_NEAR(avg[1].item<float>(), 1.5f * std::sin(M_PI / 4), 1e-5);
  Mask m;
  m.width = m.height = 20;
  m.data.assign(400, 0);
  m.at(10, 10) = 1;
  MaskChamfer ch(m);
  auto uv = torch::tensor({10.0f, 10.0f, 12.0f, 10.0f}).view({2, 2}).set_requires_grad(true);
  auto l = ch(uv, {1, 1});
  // Point->mask: (0 + 2^2)/2 scaled by (20/10)^2; mask->point: 0.
  EXPECT_NEAR(l.item<float>(), 0.5 * 4 / 4.0, 1e-5);
  l.backward();
  EXPECT_GT(uv.grad()[1][0].item<float>(), 0);  // pulls the far point back towards x = 10
  // Invisible points do not count.
  EXPECT_NEAR(ch(uv, {1, 0}).item<float>(), 0.0, 1e-6);
}

TEST(OutfitFit, OutsideWeightScalesOnlyThePointToMaskDirection) {
  Mask m;
  m.width = m.height = 20;
  m.data.assign(400, 0);
  for (int x = 8; x <= 12; ++x) m.at(x, 10) = 1;
  const MaskChamfer plain(m), heavy(m, 3.0);
  // Points on the mask but not covering it: only the mask -> point direction, the same for both.
  auto inside = torch::tensor({8.0f, 10.0f, 9.0f, 10.0f}).view({2, 2});
  EXPECT_GT(plain(inside, {1, 1}).item<double>(), 0.0);
  EXPECT_NEAR(heavy(inside, {1, 1}).item<double>(), plain(inside, {1, 1}).item<double>(), 1e-6);
  // A point outside: its share is three times as large.
  auto out = torch::tensor({8.0f, 10.0f, 9.0f, 10.0f, 10.0f, 10.0f, 11.0f, 10.0f, 12.0f, 10.0f, 10.0f, 14.0f}).view({6, 2});
  const std::vector<uint8_t> all(6, 1);
  const double p_out = plain(out, all).item<double>(), h_out = heavy(out, all).item<double>();
  const double point_to_mask = (16.0 / 6.0) / 4.0;  // (4 px)^2 over 6 points, scaled by (20/10)^2
  EXPECT_NEAR(h_out - p_out, 2.0 * point_to_mask, 1e-5);
  EXPECT_THROW(MaskChamfer(m, 0.0), Error);
  EXPECT_THROW(MaskChamfer(m, std::nan("")), Error);
}

// The mask is the splat of the true code's visible points, so IoU 1 is reachable;
// 120 iterations reach ~0.9 and recover the shape to about a centimetre.
TEST(OutfitFit, RecoversAKnownCodeOnASyntheticRender) {
  const int S = 256;
  Camera cam = test_camera(S);
  DepthMap dm = body_depth(cam);
  auto truth_code = known_code().view({1, 8});
  auto truth_pts = flat(skirt(truth_code)[0]);
  auto vis = visible_points(truth_pts, dm, cam, 2.5e-3);
  int nvis = 0;
  for (auto x : vis) nvis += x;
  EXPECT_GT(nvis, 500);
  EXPECT_LT(nvis, int(vis.size()) - 300);  // the back of the skirt is hidden
  Mask mask = splat_points_mask(truth_pts, vis, cam, 1.5 * S / 256.0 + 0.5);
  ASSERT_GT(mask.count(), 300u);

  OutfitFitOptions opt;
  opt.coarse_iterations = 60;
  opt.refine_iterations = 60;
  opt.splat_radius_px = 1.5 + 0.5 * 256.0 / S;
  opt.seed = 3;
  Snapshot<OutfitFitState> snap;
  auto res = fit_outfit_code([](const torch::Tensor& z) { return skirt(z); }, 8, cam, mask, dm, opt, nullptr, &snap);
  EXPECT_EQ(res.iterations, 120);
  EXPECT_EQ(res.code.size(), 8u);
  // The preview follows the fit: the best start group publishes each new state. The two groups
  // run unsynchronised, so when the best switches to the group that is ahead, the iterations it
  // gained are not shown one by one: fewer publications than iterations, but far more than the
  // handful a preview shown only between phases would get.
  EXPECT_GE(snap.generation(), 60u);
  EXPECT_LT(res.loss, res.loss_curve.front());
  std::printf("outfit fit: IoU %.3f, loss %.4f -> %.4f, %.2f s\n", res.mask_iou, res.loss_curve.front(), res.loss,
              res.seconds);
  EXPECT_GE(res.mask_iou, 0.85) << "loss " << res.loss;
  // The code dimensions that shape the skirt are recovered.
  auto got = skirt(torch::tensor(res.code).view({1, 8}))[0];
  auto want = skirt(truth_code)[0];
  const float err = (got - want).norm(2, 1).mean().item<float>();
  std::printf("mean point error %.4f m\n", err);
  EXPECT_LT(err, 0.03);
}

// Start selection: out of a pool of candidate codes the lowest-loss ones start the fit. With no
// iterations the result is the first start, which must be the candidate that made the mask.
TEST(OutfitFit, StartPoolBeginsFromTheCandidatesOfLowestLoss) {
  const int S = 128;
  Camera cam = test_camera(S);
  DepthMap dm = body_depth(cam);
  auto truth = known_code();
  auto truth_pts = flat(skirt(truth.view({1, 8}))[0]);
  Mask mask = splat_points_mask(truth_pts, visible_points(truth_pts, dm, cam, 2.5e-3), cam, 2.0);
  torch::manual_seed(5);
  auto cand = torch::randn({12, 8}) * 0.6;
  cand[7] = truth;
  OutfitFitOptions opt;
  opt.coarse_iterations = 0;
  opt.refine_iterations = 0;
  opt.starts = 3;
  opt.start_pool = 12;
  opt.start_candidates = cand;
  auto drape = [](const torch::Tensor& z) { return skirt(z); };
  auto res = fit_outfit_code(drape, 8, cam, mask, dm, opt, nullptr, nullptr);
  ASSERT_EQ(res.code.size(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_NEAR(res.code[i], truth[i].item<float>(), 1e-6) << i;
  // Without the option the first start is a random code, not the truth.
  opt.start_pool = 0;
  auto plain = fit_outfit_code(drape, 8, cam, mask, dm, opt, nullptr, nullptr);
  EXPECT_GT(std::abs(plain.code[0] - 0.5f) + std::abs(plain.code[2] - 0.6f), 0.05f);
  // Candidates of the wrong code size are an error that says so.
  opt.start_pool = 12;
  opt.start_candidates = torch::zeros({12, 5});
  try {
    fit_outfit_code(drape, 8, cam, mask, dm, opt, nullptr, nullptr);
    FAIL() << "expected an error";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("(K,8)"), std::string::npos) << e.what();
  }
}

// The two groups of starts run side by side without waiting for each other at every
// iteration: when one group's thread is held up (here it is held at its first drape until the
// other group has done all its iterations, as a UI frame or another process could hold it), the
// other finishes its iterations first, and the result still merges both. Groups run in lockstep
// would stall the first group at its second iteration: the held group is let go after 120 s
// (counted as a failure), so a regression fails rather than hangs. Nothing here depends on speed.
TEST(OutfitFit, AStartGroupThatIsHeldUpDoesNotHoldBackTheOther) {
  const int threads = at::get_num_threads();
  if (threads < 2) at::set_num_threads(2);
  const int S = 128;
  Camera cam = test_camera(S);
  DepthMap dm = body_depth(cam);
  auto truth_pts = flat(skirt(known_code().view({1, 8}))[0]);
  Mask mask = splat_points_mask(truth_pts, visible_points(truth_pts, dm, cam, 2.5e-3), cam, 2.0);
  OutfitFitOptions opt;
  opt.starts = 4;
  opt.start_pool = 0;
  opt.coarse_iterations = 40;
  opt.refine_iterations = 0;
  std::mutex mu;
  std::condition_variable fast_done;
  std::thread::id fast_thread;
  bool have_fast = false, held_timed_out = false;
  int fast_calls = 0, slow_calls = 0, slow_when_fast_done = -1;
  auto drape = [&](const torch::Tensor& z) {
    if (z.size(0) == 2) {  // a group's iteration (the final drape has one code)
      std::unique_lock<std::mutex> lock(mu);
      if (!have_fast) fast_thread = std::this_thread::get_id(), have_fast = true;
      if (std::this_thread::get_id() == fast_thread) {
        if (++fast_calls == opt.coarse_iterations) {
          slow_when_fast_done = slow_calls;
          fast_done.notify_all();
        }
      } else {
        if (slow_calls == 0 &&
            !fast_done.wait_for(lock, std::chrono::seconds(120), [&] { return fast_calls >= opt.coarse_iterations; }))
          held_timed_out = true;
        ++slow_calls;
      }
    }
    return skirt(z);
  };
  Snapshot<OutfitFitState> snap;
  auto res = fit_outfit_code(drape, 8, cam, mask, dm, opt, nullptr, &snap);
  if (threads < 2) at::set_num_threads(threads);
  EXPECT_FALSE(held_timed_out) << "the groups ran in lockstep: the free group waited for the held one";
  EXPECT_EQ(fast_calls, 40);
  EXPECT_EQ(slow_calls, 40);
  EXPECT_EQ(slow_when_fast_done, 0) << "the groups ran in lockstep";
  EXPECT_EQ(res.loss_curve.size(), 40u);
  EXPECT_EQ(res.iterations, 40);
  EXPECT_GE(snap.generation(), 40u);  // the preview changed at least once per iteration of a group
  EXPECT_LE(res.loss, res.loss_curve.front());
}

// The joint fit over views: a front and a side camera of the same skirt; one code for both.
TEST(OutfitFit, OneCodeFitsSeveralViewsJointly) {
  const int S = 160;
  auto truth_code = known_code().view({1, 8});
  auto truth_pts = flat(skirt(truth_code)[0]);
  std::vector<OutfitView> views;
  for (double yaw : {0.0, 90.0}) {
    OutfitView v;
    v.camera = Camera::orbit_view(S, S, {0.0, -0.3, 0.0}, 1.0, yaw, 0.0, 0.85, 600.0);
    v.depth = body_depth(v.camera);
    v.mask = splat_points_mask(truth_pts, visible_points(truth_pts, v.depth, v.camera, 2.5e-3), v.camera, 1.5 + 0.5 * 256.0 / S);
    ASSERT_GT(v.mask.count(), 200u);
    v.drape = [](const torch::Tensor& z) { return skirt(z); };
    views.push_back(std::move(v));
  }
  OutfitFitOptions opt;
  opt.coarse_iterations = 40;
  opt.refine_iterations = 20;
  opt.splat_radius_px = 1.5 + 0.5 * 256.0 / S;
  opt.seed = 5;
  auto res = fit_outfit_code_views(views, 8, opt, 2, 40);
  EXPECT_EQ(res.iterations, 2 * 60 + 40);
  ASSERT_EQ(res.loss_curve.size(), 40u);
  EXPECT_LE(res.loss, res.loss_curve.front() + 1e-9);
  EXPECT_GE(res.mask_iou, 0.8);
  auto got = skirt(torch::tensor(res.code).view({1, 8}))[0];
  const float err = (got - skirt(truth_code)[0]).norm(2, 1).mean().item<float>();
  std::printf("joint fit: mean IoU %.3f, mean point error %.4f m\n", res.mask_iou, err);
  EXPECT_LT(err, 0.03);
  // Views whose mask and camera disagree in size are an error.
  views[1].mask.width += 1;
  EXPECT_THROW(fit_outfit_code_views(views, 8, opt, 1, 1), pd::Error);
}
