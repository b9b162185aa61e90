#include "endoscan/core/executor.hpp"

#include "endoscan/core/logging.hpp"

#include <algorithm>
#include <chrono>

namespace endoscan::core {
namespace {
// Under simulation time, /clock can jump at any moment: re-check timers this often.
constexpr std::int64_t kSimulationPollNs = 1'000'000;
constexpr std::int64_t kIdleWaitNs = 100'000'000;
}  // namespace

Executor::Executor(std::string name, const Clock& clock) : name_(std::move(name)), clock_(clock) {}

Executor::~Executor() {
  stop();
  // Destroyed from one of its own jobs: no other thread is left to join it.
  if (thread_.joinable()) thread_.detach();
}

void Executor::start() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (running_ || stopped_) return;
  running_ = true;
  thread_ = std::thread([this] { run(); });
}

void Executor::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopped_ = true;
    jobs_.clear();
  }
  wake_.notify_all();
  // Called from one of its own jobs, the thread cannot join itself: it ends after that job.
  // It stays joinable, so a later stop() from another thread (the host's stop_all, the
  // destructor) still waits for the job to finish before the component is destroyed.
  if (in_executor_thread()) return;
  std::lock_guard<std::mutex> join_lock(join_mutex_);
  if (thread_.joinable()) thread_.join();
}

void Executor::post(std::function<void()> job) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopped_) return;
    jobs_.push_back(std::move(job));
  }
  wake_.notify_one();
}

std::shared_ptr<Timer> Executor::add_timer(std::int64_t period_ns,
                                           std::function<void()> callback) {
  std::shared_ptr<Timer> timer(new Timer(std::max<std::int64_t>(period_ns, 1), std::move(callback)));
  timer->next_ns_ = clock_.now_ns() + timer->period_ns_;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    timers_.push_back(timer);
  }
  wake_.notify_one();
  return timer;
}

std::int64_t Executor::wait_budget_ns() const {
  std::int64_t budget = kIdleWaitNs;
  const std::int64_t now = clock_.now_ns();
  for (const auto& weak : timers_) {
    if (auto timer = weak.lock()) budget = std::min(budget, timer->next_ns_ - now);
  }
  if (clock_.is_simulation()) budget = std::min(budget, kSimulationPollNs);
  return std::max<std::int64_t>(budget, 0);
}

bool Executor::run_due_timers() {
  std::vector<std::shared_ptr<Timer>> due;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const std::int64_t now = clock_.now_ns();
    timers_.erase(std::remove_if(timers_.begin(), timers_.end(),
                                 [](const auto& weak) {
                                   auto timer = weak.lock();
                                   return !timer || timer->cancelled();
                                 }),
                  timers_.end());
    for (const auto& weak : timers_) {
      auto timer = weak.lock();
      if (now < timer->next_ns_) continue;
      // Skip missed periods rather than firing a burst after a stall.
      timer->next_ns_ += timer->period_ns_;
      if (timer->next_ns_ <= now) timer->next_ns_ = now + timer->period_ns_;
      due.push_back(std::move(timer));
    }
  }
  for (const auto& timer : due) {
    if (!timer->cancelled()) timer->callback_();
  }
  return !due.empty();
}

void Executor::run() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      if (jobs_.empty() && !stopped_) {
        wake_.wait_for(lock, std::chrono::nanoseconds(wait_budget_ns()));
      }
      if (stopped_) return;
      if (!jobs_.empty()) {
        job = std::move(jobs_.front());
        jobs_.pop_front();
      }
    }
    try {
      if (job) job();
      run_due_timers();
    } catch (const std::exception& error) {
      logger(name_)->error("callback threw: {} (the component keeps running)", error.what());
    }
  }
}

}  // namespace endoscan::core
