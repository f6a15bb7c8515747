// pd::LatestWorker: the latest task wins, setup runs first, failures do not stop the thread.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "core/util/latest_worker.h"

namespace {

using namespace std::chrono_literals;

void wait_idle(const pd::LatestWorker& w) {
  for (int i = 0; i < 2000 && w.busy(); ++i) std::this_thread::sleep_for(1ms);
  ASSERT_FALSE(w.busy());
}

}  // namespace

TEST(LatestWorker, ATaskPostedWhileAnotherWaitsReplacesIt) {
  pd::LatestWorker w;
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<bool> started{false};
  std::mutex m;
  std::vector<unsigned long> ran;
  w.post([&](unsigned long id) {
    started = true;
    gate.wait();
    std::lock_guard<std::mutex> lock(m);
    ran.push_back(id);
  });
  for (int i = 0; i < 1000 && !started; ++i) std::this_thread::sleep_for(1ms);
  ASSERT_TRUE(started);
  EXPECT_TRUE(w.busy());
  EXPECT_FALSE(w.waiting());  // running, nothing behind it
  unsigned long last = 0;
  for (int k = 0; k < 5; ++k)
    last = w.post([&](unsigned long id) {
      std::lock_guard<std::mutex> lock(m);
      ran.push_back(id);
    });
  EXPECT_TRUE(w.busy());
  EXPECT_TRUE(w.waiting());
  release.set_value();
  wait_idle(w);
  EXPECT_FALSE(w.waiting());
  ASSERT_EQ(ran.size(), 2u);  // the running one and the latest; four replaced
  EXPECT_EQ(ran[0], 1u);
  EXPECT_EQ(ran[1], last);
  EXPECT_EQ(last, 6u);
  EXPECT_EQ(w.completed(), 2u);
  EXPECT_EQ(w.superseded(), 4u);
}

TEST(LatestWorker, SetupRunsBeforeAWaitingTaskAndAFailureKeepsTheThread) {
  pd::LatestWorker w;
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<bool> started{false};
  std::mutex m;
  std::vector<int> order;
  w.post([&](unsigned long) {
    started = true;
    gate.wait();
    throw std::runtime_error("task failed");
  });
  for (int i = 0; i < 1000 && !started; ++i) std::this_thread::sleep_for(1ms);
  w.post([&](unsigned long) {
    std::lock_guard<std::mutex> lock(m);
    order.push_back(2);
  });
  w.post_setup([&] {
    std::lock_guard<std::mutex> lock(m);
    order.push_back(1);
  });
  release.set_value();
  wait_idle(w);
  ASSERT_EQ(order.size(), 2u);
  EXPECT_EQ(order[0], 1);
  EXPECT_EQ(order[1], 2);
  EXPECT_EQ(w.completed(), 2u);  // the throwing task counts as finished
  EXPECT_GT(w.per_second(60.0), 0.0);
}

TEST(LatestWorker, BackToBackTasksGiveASustainedTime) {
  pd::LatestWorker w;
  EXPECT_EQ(w.sustained_ms(), 0.0);
  std::atomic<int> runs{0};
  for (int k = 0; k < 6; ++k) {
    w.post([&](unsigned long) {
      std::this_thread::sleep_for(20ms);
      ++runs;
    });
    std::this_thread::sleep_for(5ms);  // post faster than the work: the next one always waits
  }
  wait_idle(w);
  EXPECT_GE(runs.load(), 2);
  EXPECT_GE(w.sustained_ms(), 15.0);
}

TEST(LatestWorker, DestroyingDropsWaitingTasks) {
  std::atomic<int> runs{0};
  std::promise<void> release;
  std::shared_future<void> gate = release.get_future().share();
  std::atomic<bool> started{false};
  std::thread releaser;
  {
    pd::LatestWorker w;
    w.post([&](unsigned long) {
      started = true;
      gate.wait();
      ++runs;
    });
    for (int i = 0; i < 1000 && !started; ++i) std::this_thread::sleep_for(1ms);
    EXPECT_TRUE(started);
    w.post([&](unsigned long) { runs += 100; });
    releaser = std::thread([&] {
      std::this_thread::sleep_for(20ms);
      release.set_value();
    });
  }  // the waiting task is dropped, the running one finishes
  releaser.join();
  EXPECT_EQ(runs.load(), 1);
}

// The live neural render's pipeline (ui/neural_view.h): the first worker's task posts to the
// second. The latest request comes out of the second, and destroying both with work in flight
// (the first before the second, as NeuralWorker declares them) neither hangs nor loses memory.
TEST(LatestWorker, ChainedWorkersDeliverTheLatestAndStopInOrderWithWorkInFlight) {
  for (int round = 0; round < 2; ++round) {
    std::mutex m;
    std::vector<unsigned long> delivered;
    unsigned long last = 0;
    {
      pd::LatestWorker second;
      pd::LatestWorker first;
      for (int k = 0; k < 50; ++k) {
        last = first.post([&](unsigned long id) {
          std::this_thread::sleep_for(100us);
          second.post([&, id](unsigned long) {
            std::this_thread::sleep_for(200us);
            std::lock_guard<std::mutex> lock(m);
            delivered.push_back(id);
          });
        });
      }
      if (round == 0) {
        wait_idle(first);
        wait_idle(second);
        std::lock_guard<std::mutex> lock(m);
        ASSERT_FALSE(delivered.empty());
        EXPECT_EQ(delivered.back(), last);  // the latest always comes out
        for (size_t i = 1; i < delivered.size(); ++i) EXPECT_LT(delivered[i - 1], delivered[i]);  // in order
        EXPECT_EQ(first.completed() + first.superseded(), 50u);
      }
      // round 1: destroyed at once, tasks still waiting and running.
    }
    std::lock_guard<std::mutex> lock(m);
    for (size_t i = 1; i < delivered.size(); ++i) EXPECT_LT(delivered[i - 1], delivered[i]);
  }
}
