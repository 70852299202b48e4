// Independent work items on the machine's two cores: forEachIndex runs body(i, worker) for
// i in [0, count) on `threads` threads (the caller's included), items handed out one at a
// time in index order (so uneven items balance), worker in [0, threads) naming the thread's
// own scratch. With one thread, or when a thread cannot be started (a WebAssembly build whose
// pthread pool is busy), it runs them all on the caller's thread, in order. An exception in a
// body stops the handing out and is rethrown on the caller's thread after the join (the one of
// the lowest index when two threads throw). Bodies must touch only their item's output and
// their worker's scratch; the results are then the same as a loop's.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>
#include <vector>

#include "eigenquad/result.hpp"

namespace eigenquad::detail {

// Threads a stage may use: 2 where the build has threads and the machine two or more cores, else 1.
inline int stageThreads() {
#if defined(__EMSCRIPTEN__) && !defined(__EMSCRIPTEN_PTHREADS__)
  return 1;
#else
  return std::thread::hardware_concurrency() >= 2 ? 2 : 1;
#endif
}

template <class Body>
void forEachIndex(std::size_t count, int threads, Body&& body) {
  if (threads <= 1 || count <= 1) {
    for (std::size_t i = 0; i < count; ++i) body(i, 0);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  std::vector<std::exception_ptr> thrown(static_cast<std::size_t>(threads));
  std::vector<std::size_t> thrownAt(static_cast<std::size_t>(threads), count);
  auto run = [&](int worker) {
    for (;;) {
      if (stop.load()) return;
      const std::size_t i = next.fetch_add(1);
      if (i >= count) return;
      try {
        body(i, worker);
      } catch (...) {
        thrown[static_cast<std::size_t>(worker)] = std::current_exception();
        thrownAt[static_cast<std::size_t>(worker)] = i;
        stop = true;
        return;
      }
    }
  };
  std::vector<std::thread> helpers;
  for (int w = 1; w < threads; ++w) {
    try {
      helpers.emplace_back(run, w);
    } catch (const std::system_error&) {
      break;  // fewer threads: the items are shared among those that started
    }
  }
  run(0);
  for (std::thread& h : helpers) h.join();
  std::size_t first = count;
  std::exception_ptr error;
  for (std::size_t w = 0; w < thrown.size(); ++w)
    if (thrown[w] && thrownAt[w] < first) first = thrownAt[w], error = thrown[w];
  if (error) std::rethrow_exception(error);
}

// body(c, worker) -> Status for every item c on `threads` threads (forEachIndex); the first
// failing item's error by index, as one thread going through them in order would report it.
template <class Body>
Status eachItem(std::size_t count, int threads, Body&& body) {
  std::vector<std::optional<Error>> failed(count);
  forEachIndex(count, threads, [&](std::size_t c, int worker) {
    if (Status st = body(c, worker); !st) failed[c] = st.error();
  });
  for (const std::optional<Error>& e : failed)
    if (e) return *e;
  return Status::success();
}

}  // namespace eigenquad::detail


namespace eigenquad::detail {

// The caller's thread and at most one helper, kept for many short phases (a relaxation's
// iterations): run(body) calls body(worker) on each of the team's threads, worker 0 on
// the caller's, and returns when all are done, rethrowing a helper's exception. One thread
// when asked for one or when the helper cannot be started.
class ThreadPair {
 public:
  explicit ThreadPair(int threads) {
    if (threads < 2) return;
    try {
      helper_ = std::thread([this] { serve(); });
    } catch (...) {
      // no second thread to be had: the caller's alone
    }
  }
  ~ThreadPair() {
    if (!helper_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
      ++generation_;
    }
    wake_.notify_one();
    helper_.join();
  }
  ThreadPair(const ThreadPair&) = delete;
  ThreadPair& operator=(const ThreadPair&) = delete;

  int size() const { return helper_.joinable() ? 2 : 1; }

  template <class Body>
  void run(Body&& body) {
    if (!helper_.joinable()) {
      body(0);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = [&body](int worker) { body(worker); };
      pending_ = true;
      thrown_ = nullptr;
      ++generation_;
    }
    wake_.notify_one();
    std::exception_ptr mine;
    try {
      body(0);
    } catch (...) {
      mine = std::current_exception();
    }
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return !pending_; });
    task_ = nullptr;
    if (mine) std::rethrow_exception(mine);
    if (thrown_) std::rethrow_exception(thrown_);
  }

 private:
  void serve() {
    unsigned long seen = 0;
    for (;;) {
      std::function<void(int)> task;
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return generation_ != seen; });
        seen = generation_;
        if (quit_) return;
        task = task_;
      }
      std::exception_ptr error;
      try {
        task(1);
      } catch (...) {
        error = std::current_exception();
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        thrown_ = error;
        pending_ = false;
      }
      done_.notify_one();
    }
  }

  std::thread helper_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::function<void(int)> task_;
  unsigned long generation_ = 0;
  bool pending_ = false, quit_ = false;
  std::exception_ptr thrown_;
};

}  // namespace eigenquad::detail
