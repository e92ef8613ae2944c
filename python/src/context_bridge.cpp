#include "context_bridge.hpp"

#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include <omp.h>

#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"

namespace py = pybind11;

namespace surfrec::python {

void PollingContext::begin_stage(std::string_view name, std::uint64_t total) {
  std::lock_guard lock(mutex_);
  stage_ = std::string(name);
  total_ = total;
  done_ = 0;
  fraction_ = -1;
}

void PollingContext::advance(std::uint64_t done) {
  std::lock_guard lock(mutex_);
  done_ += done;
}

void PollingContext::warn(std::string_view message) {
  std::lock_guard lock(mutex_);
  warnings_.emplace_back(message);
}

void PollingContext::report(const std::string& stage, double fraction) {
  std::lock_guard lock(mutex_);
  stage_ = stage;
  total_ = 0;
  fraction_ = fraction;
}

std::pair<std::string, double> PollingContext::snapshot() const {
  std::lock_guard lock(mutex_);
  if (total_ > 0) return {stage_, std::min(1.0, static_cast<double>(done_) / static_cast<double>(total_))};
  return {stage_, fraction_};
}

std::vector<std::string> PollingContext::warnings() const {
  std::lock_guard lock(mutex_);
  return warnings_;
}

namespace {
// What the Python thread saw while the work ran.
struct PollOutcome {
  bool interrupted = false;        ///< Ctrl-C: KeyboardInterrupt is to be raised
  bool cancelled_by_callback = false;
  std::exception_ptr callback_error;  ///< the callback raised
};

// One look from the Python thread (GIL held): signals first, then the callback.
void poll_once(PollingContext& ctx, const py::object& progress, PollOutcome& outcome) {
  if (outcome.interrupted || outcome.callback_error) return;
  if (PyErr_CheckSignals() != 0) {
    outcome.interrupted = true;
    ctx.request_cancel();
    return;  // the KeyboardInterrupt stays set and is raised after the work stopped
  }
  if (progress.is_none() || outcome.cancelled_by_callback) return;
  try {  // nothing may leave here while the worker runs (see run_with_progress)
    const auto [stage, fraction] = ctx.snapshot();
    const py::object answer = progress(stage, fraction);
    if (answer.ptr() == Py_False) {
      outcome.cancelled_by_callback = true;
      ctx.request_cancel();
    }
  } catch (...) {
    outcome.callback_error = std::current_exception();
    ctx.request_cancel();
  }
}
}  // namespace

namespace {
// Threads that run the work of run_with_progress(), kept from one call to the next. A thread that
// enters OpenMP gets its own team of OpenMP threads and its own malloc arena; a new thread per
// call made both anew every time (about a millisecond on a small frame). Each call borrows an
// idle worker (or starts one when all are busy, so that Python threads still run in parallel).
// Workers are detached and never destroyed: the process may exit while they wait.
class Worker {
 public:
  Worker() : default_threads_(0), process_(platform::process_id()) {
    std::thread([this] { loop(); }).detach();
  }

  /// False in a child forked from the process that started this worker: its thread is not there.
  bool in_this_process() const { return process_ == platform::process_id(); }

  /// Starts job with `threads` OpenMP threads (0: the default); wait_for() says when it is done.
  void start(const std::function<void()>& job, int threads) {
    std::lock_guard lock(mutex_);
    job_ = &job;
    threads_ = threads;
    finished_ = false;
    wake_.notify_one();
  }
  bool wait_for(std::chrono::milliseconds time) {
    std::unique_lock lock(mutex_);
    return done_.wait_for(lock, time, [&] { return finished_; });
  }

 private:
  void loop() {
    default_threads_ = omp_get_max_threads();  // before any call sets its own count
    std::unique_lock lock(mutex_);
    for (;;) {
      wake_.wait(lock, [&] { return job_ != nullptr; });
      const std::function<void()>* job = job_;
      job_ = nullptr;
      omp_set_num_threads(threads_ > 0 ? threads_ : default_threads_);
      lock.unlock();
      (*job)();  // never throws: run_with_progress catches inside
      lock.lock();
      finished_ = true;
      done_.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void()>* job_ = nullptr;
  int threads_ = 0;
  int default_threads_;
  long long process_;
  bool finished_ = false;
};

std::mutex idle_mutex;
std::vector<Worker*> idle_workers;

Worker* borrow_worker() {
  std::lock_guard lock(idle_mutex);
  while (!idle_workers.empty()) {
    Worker* w = idle_workers.back();
    idle_workers.pop_back();
    if (w->in_this_process()) return w;  // else inherited through fork() without its thread: dropped
  }
  return new Worker;  // NOLINT: lives as long as the process
}

void return_worker(Worker* w) {
  std::lock_guard lock(idle_mutex);
  idle_workers.push_back(w);
}
}  // namespace

void run_with_progress(const std::function<void(PollingContext&)>& work, const py::object& progress, int threads) {
  PollingContext ctx;
  std::exception_ptr failure;
  PollOutcome outcome;
  const std::function<void()> job = [&] {
    try {
      work(ctx);
    } catch (...) {
      failure = std::current_exception();
    }
  };
  {
    py::gil_scoped_release release;
    // The job, ctx and failure live on this stack: whatever happens here, the worker has finished
    // with them before this scope ends (cancelled first if the wait did not end normally).
    struct Borrowed {
      Worker* worker;
      PollingContext& ctx;
      bool running = false;
      ~Borrowed() {
        if (running) {
          ctx.request_cancel();
          while (!worker->wait_for(std::chrono::milliseconds(50))) {
          }
        }
        return_worker(worker);
      }
    } borrowed{borrow_worker(), ctx};
    borrowed.worker->start(job, threads);
    borrowed.running = true;
    while (!borrowed.worker->wait_for(std::chrono::milliseconds(50))) {
      py::gil_scoped_acquire acquire;
      poll_once(ctx, progress, outcome);
    }
    borrowed.running = false;
  }
  if (outcome.interrupted) throw py::error_already_set();  // KeyboardInterrupt
  if (outcome.callback_error) std::rethrow_exception(outcome.callback_error);
  if (failure) {
    try {
      std::rethrow_exception(failure);
    } catch (const Cancelled&) {
      if (outcome.cancelled_by_callback) throw Cancelled();  // "cancelled" (the progress callback returned False)
      throw;
    }
  }
  if (!progress.is_none()) progress("done", 1.0);
}

}  // namespace surfrec::python
