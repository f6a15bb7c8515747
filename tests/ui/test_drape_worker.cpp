// The GUI's live draping worker: latest request wins, results through the snapshot,
// load errors reported (no window needed).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/body/body.h"
#include "core/io/npz.h"
#include "core/util/files.h"
#include "ui/drape_worker.h"

using namespace pd::ui;

namespace {
// Waits until `done()` or the timeout; returns done().
template <class F>
bool wait_for(F done, double seconds = 120) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!done()) {
    if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > seconds) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

// The shipped model loaded WITHOUT the body check: these tests are about the worker, and
// must not depend on whether assets/models was retrained after assets/body changed.
struct Fixture {
  pd::Body body{pd::asset_path("body/default.npz")};
  std::vector<float> points = body.drape_points(body.pose(pd::BodyParams{}));
};
}  // namespace

TEST(DrapeWorker, LatestRequestWinsAndRequestsAreNotQueued) {
  Fixture f;
  DrapeWorker w;
  w.load_model("", "");
  unsigned long seen_info = 0;
  DrapeModelInfo info;
  ASSERT_TRUE(wait_for([&] { return !w.busy(); }));
  ASSERT_TRUE(w.model_info().take_if_newer(seen_info, info));
  ASSERT_EQ(info.status, DrapeModelInfo::Status::Ready) << info.error;
  ASSERT_EQ(info.code_dim, 8);

  // 20 requests in a burst: far faster than the network, so most are replaced while waiting.
  unsigned long last = 0;
  std::vector<float> code(8, 0.0f);
  for (int i = 0; i < 20; ++i) {
    code[0] = -1.0f + 0.1f * i;
    last = w.request(code, f.points, {0, 0, 0});
  }
  ASSERT_TRUE(wait_for([&] { return !w.busy(); }));
  EXPECT_LT(w.completed(), 20u);
  EXPECT_GE(w.completed(), 1u);
  EXPECT_EQ(w.completed() + w.superseded(), 20u);  // every request either ran or was replaced
  unsigned long seen = 0;
  DrapeResult r;
  ASSERT_TRUE(w.results().take_if_newer(seen, r));
  EXPECT_EQ(r.request_id, last) << "the shown cloud must answer the latest request";
  EXPECT_TRUE(r.error.empty()) << r.error;
  ASSERT_EQ(r.points.size(), 8192u * 3);
  EXPECT_GT(r.ms, 0.0);

  // The result is the network's answer for THAT (last) code.
  const std::shared_ptr<const pd::Draper> d = w.draper();
  ASSERT_TRUE(d);
  const std::vector<float> direct = d->drape(code, f.points, {0, 0, 0});
  ASSERT_EQ(direct.size(), r.points.size());
  for (size_t i = 0; i < direct.size(); i += 97) ASSERT_NEAR(direct[i], r.points[i], 1e-5f) << i;
}

TEST(DrapeWorker, BackToBackDrapesGiveASustainedRate) {
  Fixture f;
  DrapeWorker w;
  w.load_model("", "");
  ASSERT_TRUE(wait_for([&] { return !w.busy(); }));
  std::vector<float> code(8, 0.1f);
  // A "moving slider": a new request every 5 ms for 0.6 s.
  const auto t0 = std::chrono::steady_clock::now();
  int i = 0;
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 0.6) {
    code[1] = 0.01f * i++;
    w.request(code, f.points, {0, 0, 0});
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_TRUE(wait_for([&] { return !w.busy(); }));
  EXPECT_GT(w.superseded(), 0u);
  EXPECT_GT(w.sustained_ms(), 0.0);
  EXPECT_GT(w.drapes_per_second(5.0), 0.0);
  std::printf("worker: %lu drapes, %lu superseded, sustained %.1f ms per drape (%.1f drapes/s)\n", w.completed(),
              w.superseded(), w.sustained_ms(), 1000.0 / w.sustained_ms());
}

TEST(DrapeWorker, MissingModelIsReportedAndDrapesFailCleanly) {
  Fixture f;
  DrapeWorker w;
  w.load_model("/nonexistent/drape_model.pt", f.body.path());
  ASSERT_TRUE(wait_for([&] { return !w.busy(); }));
  unsigned long seen = 0;
  DrapeModelInfo info;
  ASSERT_TRUE(w.model_info().take_if_newer(seen, info));
  EXPECT_EQ(info.status, DrapeModelInfo::Status::Failed);
  EXPECT_NE(info.error.find("/nonexistent/drape_model.pt"), std::string::npos) << info.error;
  EXPECT_FALSE(w.draper());
  w.request(std::vector<float>(8, 0.0f), f.points, {0, 0, 0});
  ASSERT_TRUE(wait_for([&] { return !w.busy(); }));
  unsigned long rs = 0;
  DrapeResult r;
  ASSERT_TRUE(w.results().take_if_newer(rs, r));
  EXPECT_TRUE(r.points.empty());
  EXPECT_NE(r.error.find("no draping model"), std::string::npos) << r.error;
}

TEST(DrapeWorker, AModelTrainedForAnotherBodyIsRefused) {
  // Another valid body (the bundled one with its template moved 1 cm up): its fingerprint cannot
  // match the model's.
  const std::string other = (std::filesystem::temp_directory_path() / ("pd_other_body_" + std::to_string(::getpid()) + ".npz")).string();
  {
    pd::NpzArchive body = pd::read_npz(pd::default_body_path());
    pd::NpyArray& vt = body.at("v_template");
    std::vector<double> v(size_t(vt.numel()));
    for (size_t i = 0; i < v.size(); ++i) v[i] = vt.as_double(int64_t(i)) + (i % 3 == 1 ? 0.01 : 0.0);
    vt = vt.itemsize() == 8 ? pd::NpyArray::from_doubles(v, vt.shape)
                            : pd::NpyArray::from_floats(std::vector<float>(v.begin(), v.end()), vt.shape);
    pd::write_npz(other, body);
  }
  DrapeWorker w;
  w.load_model("", other);
  ASSERT_TRUE(wait_for([&] { return !w.busy(); }));
  unsigned long seen = 0;
  DrapeModelInfo info;
  ASSERT_TRUE(w.model_info().take_if_newer(seen, info));
  EXPECT_EQ(info.status, DrapeModelInfo::Status::Failed);
  EXPECT_NE(info.error.find("another body"), std::string::npos) << info.error;
  EXPECT_NE(info.error.find(other), std::string::npos) << info.error;
  std::filesystem::remove(other);
}
