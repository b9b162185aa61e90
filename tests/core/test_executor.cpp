// Tests for executor and clock: one thread per component that runs posted jobs in order and
// timers on the node's clock (system, or simulation time that only moves when told).

#include "endoscan/core/clock.hpp"
#include "endoscan/core/executor.hpp"

#include "child_process.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace endoscan::core {
namespace {

using namespace std::chrono_literals;

using endoscan::test::wait_until;

// Posts a job and waits until it has run: everything posted earlier has run too.
bool drain(Executor& executor) {
  std::atomic<bool> ran{false};
  executor.post([&ran] { ran.store(true); });
  return wait_until([&ran] { return ran.load(); });
}

TEST(Clock, SystemClockIsWallClock) {
  const Clock clock;
  EXPECT_FALSE(clock.is_simulation());
  EXPECT_EQ(clock.source(), Clock::Source::kSystem);
  const auto wall = std::chrono::duration_cast<std::chrono::nanoseconds>(
                        std::chrono::system_clock::now().time_since_epoch())
                        .count();
  EXPECT_NEAR(static_cast<double>(clock.now_ns()), static_cast<double>(wall), 1e9);
}

TEST(Clock, SystemClockIgnoresSimulationTime) {
  Clock clock(Clock::Source::kSystem);
  clock.set_simulation_time_ns(5);
  EXPECT_GT(clock.now_ns(), 1'000'000'000LL * 1'000'000LL) << "system time is after 2001";
}

TEST(Clock, SimulationClockStartsAtZeroAndFollowsSetTime) {
  Clock clock(Clock::Source::kSimulation);
  EXPECT_TRUE(clock.is_simulation());
  EXPECT_EQ(clock.now_ns(), 0);
  clock.set_simulation_time_ns(123'456'789);
  EXPECT_EQ(clock.now_ns(), 123'456'789);
  std::this_thread::sleep_for(5ms);
  EXPECT_EQ(clock.now_ns(), 123'456'789) << "simulation time must not move by itself";
  clock.set_simulation_time_ns(50);  // a replay restarted: time may go back
  EXPECT_EQ(clock.now_ns(), 50);
}

TEST(Clock, SteadyIsMonotonic) {
  const auto a = steady_ns();
  const auto b = steady_ns();
  EXPECT_LE(a, b);
}

TEST(Executor, PostedJobsRunOnTheExecutorThread) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  const auto poster = std::this_thread::get_id();
  std::mutex mutex;
  std::vector<std::thread::id> seen;
  std::vector<bool> in_executor;
  constexpr int kJobs = 20;
  // Post from two threads: the test thread and another one.
  std::thread other([&] {
    for (int i = 0; i < kJobs / 2; ++i) {
      executor.post([&] {
        std::lock_guard<std::mutex> lock(mutex);
        seen.push_back(std::this_thread::get_id());
        in_executor.push_back(executor.in_executor_thread());
      });
    }
  });
  for (int i = 0; i < kJobs / 2; ++i) {
    executor.post([&] {
      std::lock_guard<std::mutex> lock(mutex);
      seen.push_back(std::this_thread::get_id());
      in_executor.push_back(executor.in_executor_thread());
    });
  }
  const auto other_id = other.get_id();
  other.join();
  ASSERT_TRUE(wait_until([&] {
    std::lock_guard<std::mutex> lock(mutex);
    return static_cast<int>(seen.size()) == kJobs;
  })) << "not every posted job ran";
  std::lock_guard<std::mutex> lock(mutex);
  const std::thread::id first = seen.front();
  EXPECT_NE(first, poster) << "a job ran on the posting (test) thread";
  EXPECT_NE(first, other_id) << "a job ran on the other posting thread";
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i], first) << "job " << i << " ran on a different thread";
    EXPECT_TRUE(in_executor[i]) << "in_executor_thread() false inside job " << i;
  }
  EXPECT_FALSE(executor.in_executor_thread()) << "the test thread is not the executor thread";
}

TEST(Executor, TimersRunOnTheSameThreadAsJobs) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ticks{0};
  std::mutex mutex;
  std::vector<std::thread::id> timer_threads;
  auto timer = executor.add_timer(5'000'000, [&] {
    std::lock_guard<std::mutex> lock(mutex);
    timer_threads.push_back(std::this_thread::get_id());
    ++ticks;
  });
  std::thread::id job_thread;
  std::atomic<bool> ran{false};
  executor.post([&] {
    job_thread = std::this_thread::get_id();
    ran = true;
  });
  ASSERT_TRUE(wait_until([&] { return ran.load() && ticks.load() >= 3; }));
  timer->cancel();
  ASSERT_TRUE(drain(executor));
  std::lock_guard<std::mutex> lock(mutex);
  for (const auto& id : timer_threads) EXPECT_EQ(id, job_thread);
  EXPECT_NE(job_thread, std::this_thread::get_id());
}

TEST(Executor, JobsRunInFifoOrder) {
  const Clock clock;
  Executor executor("test", clock);
  std::vector<int> order;  // only touched on the executor thread until drained
  constexpr int kJobs = 1000;
  // Half posted before start (they wait), half after.
  for (int i = 0; i < kJobs / 2; ++i) executor.post([&order, i] { order.push_back(i); });
  executor.start();
  for (int i = kJobs / 2; i < kJobs; ++i) executor.post([&order, i] { order.push_back(i); });
  ASSERT_TRUE(drain(executor));
  ASSERT_EQ(order.size(), static_cast<std::size_t>(kJobs));
  for (int i = 0; i < kJobs; ++i) ASSERT_EQ(order[i], i) << "out of order at " << i;
}

TEST(Executor, JobsPostedBeforeStartWait) {
  const Clock clock;
  Executor executor("test", clock);
  std::atomic<bool> ran{false};
  executor.post([&] { ran = true; });
  std::this_thread::sleep_for(20ms);
  EXPECT_FALSE(ran.load()) << "a job ran before start()";
  executor.start();
  EXPECT_TRUE(wait_until([&] { return ran.load(); }));
}

TEST(Executor, TimerFiresAtRoughlyThePeriod) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ticks{0};
  auto timer = executor.add_timer(50'000'000, [&] { ++ticks; });  // 20 Hz
  std::this_thread::sleep_for(500ms);
  const int count = ticks.load();
  timer->cancel();
  EXPECT_GE(count, 5) << "20 Hz for 0.5 s";
  EXPECT_LE(count, 15) << "20 Hz for 0.5 s";
}

TEST(Executor, TwoTimersKeepTheirOwnPeriods) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> fast{0};
  std::atomic<int> slow{0};
  auto fast_timer = executor.add_timer(10'000'000, [&] { ++fast; });   // 100 Hz
  auto slow_timer = executor.add_timer(100'000'000, [&] { ++slow; });  // 10 Hz
  ASSERT_TRUE(wait_until([&] { return slow.load() >= 3; }));
  fast_timer->cancel();
  slow_timer->cancel();
  // Loosely: the fast one fires several times as often.
  EXPECT_GE(fast.load(), 2 * slow.load()) << "fast " << fast.load() << ", slow " << slow.load();
}

TEST(Executor, CancelStopsATimer) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ticks{0};
  auto timer = executor.add_timer(2'000'000, [&] { ++ticks; });
  ASSERT_TRUE(wait_until([&] { return ticks.load() >= 3; }));
  timer->cancel();
  EXPECT_TRUE(timer->cancelled());
  // A call already running finishes; after a job has run, none is running.
  ASSERT_TRUE(drain(executor));
  const int after_cancel = ticks.load();
  std::this_thread::sleep_for(50ms);  // 25 periods
  ASSERT_TRUE(drain(executor));
  EXPECT_EQ(ticks.load(), after_cancel) << "the timer fired after cancel()";
}

TEST(Executor, DroppingTheTimerStopsIt) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ticks{0};
  auto timer = executor.add_timer(2'000'000, [&] { ++ticks; });
  ASSERT_TRUE(wait_until([&] { return ticks.load() >= 2; }));
  std::atomic<bool> dropped{false};
  // Drop the last reference on the executor thread, so no call can be in progress.
  executor.post([&] {
    timer.reset();
    dropped = true;
  });
  ASSERT_TRUE(wait_until([&] { return dropped.load(); }));
  const int after = ticks.load();
  std::this_thread::sleep_for(50ms);
  ASSERT_TRUE(drain(executor));
  EXPECT_EQ(ticks.load(), after) << "a timer nobody holds kept firing";
}

TEST(Executor, CancelFromInsideTheCallback) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ticks{0};
  std::shared_ptr<Timer> timer;
  std::atomic<bool> ready{false};
  executor.post([&] {
    timer = executor.add_timer(1'000'000, [&] {
      if (++ticks == 3) timer->cancel();
    });
    ready = true;
  });
  ASSERT_TRUE(wait_until([&] { return ready.load() && ticks.load() >= 3; }));
  std::this_thread::sleep_for(30ms);
  ASSERT_TRUE(drain(executor));
  EXPECT_EQ(ticks.load(), 3);
}

TEST(Executor, SimulationTimerWaitsForSimulationTime) {
  Clock clock(Clock::Source::kSimulation);
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ticks{0};
  auto timer = executor.add_timer(100'000'000, [&] { ++ticks; });  // 0.1 s of sim time

  // Sim time stands at 0: wall time passing must not fire it.
  std::this_thread::sleep_for(150ms);
  ASSERT_TRUE(drain(executor));
  EXPECT_EQ(ticks.load(), 0) << "fired while simulation time stood still at 0";

  // Not yet a full period.
  clock.set_simulation_time_ns(99'000'000);
  std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(drain(executor));
  EXPECT_EQ(ticks.load(), 0) << "fired before a full period of simulation time";

  // One period: fires once, soon, without any job posted to wake the executor.
  clock.set_simulation_time_ns(100'000'000);
  ASSERT_TRUE(wait_until([&] { return ticks.load() >= 1; }, 2000ms))
      << "did not fire when simulation time reached the period";
  std::this_thread::sleep_for(50ms);
  EXPECT_EQ(ticks.load(), 1) << "fired again while simulation time stood still";

  // Next period.
  clock.set_simulation_time_ns(200'000'000);
  ASSERT_TRUE(wait_until([&] { return ticks.load() >= 2; }, 2000ms));
  std::this_thread::sleep_for(30ms);
  EXPECT_EQ(ticks.load(), 2);

  // A big jump (a paused replay resumed far ahead) fires once, not a burst.
  clock.set_simulation_time_ns(10'000'000'000);
  ASSERT_TRUE(wait_until([&] { return ticks.load() >= 3; }, 2000ms));
  std::this_thread::sleep_for(30ms);
  EXPECT_EQ(ticks.load(), 3) << "missed periods must not fire as a burst";
  timer->cancel();
}

TEST(Executor, StopDropsLaterPosts) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ran{0};
  executor.post([&] { ++ran; });
  ASSERT_TRUE(wait_until([&] { return ran.load() == 1; }));
  executor.stop();
  executor.post([&] { ++ran; });
  executor.post([&] { ++ran; });
  std::this_thread::sleep_for(30ms);
  EXPECT_EQ(ran.load(), 1) << "a job posted after stop() ran";
  executor.stop();  // safe twice
  executor.start();  // no restart after stop
  executor.post([&] { ++ran; });
  std::this_thread::sleep_for(30ms);
  EXPECT_EQ(ran.load(), 1);
}

TEST(Executor, StopStopsTimers) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  std::atomic<int> ticks{0};
  auto timer = executor.add_timer(2'000'000, [&] { ++ticks; });
  ASSERT_TRUE(wait_until([&] { return ticks.load() >= 2; }));
  executor.stop();  // joins the thread: nothing runs after it returns
  const int after = ticks.load();
  std::this_thread::sleep_for(30ms);
  EXPECT_EQ(ticks.load(), after);
}

TEST(Executor, StopFromInsideAJobDoesNotDeadlock) {
  const Clock clock;
  auto executor = std::make_unique<Executor>("test", clock);
  executor->start();
  std::atomic<bool> stopped{false};
  std::atomic<int> later{0};
  executor->post([&] {
    executor->stop();
    stopped = true;
  });
  ASSERT_TRUE(wait_until([&] { return stopped.load(); }));
  executor->post([&] { ++later; });
  executor.reset();
  EXPECT_EQ(later.load(), 0);
}

// A component may stop its own node from a callback. A later stop() from another thread (the
// host's stop_all) must still wait for that callback to finish, or the host destroys the
// component under it.
TEST(Executor, StopAfterAStopFromInsideWaitsForTheRunningJob) {
  const Clock clock;
  auto executor = std::make_unique<Executor>("test", clock);
  executor->start();
  std::atomic<bool> stop_called{false};
  std::atomic<bool> finished{false};
  executor->post([&] {
    executor->stop();
    stop_called = true;
    std::this_thread::sleep_for(100ms);  // the rest of the callback
    finished = true;
  });
  ASSERT_TRUE(wait_until([&] { return stop_called.load(); }));
  executor->stop();
  EXPECT_TRUE(finished.load()) << "stop() returned while a job was still running";
  executor.reset();
  EXPECT_TRUE(finished.load());
}

TEST(Executor, AThrowingJobDoesNotKillTheExecutor) {
  const Clock clock;
  Executor executor("test", clock);
  executor.start();
  executor.post([] { throw std::runtime_error("deliberate test failure"); });
  std::atomic<bool> ran{false};
  executor.post([&] { ran = true; });
  EXPECT_TRUE(wait_until([&] { return ran.load(); })) << "the executor died with the job";
}

TEST(Executor, DestructorWithoutStartIsClean) {
  const Clock clock;
  std::atomic<bool> ran{false};
  {
    Executor executor("test", clock);
    executor.post([&] { ran = true; });
  }
  EXPECT_FALSE(ran.load());
}

}  // namespace
}  // namespace endoscan::core
