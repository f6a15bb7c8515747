// The GL-free parts of the live neural render and the Render step: the adaptive render size,
// the scaled camera a request renders through, the two-stage render worker, and the worker <->
// UI frame hand-over (answered, failed, cancelled).
#include <gtest/gtest.h>

#include <thread>

#include "core/body/body.h"
#include "core/util/error.h"
#include "tests/temp_dir.h"
#include "ui/neural_view.h"
#include "ui/render_run.h"

using namespace pd::ui;

TEST(NeuralResolution, FollowsTheMeasuredCostWithinItsBoundsInStepsOf16) {
  NeuralResolution r;
  r.budget_ms = 50;
  r.side = 256;
  // Renders four times over budget: the side shrinks (cost ~ pixels -> side / 2 ideal), halfway each time.
  r.observe(256, 200);
  EXPECT_LT(r.side, 256);
  EXPECT_EQ(r.side % 16, 0);
  for (int i = 0; i < 20; ++i) r.observe(r.side, 200.0 * (double(r.side) / 256) * (double(r.side) / 256));
  EXPECT_NEAR(r.side, 128, 16);  // where the cost meets the budget
  // Cheap renders: it grows, up to max_side.
  for (int i = 0; i < 40; ++i) r.observe(r.side, 1.0);
  EXPECT_EQ(r.side, r.max_side);
  for (int i = 0; i < 40; ++i) r.observe(r.side, 1e5);
  EXPECT_EQ(r.side, r.min_side);
  const int before = r.side;
  r.observe(0, 10);     // nothing measured
  r.observe(256, 0.0);  // no time: ignored
  EXPECT_EQ(r.side, before);
}

TEST(NeuralCamera, ScalesTheViewToTheLongSideAndProjectsThePointsToTheSamePlace) {
  pd::Camera view = pd::Camera::front_view(800, 500, 1500.0, 4.0);
  const pd::Camera c = neural_camera(view, 256);
  EXPECT_EQ(c.width, 256);
  EXPECT_EQ(c.height, 160);
  for (const std::array<double, 3>& X : {std::array<double, 3>{0.1, 0.2, 0.0}, std::array<double, 3>{-0.3, -0.5, 0.2}}) {
    const auto a = view.project(X), b = c.project(X);
    // Same place relative to the image (pixel edges scale, centres at integers).
    EXPECT_NEAR((a[0] + 0.5) / view.width, (b[0] + 0.5) / c.width, 1e-9);
    EXPECT_NEAR((a[1] + 0.5) / view.height, (b[1] + 0.5) / c.height, 1e-9);
  }
  const pd::Camera tall = neural_camera(pd::Camera::front_view(300, 600), 128);
  EXPECT_EQ(tall.width, 64);
  EXPECT_EQ(tall.height, 128);
}

TEST(NeuralWorker, EveryRequestIsRenderedOrReplacedAndTheLatestIsAlwaysRendered) {
  TempDir tmp("pd_neural_worker");
  const std::string path = tmp.dir.string() + "/look.pt";
  pd::write_prior_appearance(path, 3);
  NeuralWorker w;
  w.load(path, "");
  for (int i = 0; i < 60000 && w.busy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  unsigned long gen = 0;
  NeuralLookInfo info;
  ASSERT_TRUE(w.info().take_if_newer(gen, info));
  ASSERT_EQ(info.status, NeuralLookInfo::Status::Ready) << info.error;
  EXPECT_TRUE(w.accepts());
  const pd::Camera cam = pd::Camera::front_view(80, 64, 150.0, 4.0);
  // Faster than the work: each request a new pose, so each drapes again.
  unsigned long last = 0;
  const int requests = 6;
  for (int k = 0; k < requests; ++k) {
    pd::BodyParams p = pd::pose_preset("a-pose");
    p.pose[16 * 3 + 2] += 0.1f * float(k);
    last = w.request(p, cam, /*cloth_alpha=*/true, false);
    if (k == 0) EXPECT_FALSE(w.accepts());  // the drape stage is busy
  }
  for (int i = 0; i < 120000 && w.busy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_FALSE(w.busy());
  EXPECT_TRUE(w.accepts());
  EXPECT_EQ(last, unsigned(requests));
  EXPECT_EQ(w.completed() + w.superseded(), unsigned(requests));
  EXPECT_GE(w.completed(), 1u);  // the latest at least (the first may be replaced before it starts)
  unsigned long rgen = 0;
  NeuralResult r;
  ASSERT_TRUE(w.results().take_if_newer(rgen, r));
  EXPECT_EQ(r.request_id, last);
  EXPECT_TRUE(r.error.empty()) << r.error;
  EXPECT_EQ(r.rgba.width, 80);
  EXPECT_EQ(r.rgba.height, 64);
  EXPECT_EQ(r.rgba.channels, 4);
  EXPECT_GT(r.drape_ms, 0.0);
  EXPECT_GT(r.render_ms, 0.0);
  EXPECT_GE(r.ms, r.render_ms);
  // The same pose through another camera: no re-drape.
  w.request(pd::pose_preset("a-pose"), cam, true, true);
  w.request(pd::pose_preset("a-pose"), cam.resized(40, 32), true, true);
  for (int i = 0; i < 60000 && w.busy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_TRUE(w.results().take_if_newer(rgen, r));
  EXPECT_EQ(r.rgba.width, 40);
  EXPECT_TRUE(r.full);
  // No look: the request's answer is the error, through the same hand-over.
  NeuralWorker none;
  const unsigned long id = none.request(pd::pose_preset("a-pose"), cam, true, false);
  for (int i = 0; i < 60000 && none.busy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  unsigned long ngen = 0;
  ASSERT_TRUE(none.results().take_if_newer(ngen, r));
  EXPECT_EQ(r.request_id, id);
  EXPECT_NE(r.error.find("no appearance"), std::string::npos) << r.error;
  EXPECT_TRUE(r.rgba.empty());
  EXPECT_EQ(none.completed(), 1u);
}

TEST(FrameExchange, TheWorkerGetsThePictureTheUiThreadDraws) {
  FrameExchange ex;
  pd::Job job;
  std::vector<int> sizes;
  job.start("frames", [&](pd::JobContext& ctx) {
    for (int i = 0; i < 3; ++i) {
      RenderFrameRequest req;
      req.index = i;
      req.camera = pd::Camera::front_view(16 + 2 * i, 16);
      sizes.push_back(ex.draw(req, ctx).width);
    }
  });
  int served = 0;
  for (int spins = 0; spins < 2000 && job.running(); ++spins) {
    RenderFrameRequest req;
    if (ex.take(req)) {
      EXPECT_FALSE(ex.waiting());  // taken: not offered twice
      ex.answer(pd::ImageU8{req.camera.width, req.camera.height, 3,
                            std::vector<uint8_t>(size_t(req.camera.width) * req.camera.height * 3)});
      ++served;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  job.wait();
  EXPECT_EQ(job.state(), pd::Job::State::Done) << job.error();
  EXPECT_EQ(served, 3);
  EXPECT_EQ(sizes, (std::vector<int>{16, 18, 20}));
}

TEST(FrameExchange, AFailedFrameIsTheJobsErrorAndACancelEndsAWaitingWorker) {
  {
    FrameExchange ex;
    pd::Job job;
    job.start("frames", [&](pd::JobContext& ctx) { ex.draw(RenderFrameRequest{}, ctx); });
    RenderFrameRequest req;
    while (!ex.take(req)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    ex.fail("framebuffer incomplete");
    job.wait();
    EXPECT_EQ(job.state(), pd::Job::State::Failed);
    EXPECT_NE(job.error().find("framebuffer incomplete"), std::string::npos) << job.error();
  }
  {
    FrameExchange ex;
    pd::Job job;
    job.start("frames", [&](pd::JobContext& ctx) { ex.draw(RenderFrameRequest{}, ctx); });
    while (!ex.waiting()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    job.cancel();  // nobody draws: the worker must not wait forever
    job.wait();
    EXPECT_EQ(job.state(), pd::Job::State::Cancelled);
    RenderFrameRequest req;
    EXPECT_FALSE(ex.take(req));
    ex.answer(pd::ImageU8{});  // a late answer is dropped
  }
}

TEST(RenderRun, OutputPathsTakeTheKindsExtension) {
  EXPECT_EQ(render_path_for_kind("out/render.mp4", 0), "out/render.png");
  EXPECT_EQ(render_path_for_kind("out/render.png", 1), "out/render.mp4");
  EXPECT_EQ(render_path_for_kind("clip.avi", 2), "clip.avi");
  EXPECT_EQ(render_path_for_kind("", 1), "render.mp4");
}
