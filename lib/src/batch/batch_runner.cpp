#include "surfrec/batch/batch_runner.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>

#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::batch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A frame's context: cancelled when the batch is; its progress is not reported per stage.
class FrameContext final : public Context {
 public:
  explicit FrameContext(const Context& batch) : batch_(batch) {}
  bool cancelled() const override { return batch_.cancelled() || Context::cancelled(); }

 private:
  const Context& batch_;
};

// Memory one frame needs at its peak, from a measured frame: particles and neighbour data,
// the level-set grid and the mesh, with headroom.
std::uint64_t estimate_frame_bytes(const recon::ReconstructionStats& s) {
  const std::uint64_t particles = s.particles * 200ull;
  const std::uint64_t mesh = s.vertices * 40ull + s.triangles * 24ull;
  return 2 * (particles + s.grid_bytes + mesh) + (16ull << 20);
}

void remove_stale_temporaries(const std::vector<io::FrameFile>& frames, const fs::path& output_dir,
                               const std::string& hash, const std::string& format) {
  std::vector<fs::path> folders;
  std::vector<std::string> prefixes;
  for (const auto& f : frames) {
    const fs::path mesh = mesh_path_for(f.path, output_dir, hash, format);
    if (std::find(folders.begin(), folders.end(), mesh.parent_path()) == folders.end())
      folders.push_back(mesh.parent_path());
    prefixes.push_back(io::display(mesh.stem().filename()));
  }
  std::sort(prefixes.begin(), prefixes.end());
  std::error_code ec;
  for (const auto& folder : folders)
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      const std::string name = io::display(entry.path().filename());
      const auto tmp = name.find(".tmp-");
      if (tmp == std::string::npos) continue;
      const std::string stem = name.substr(0, name.find('.'));
      if (std::binary_search(prefixes.begin(), prefixes.end(), stem)) fs::remove(entry.path(), ec);
    }
}

}  // namespace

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
  std::uint64_t budget = options.memory_budget_bytes;
  if (budget == 0) budget = std::max<std::uint64_t>(platform::physical_memory_bytes() / 10 * 8, 1ull << 30);

  std::vector<FrameResult> results(frames.size());
  std::vector<std::size_t> todo;
  // Temporary files of an earlier run that was killed mid-write ("<mesh>.tmp-<n>") are removed.
  remove_stale_temporaries(frames, options.output_dir, hash, format);
  std::size_t finished = 0;
  std::mutex report_mutex;
  auto report = [&](const FrameResult& r) {
    std::lock_guard<std::mutex> lock(report_mutex);
    ++finished;
    if (on_frame) on_frame(r, finished, frames.size());
  };
  for (std::size_t i = 0; i < frames.size(); ++i) {
    FrameResult& r = results[i];
    r.number = frames[i].number;
    r.input = frames[i].path;
    r.mesh = mesh_path_for(frames[i].path, options.output_dir, hash, format);
    if (!options.force && output_is_current(r.input, r.mesh, hash)) {
      try {
        FrameResult previous = read_sidecar(sidecar_path_for(r.mesh));
        r.stats = previous.stats;
        r.seconds = previous.seconds;
      } catch (const Error&) {
      }
      r.status = FrameResult::Status::skipped;
      report(r);
    } else {
      r.status = FrameResult::Status::cancelled;  // until it runs
      r.message = "not started (cancelled)";
      todo.push_back(i);
    }
  }

  // One frame: never throws; the error becomes the frame's result.
  auto run_one = [&](const config::Settings& settings, std::size_t i) {
    FrameResult& r = results[i];
    FrameContext frame_ctx(ctx);
    try {
      if (ctx.cancelled()) throw Cancelled();
      FrameResult done = reconstruct_frame_to_file(r.input, r.mesh, settings, frame_ctx);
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
    report(r);
  };

  BatchPlan plan;
  plan.threads = threads;
  std::size_t next = 0;
  if (!todo.empty()) {
    // First frame alone with all threads: it also tells how much memory a frame takes.
    omp_set_num_threads(threads);
    run_one(checked, todo[next++]);
    const FrameResult& first = results[todo[0]];
    const std::uint64_t per_frame =
        first.status == FrameResult::Status::done ? estimate_frame_bytes(first.stats) : (256ull << 20);
    const std::size_t remaining = todo.size() - next;
    const auto by_memory = static_cast<std::size_t>(std::max<std::uint64_t>(1, budget / per_frame));
    plan.concurrent_frames = static_cast<int>(std::max<std::size_t>(
        1, std::min({static_cast<std::size_t>(threads), remaining == 0 ? 1 : remaining, by_memory})));
    plan.threads_per_frame = std::max(1, threads / plan.concurrent_frames);
  }
  if (plan_out) *plan_out = plan;

  if (next < todo.size() && !ctx.cancelled()) {
    std::atomic<std::size_t> cursor{next};
    const int outer = plan.concurrent_frames, inner = plan.threads_per_frame;
    const int saved_levels = omp_get_max_active_levels();
    omp_set_max_active_levels(inner > 1 ? 2 : 1);
#pragma omp parallel num_threads(outer)
    {
      omp_set_num_threads(inner);
      // Each worker has its own components: searches keep per-frame state.
      config::Settings settings = config::build_settings(checked.effective);
      for (std::size_t k = cursor++; k < todo.size(); k = cursor++) run_one(settings, todo[k]);
    }
    omp_set_max_active_levels(saved_levels);
  }
  omp_set_num_threads(threads);
  for (std::size_t k = std::min(next, todo.size()); k < todo.size(); ++k)
    if (results[todo[k]].message == "not started (cancelled)") report(results[todo[k]]);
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
    out << "frame,status,particles,vertices,triangles,seconds,peak_rss_bytes,input,output,message\n";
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
          << r.stats.triangles << ',' << r.seconds << ',' << r.stats.peak_rss_bytes << ',' << quoted(io::display(r.input))
          << ',' << quoted(io::display(r.mesh)) << ',' << quoted(r.message) << '\n';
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
