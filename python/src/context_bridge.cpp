#include "context_bridge.hpp"

#include <chrono>
#include <exception>
#include <future>
#include <thread>

#include <omp.h>

#include "surfrec/core/error.hpp"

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
  const auto [stage, fraction] = ctx.snapshot();
  try {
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

void run_with_progress(const std::function<void(PollingContext&)>& work, const py::object& progress, int threads) {
  PollingContext ctx;
  std::exception_ptr failure;
  std::promise<void> finished;
  std::future<void> done = finished.get_future();
  PollOutcome outcome;
  {
    py::gil_scoped_release release;
    std::thread worker([&] {
      if (threads > 0) omp_set_num_threads(threads);
      try {
        work(ctx);
      } catch (...) {
        failure = std::current_exception();
      }
      finished.set_value();
    });
    while (done.wait_for(std::chrono::milliseconds(50)) != std::future_status::ready) {
      py::gil_scoped_acquire acquire;
      poll_once(ctx, progress, outcome);
    }
    worker.join();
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
