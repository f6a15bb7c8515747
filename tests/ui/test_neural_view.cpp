// The GL-free parts of the live neural render and the Render step: the adaptive render size,
// the scaled camera a request renders through, and the worker <-> UI frame hand-over (answered,
// failed, cancelled).
#include <gtest/gtest.h>

#include <thread>

#include "core/util/error.h"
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
