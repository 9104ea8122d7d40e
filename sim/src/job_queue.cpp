#include "mrnav/sim/job_queue.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace mrnav::sim {

JobQueue::JobQueue(int threads, std::size_t jobs, std::function<void(std::size_t)> run)
    : run_(std::move(run)), state_(jobs, State::Idle), error_(jobs) {
  const int workers = std::max(1, threads) - 1;
  workers_.reserve(static_cast<std::size_t>(workers));
  for (int k = 0; k < workers; ++k) workers_.emplace_back([this] { worker_loop(); });
}

JobQueue::~JobQueue() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
    queue_.clear();
  }
  queued_.notify_all();
  for (auto& w : workers_) w.join();
}

void JobQueue::submit(std::size_t i) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (state_.at(i) != State::Idle) throw std::logic_error("JobQueue::submit: job already submitted");
    state_[i] = State::Queued;
    queue_.push_back(i);
  }
  queued_.notify_one();
}

// Runs the job at the queue's front with the lock released (called with it held).
void JobQueue::run_one(std::unique_lock<std::mutex>& lock) {
  const std::size_t i = queue_.front();
  queue_.pop_front();
  state_[i] = State::Running;
  lock.unlock();
  std::exception_ptr e;
  try {
    run_(i);
  } catch (...) {
    e = std::current_exception();
  }
  lock.lock();
  error_[i] = e;
  state_[i] = State::Idle;
  finished_.notify_all();
}

void JobQueue::wait(std::size_t i) {
  std::unique_lock<std::mutex> lock(mutex_);
  while (state_.at(i) != State::Idle) {
    if (!queue_.empty()) run_one(lock);
    else finished_.wait(lock);
  }
  if (error_[i]) std::rethrow_exception(std::exchange(error_[i], nullptr));
}

void JobQueue::wait_all() {
  for (std::size_t i = 0; i < state_.size(); ++i) wait(i);
}

void JobQueue::worker_loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    queued_.wait(lock, [this] { return stopping_ || !queue_.empty(); });
    if (stopping_) return;
    run_one(lock);
  }
}

}  // namespace mrnav::sim
