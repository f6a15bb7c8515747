#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/util/error.h"
#include "core/util/files.h"
#include "core/util/job.h"

namespace fs = std::filesystem;

TEST(Files, AtomicWriteReplacesAndLeavesNoTemporary) {
  fs::path dir = fs::temp_directory_path() / "pd_test_files";
  fs::remove_all(dir);
  std::string path = (dir / "sub" / "a.txt").string();
  pd::write_file_atomic(path, "first");
  pd::write_file_atomic(path, "second");
  EXPECT_EQ(pd::read_file(path), "second");
  int entries = 0;
  for (auto& e : fs::directory_iterator(dir / "sub")) { (void)e; ++entries; }
  EXPECT_EQ(entries, 1);
  fs::remove_all(dir);
}

TEST(Files, ReadMissingFileNamesThePath) {
  try {
    pd::read_file("/nonexistent/pd/file.bin");
    FAIL() << "expected pd::Error";
  } catch (const pd::Error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/pd/file.bin"), std::string::npos);
  }
}

TEST(Files, AssetPathHonoursEnvironment) {
  setenv("POINTDRAPE_ASSETS", "/tmp/pd_assets_x", 1);
  EXPECT_EQ(pd::asset_path("body/default.npz"), "/tmp/pd_assets_x/body/default.npz");
  unsetenv("POINTDRAPE_ASSETS");
  EXPECT_TRUE(fs::exists(pd::asset_path("")));
}

TEST(Job, ReportsProgressAndFinishes) {
  pd::Job job;
  pd::Snapshot<int> snap;
  job.start("count", [&](pd::JobContext& ctx) {
    for (int i = 1; i <= 5; ++i) {
      ctx.report(i, 5, 1.0 / i);
      snap.publish(i);
    }
  });
  job.wait();
  EXPECT_EQ(job.state(), pd::Job::State::Done);
  EXPECT_DOUBLE_EQ(job.progress().fraction, 1.0);
  EXPECT_NEAR(job.progress().loss, 0.2, 1e-12);
  unsigned long seen = 0;
  int value = 0;
  EXPECT_TRUE(snap.take_if_newer(seen, value));
  EXPECT_EQ(value, 5);
  EXPECT_FALSE(snap.take_if_newer(seen, value));
}

TEST(Job, CancelStopsTheWorker) {
  pd::Job job;
  std::atomic<int> steps{0};
  job.start("spin", [&](pd::JobContext& ctx) {
    for (;;) {
      ctx.check_cancelled();
      ++steps;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  job.cancel();
  job.wait();
  EXPECT_EQ(job.state(), pd::Job::State::Cancelled);
  EXPECT_GT(steps.load(), 0);
}

TEST(Job, FailureKeepsTheMessage) {
  pd::Job job;
  job.start("bad", [](pd::JobContext&) { pd::throw_error("x.json: field 'a'", "expected a number"); });
  job.wait();
  EXPECT_EQ(job.state(), pd::Job::State::Failed);
  EXPECT_EQ(job.error(), "x.json: field 'a': expected a number");
  EXPECT_THROW(pd::run_with_progress_bar("bad", [](pd::JobContext&) { throw pd::Error("boom"); }), pd::Error);
}
