#include "surfrec/batch/batch_runner.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <mutex>

#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"
#include "job_schedule.hpp"

namespace surfrec::batch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::uint64_t kDefaultFrameEstimate = std::uint64_t{256} << 20;  // no frame measured

// Memory one frame needs at its peak, from a frame that ran alone: its own measured peak (the
// process's high-water mark during the frame, PeakKind::rss), or its accounted peak if that is
// larger: the reservations are upper bounds of what is touched, and each frame's memory_budget_mb
// (limit / frames at a time) must hold its reserved working set.
std::uint64_t estimate_frame_bytes(const FrameResult& measured) {
  const std::uint64_t bytes = std::max(measured.peak_bytes, measured.accounted_bytes);
  return bytes > 0 ? bytes : kDefaultFrameEstimate;
}

// Where the plan's per-job estimate came from (BatchPlan::estimate_source).
void note_estimate_source(BatchPlan& plan, const FrameResult* measured, bool nothing_to_run) {
  if (!measured) plan.estimate_source = nothing_to_run ? "none" : "default";
  else if (measured->accounted_bytes > measured->peak_bytes) plan.estimate_source = "accounted";
  else plan.estimate_source = peak_kind_name(measured->peak_kind);
  plan.estimate_frame = measured ? measured->number : 0;
}

}  // namespace

namespace detail {

void run_guarded(FrameResult& r, const Context& run_ctx, const std::function<FrameResult()>& work) {
  try {
    if (run_ctx.cancelled()) throw Cancelled();
    FrameResult done = work();
    done.number = r.number;
    r = std::move(done);
  } catch (const Cancelled&) {
    r.status = FrameResult::Status::cancelled;
    r.message = "cancelled";
  } catch (const std::bad_alloc&) {
    r.status = FrameResult::Status::failed;
    r.message = "out of memory";
  } catch (const std::exception& e) {
    r.status = FrameResult::Status::failed;
    r.message = e.what();
  }
}

void Reporter::operator()(const FrameResult& result) {
  std::lock_guard<std::mutex> lock(mutex_);
  ++finished_;
  if (on_frame_) on_frame_(result, finished_, total_);
}

std::vector<std::size_t> skip_current_jobs(std::vector<FrameResult>& results, bool force,
                                           const std::function<bool(std::size_t)>& is_current,
                                           const std::function<void(const FrameResult&)>& report) {
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < results.size(); ++i) {
    FrameResult& r = results[i];
    if (!force && is_current(i)) {
      take_sidecar_metrics(r);
      r.status = FrameResult::Status::skipped;
      report(r);
    } else {
      r.status = FrameResult::Status::cancelled;  // until it runs
      r.message = "not started (cancelled)";
      todo.push_back(i);
    }
  }
  return todo;
}

void take_sidecar_metrics(FrameResult& r) {
  try {
    const FrameResult previous = read_sidecar(sidecar_path_for(r.mesh));
    r.stats = previous.stats;
    r.seconds = previous.seconds;
    r.peak_bytes = previous.peak_bytes;
    r.peak_kind = previous.peak_kind;
    r.accounted_bytes = previous.accounted_bytes;
  } catch (const Error&) {
  }
}

void remove_stale_temporaries(const std::vector<fs::path>& outputs) {
  std::vector<fs::path> folders;
  std::vector<std::string> prefixes;
  for (const auto& mesh : outputs) {
    if (std::find(folders.begin(), folders.end(), mesh.parent_path()) == folders.end())
      folders.push_back(mesh.parent_path());
    prefixes.push_back(io::display(mesh.stem().filename()));
  }
  std::sort(prefixes.begin(), prefixes.end());
  std::error_code ec;
  for (const auto& folder : folders)
    for (const auto& entry : fs::directory_iterator(folder.empty() ? fs::path(".") : folder, ec)) {
      const std::string name = io::display(entry.path().filename());
      const auto tmp = name.find(".tmp-");
      if (tmp == std::string::npos) continue;
      const std::string stem = name.substr(0, name.find('.'));
      if (std::binary_search(prefixes.begin(), prefixes.end(), stem)) fs::remove(entry.path(), ec);
    }
}

BatchPlan run_jobs(const std::vector<std::size_t>& todo, const std::vector<FrameResult>& results, int threads,
                   std::uint64_t limit, const WorkerFactory& make_worker,
                   const std::function<void(BatchPlan&)>& before_start, Context& ctx) {
  // The first job runs alone with all threads and the whole limit; its own peak (the process's
  // high-water mark during the job) is the per-job estimate. If it fails, the next one runs
  // alone, until one succeeds.
  std::size_t next = 0;
  const FrameResult* measured = nullptr;
  if (!todo.empty()) {
    omp_set_num_threads(threads);
    const JobRun alone = make_worker(limit);
    while (next < todo.size() && !ctx.cancelled()) {
      const std::size_t i = todo[next++];
      alone(i, PeakKind::rss);
      if (results[i].status == FrameResult::Status::done) {
        measured = &results[i];
        break;
      }
    }
  }
  const std::uint64_t estimate = measured ? estimate_frame_bytes(*measured) : kDefaultFrameEstimate;
  BatchPlan plan = plan_frames(threads, todo.size() - next, limit, todo.empty() ? 0 : estimate);
  note_estimate_source(plan, measured, todo.empty());
  if (before_start && !todo.empty()) before_start(plan);

  if (next < todo.size() && !ctx.cancelled()) {
    std::atomic<std::size_t> cursor{next};
    const int outer = plan.concurrent_frames, inner = plan.threads_per_frame;
    // One job at a time: the process's high-water mark is that job's; otherwise it is shared.
    const PeakKind peak = outer == 1 ? PeakKind::rss : PeakKind::accounted;
    const int saved_levels = omp_get_max_active_levels();
    omp_set_max_active_levels(inner > 1 ? 2 : 1);
#pragma omp parallel num_threads(outer)
    {
      omp_set_num_threads(inner);
      const JobRun worker = make_worker(plan.frame_budget_bytes);  // searches keep per-frame state
      for (std::size_t k = cursor++; k < todo.size(); k = cursor++) worker(todo[k], peak);
    }
    omp_set_max_active_levels(saved_levels);
  }
  omp_set_num_threads(threads);
  plan.process_peak_rss_bytes = process_peak_rss_bytes();
  return plan;
}

}  // namespace detail

BatchPlan plan_frames(int threads, std::size_t remaining, std::uint64_t memory_limit_bytes,
                      std::uint64_t frame_estimate_bytes) {
  BatchPlan plan;
  plan.threads = std::max(1, threads);
  plan.memory_limit_bytes = memory_limit_bytes;
  plan.frame_estimate_bytes = frame_estimate_bytes;
  const double need = plan_headroom * static_cast<double>(std::max<std::uint64_t>(frame_estimate_bytes, 1));
  const double fit = std::floor(static_cast<double>(memory_limit_bytes) / need);
  const auto cap = static_cast<std::size_t>(plan.threads);
  const std::size_t by_memory = fit >= static_cast<double>(cap) ? cap : static_cast<std::size_t>(fit);
  const std::size_t frames = std::max<std::size_t>(1, std::min({cap, remaining, by_memory}));
  plan.concurrent_frames = static_cast<int>(frames);
  plan.threads_per_frame = std::max(1, plan.threads / plan.concurrent_frames);
  plan.frame_budget_bytes = memory_limit_bytes / frames;
  return plan;
}

json plan_json(const BatchPlan& plan) {
  return {{"threads", plan.threads},
          {"concurrent_frames", plan.concurrent_frames},
          {"threads_per_frame", plan.threads_per_frame},
          {"memory_limit_bytes", plan.memory_limit_bytes},
          {"frame_estimate_bytes", plan.frame_estimate_bytes},
          {"estimate_source", plan.estimate_source},
          {"estimate_frame", plan.estimate_frame},
          {"headroom", plan_headroom},
          {"frame_budget_bytes", plan.frame_budget_bytes},
          {"config_sets_budget", plan.config_sets_budget}};
}

std::vector<FrameResult> run_batch(const std::vector<io::FrameFile>& frames, const json& config,
                                   const BatchOptions& options, Context& ctx, const FrameCallback& on_frame,
                                   BatchPlan* plan_out) {
  const config::Settings checked = config::build_settings(config);  // fail early on a bad config
  const std::string hash = config::config_hash(checked.effective);
  const std::string format = checked.output.format;
  if (!options.output_dir.empty()) {
    std::error_code ec;
    fs::create_directories(options.output_dir, ec);
    if (!fs::is_directory(options.output_dir)) throw IoError(options.output_dir, "cannot create the output folder");
  }

  const int threads = options.threads > 0 ? options.threads : std::max(1, omp_get_num_procs());
  const std::uint64_t limit =
      options.memory_limit_bytes > 0 ? options.memory_limit_bytes : platform::default_memory_budget_bytes();
  // memory_budget_mb > 0 in the configuration is the user's; otherwise each frame gets its share of the limit.
  const auto configured_budget = checked.effective.find("memory_budget_mb");
  const bool config_sets_budget = configured_budget != checked.effective.end() && configured_budget->is_number() &&
                                  configured_budget->get<double>() > 0;
  auto config_with_budget = [&](std::uint64_t frame_budget) {
    json cfg = checked.effective;
    if (!config_sets_budget) cfg["memory_budget_mb"] = static_cast<double>(frame_budget) / (1024.0 * 1024.0);
    return cfg;
  };

  std::vector<FrameResult> results(frames.size());
  std::vector<fs::path> outputs;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    FrameResult& r = results[i];
    r.number = frames[i].number;
    r.input = frames[i].path;
    r.mesh = mesh_path_for(frames[i].path, options.output_dir, hash, format);
    outputs.push_back(r.mesh);
  }
  // Temporary files of an earlier run that was killed mid-write ("<mesh>.tmp-<n>") are removed.
  detail::remove_stale_temporaries(outputs);
  detail::Reporter report(on_frame, frames.size());
  const std::vector<std::size_t> todo = detail::skip_current_jobs(
      results, options.force, [&](std::size_t i) { return output_is_current(results[i].input, results[i].mesh, hash); },
      std::ref(report));

  // A worker: its own components (searches keep per-frame state); one frame never throws.
  auto make_worker = [&](std::uint64_t frame_budget) -> detail::JobRun {
    auto reconstructor = std::make_shared<recon::Reconstructor>(config_with_budget(frame_budget));
    return [&, reconstructor](std::size_t i, PeakKind peak) {
      FrameResult& r = results[i];
      detail::JobContext frame_ctx(ctx);
      detail::run_guarded(r, ctx, [&] {
        const Frame frame = reconstruct_frame(r.input, *reconstructor, frame_ctx, peak, false, /*more_frames=*/true);
        return write_frame(frame, r.mesh, *reconstructor, frame_ctx);
      });
      report(r);
    };
  };
  auto before_start = [&](BatchPlan& plan) {
    plan.config_sets_budget = config_sets_budget;
    if (config_sets_budget) plan.frame_budget_bytes = checked.pipeline.params.memory_budget_bytes;
    if (options.on_plan) options.on_plan(plan);
  };
  const BatchPlan plan = detail::run_jobs(todo, results, threads, limit, make_worker, before_start, ctx);
  if (plan_out) *plan_out = plan;
  for (std::size_t i : todo)
    if (results[i].message == "not started (cancelled)") report(results[i]);
  return results;
}

void write_summary(const std::vector<FrameResult>& results, const fs::path& stem, const json& extra) {
  json rows = json::array();
  std::size_t counts[4] = {0, 0, 0, 0};
  for (const auto& r : results) {
    rows.push_back(metrics_json(r));
    ++counts[static_cast<int>(r.status)];
  }
  json summary = extra;
  summary["frames"] = rows;
  summary["done"] = counts[0];
  summary["skipped"] = counts[1];
  summary["failed"] = counts[2];
  summary["cancelled"] = counts[3];
  const fs::path json_path = fs::path(stem).concat(".json"), csv_path = fs::path(stem).concat(".csv");
  io::write_atomically(json_path, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << summary.dump(2) << '\n';
    if (!out) throw IoError(json_path, "write failed");
  });
  io::write_atomically(csv_path, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << "frame,status,particles,vertices,triangles,seconds,peak_bytes,peak_kind,working_peak_bytes,input,output,"
           "message\n";
    auto quoted = [](const std::string& s) {
      std::string q;
      q.reserve(s.size() + 2);
      q.push_back('"');
      for (char c : s) {
        if (c == '"') q.push_back('"');
        q.push_back(c);
      }
      q.push_back('"');
      return q;
    };
    for (const auto& r : results)
      out << r.number << ',' << status_name(r.status) << ',' << r.stats.particles << ',' << r.stats.vertices << ','
          << r.stats.triangles << ',' << r.seconds << ',' << r.peak_bytes << ',' << peak_kind_name(r.peak_kind) << ','
          << r.stats.working_peak_bytes << ',' << quoted(io::display(r.input)) << ',' << quoted(io::display(r.mesh))
          << ',' << quoted(r.message) << '\n';
    if (!out) throw IoError(csv_path, "write failed");
  });
}

std::vector<FrameResult> collect_results(const std::vector<io::FrameFile>& frames, const fs::path& output_dir,
                                         const std::string& config_hash, const std::string& format) {
  std::vector<FrameResult> results;
  for (const auto& f : frames) {
    FrameResult r;
    r.number = f.number;
    r.input = f.path;
    r.mesh = mesh_path_for(f.path, output_dir, config_hash, format);
    if (output_is_current(f.path, r.mesh, config_hash)) {
      try {
        FrameResult s = read_sidecar(sidecar_path_for(r.mesh));
        r.stats = s.stats;
        r.seconds = s.seconds;
        r.peak_bytes = s.peak_bytes;
        r.peak_kind = s.peak_kind;
        r.accounted_bytes = s.accounted_bytes;
        r.status = FrameResult::Status::done;
      } catch (const Error& e) {
        r.message = e.what();
      }
    } else {
      r.message = "no current mesh (not run yet, or failed)";
    }
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace surfrec::batch
