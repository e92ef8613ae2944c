// `surfrec frames`, `surfrec batch` and `surfrec summarize`: whole simulations.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>

#include "cli_common.hpp"
#include "commands.hpp"
#include "console_progress.hpp"
#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::cli {

namespace fs = std::filesystem;
using batch::FrameResult;

namespace {

struct BatchCliOptions {
  std::string config_path, folder, pattern, frames, output_dir, summary;
  std::vector<std::string> overrides;
  int threads = 0;
  bool force = false, quiet = false;
  double memory_mb = 0;
};

// `peak RAM` is each frame's own peak; the column after it says which figure it is.
void print_summary_table(const std::vector<FrameResult>& results) {
  std::printf("\n%7s  %-9s %9s %9s %10s %8s %10s %-9s  %s\n", "frame", "status", "particles", "vertices", "triangles",
              "seconds", "peak RAM", "(kind)", "mesh / error");
  bool rss = false, accounted = false, process = false;
  for (const auto& r : results) {
    const bool ok = r.status == FrameResult::Status::done || r.status == FrameResult::Status::skipped;
    const bool peak = r.peak_kind != batch::PeakKind::none;
    rss = rss || r.peak_kind == batch::PeakKind::rss;
    accounted = accounted || r.peak_kind == batch::PeakKind::accounted;
    process = process || r.peak_kind == batch::PeakKind::process;
    std::printf("%7lld  %-9s %9zu %9zu %10zu %8.2f %10s %-9s  %s\n", r.number, batch::status_name(r.status),
                r.stats.particles, r.stats.vertices, r.stats.triangles, r.seconds,
                peak ? megabytes(r.peak_bytes).c_str() : "-", peak ? batch::peak_kind_name(r.peak_kind) : "",
                ok ? io::display(r.mesh.filename()).c_str() : r.message.c_str());
  }
  if (rss) std::printf("rss: the process's resident-memory peak during the frame (it ran alone), baseline included\n");
  if (accounted)
    std::printf("accounted: the frame's working-set peak + its particles + its mesh (frames ran concurrently)\n");
  if (process) std::printf("process: the process's peak when the frame ended (an older sidecar)\n");
}

std::string plan_text(const batch::BatchPlan& plan, bool limit_given) {
  char text[512];
  const std::string estimate =
      plan.estimate_source == "default" ? megabytes(plan.frame_estimate_bytes) + " assumed (no frame succeeded alone)"
                                        : megabytes(plan.frame_estimate_bytes) + " measured on frame " +
                                              std::to_string(plan.estimate_frame) + " (" + plan.estimate_source + ")";
  std::snprintf(text, sizeof text,
                "%d frame%s at a time x %d thread%s per frame; per-frame estimate %s, +%.0f %% headroom; memory limit "
                "%s%s; memory_budget_mb per frame %s%s",
                plan.concurrent_frames, plan.concurrent_frames == 1 ? "" : "s", plan.threads_per_frame,
                plan.threads_per_frame == 1 ? "" : "s", estimate.c_str(), (batch::plan_headroom - 1) * 100,
                megabytes(plan.memory_limit_bytes).c_str(),
                limit_given ? " (--memory)" : " (default: 80 % of RAM or of the Slurm job)",
                megabytes(plan.frame_budget_bytes).c_str(), plan.config_sets_budget ? " (from the configuration)" : "");
  return text;
}

int run_batch_command(const BatchCliOptions& o) {
  nlohmann::json raw;
  const config::Settings settings = load_settings(o.config_path, o.overrides, &raw);
  const io::FrameSequence seq = io::find_frame_sequence(o.folder, o.pattern);
  const auto frames = io::select_frames(seq.frames, o.frames);
  if (frames.empty())
    throw InvalidInput("no frames of " + seq.pattern + " in " + io::display(o.folder) + " match --frames " + o.frames +
                       " (present: " + io::describe_frame_numbers(seq.frames) + ")");
  if (!seq.gaps.empty() && !o.quiet)
    std::fprintf(stderr, "note: %zu frame numbers missing in the sequence (first: %lld)\n", seq.gaps.size(), seq.gaps[0]);
  for (const auto& other : seq.other_patterns)
    if (!o.quiet) std::fprintf(stderr, "note: also found %s; using %s\n", other.c_str(), seq.pattern.c_str());

  batch::BatchOptions options;
  options.output_dir = o.output_dir;
  options.threads = o.threads;
  options.force = o.force;
  options.memory_limit_bytes = static_cast<std::uint64_t>(o.memory_mb * 1024 * 1024);

  FileProgress progress(platform::stdout_is_terminal(), o.quiet);
  options.on_plan = [&](const batch::BatchPlan& plan) {
    progress.print_line("plan        " + plan_text(plan, o.memory_mb > 0));
  };
  Context ctx;
  cancel_on_interrupt(ctx);
  const auto start = std::chrono::steady_clock::now();
  auto on_frame = [&](const FrameResult& r, std::size_t finished, std::size_t total) { progress(r, finished, total); };
  batch::BatchPlan plan;
  const auto results = batch::run_batch(frames, raw, options, ctx, on_frame, &plan);
  progress.finish();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  const std::string hash = config::config_hash(settings.effective);
  const fs::path out_dir = o.output_dir.empty() ? fs::path(o.folder) : fs::path(o.output_dir);
  const fs::path stem = o.summary.empty() ? out_dir / ("surfrec_batch_" + hash) : fs::path(o.summary);
  std::size_t done = 0;
  for (const auto& r : results) done += r.status == FrameResult::Status::done;
  const nlohmann::json extra = {{"config_hash", hash},
                                {"folder", io::display(fs::absolute(o.folder))},
                                {"pattern", seq.pattern},
                                {"threads", plan.threads},
                                {"concurrent_frames", plan.concurrent_frames},
                                {"threads_per_frame", plan.threads_per_frame},
                                {"plan", batch::plan_json(plan)},
                                {"process_peak_rss_bytes", plan.process_peak_rss_bytes},
                                {"seconds", elapsed},
                                {"frames_per_second", elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0}};
  batch::write_summary(results, stem, extra);
  if (!o.quiet) {
    print_summary_table(results);
    std::size_t counts[4] = {0, 0, 0, 0};
    for (const auto& r : results) ++counts[static_cast<int>(r.status)];
    std::printf("\n%zu frames: %zu done, %zu skipped (current), %zu failed%s in %.2f s\n", results.size(), counts[0],
                counts[1], counts[2], counts[3] ? ", cancelled" : "", elapsed);
    if (counts[0] + counts[2] > 0) std::printf("plan        %s\n", plan_text(plan, o.memory_mb > 0).c_str());
    std::printf("process     peak RAM %s\nsummary     %s.json, .csv\n", megabytes(plan.process_peak_rss_bytes).c_str(),
                io::display(stem).c_str());
  }
  return exit_code(results);
}

}  // namespace

Run add_batch_command(CLI::App& app) {
  auto o = std::make_shared<BatchCliOptions>();
  CLI::App* cmd = app.add_subcommand("batch", "Reconstruct every frame of a folder, frames in parallel; resumable");
  cmd->add_option("config", o->config_path, "JSON parameter file (defaults when omitted)");
  cmd->add_option("--folder,-f", o->folder, "simulation folder")->required();
  cmd->add_option("--pattern", o->pattern, "frame file pattern with {} for the number (default: detected)");
  cmd->add_option("--frames", o->frames, "frame range A:B[:S] or a single frame N (default: all)");
  cmd->add_option("--output-dir,-o", o->output_dir, "folder for the meshes (default: next to the frames)");
  cmd->add_option("--threads,-t", o->threads, "total threads (default: all hardware threads)")->check(CLI::Range(1, 4096));
  cmd->add_option("--memory,--memory-budget", o->memory_mb,
                  "memory limit in MB for all concurrent frames; decides frames at a time (default or 0: 80% of the "
                  "RAM or of the Slurm job)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--summary", o->summary, "summary file stem (default: OUTPUT/surfrec_batch_<hash>)");
  cmd->add_option("--set,-s", o->overrides, "override a config value")->allow_extra_args(false);
  cmd->add_flag("--force", o->force, "redo frames whose output is current");
  cmd->add_flag("--quiet,-q", o->quiet, "print only errors");
  return [o] { return run_batch_command(*o); };
}

Run add_frames_command(CLI::App& app) {
  auto folder = std::make_shared<std::string>();
  auto pattern = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand("frames", "List the frame sequence found in a folder");
  cmd->add_option("folder", *folder, "simulation folder")->required();
  cmd->add_option("--pattern", *pattern, "frame file pattern with {} for the number");
  return [folder, pattern] {
    const io::FrameSequence seq = io::find_frame_sequence(*folder, *pattern);
    std::printf("folder    %s\npattern   %s\nframes    %zu (%s)\n", io::display(seq.folder).c_str(), seq.pattern.c_str(),
                seq.frames.size(), io::describe_frame_numbers(seq.frames).c_str());
    if (!seq.gaps.empty()) {
      std::printf("gaps      %zu missing:", seq.gaps.size());
      for (std::size_t i = 0; i < seq.gaps.size() && i < 20; ++i) std::printf(" %lld", seq.gaps[i]);
      std::printf(seq.gaps.size() > 20 ? " ...\n" : "\n");
    }
    for (const auto& other : seq.other_patterns) std::printf("also      %s\n", other.c_str());
    for (const auto& f : seq.frames) std::printf("%8lld  %s\n", f.number, io::display(f.path.filename()).c_str());
    return 0;
  };
}

Run add_summarize_command(CLI::App& app) {
  auto o = std::make_shared<BatchCliOptions>();
  CLI::App* cmd = app.add_subcommand("summarize", "Merge the per-frame metrics (sidecars) of a batch or cluster job");
  cmd->add_option("config", o->config_path, "the JSON parameter file the frames were made with");
  cmd->add_option("--folder,-f", o->folder, "simulation folder")->required();
  cmd->add_option("--pattern", o->pattern, "frame file pattern with {} for the number");
  cmd->add_option("--frames", o->frames, "frame range A:B[:S]");
  cmd->add_option("--output-dir,-o", o->output_dir, "folder of the meshes (default: next to the frames)");
  cmd->add_option("--summary", o->summary, "summary file stem (default: OUTPUT/surfrec_summary_<hash>)");
  cmd->add_option("--set,-s", o->overrides, "override a config value")->allow_extra_args(false);
  return [o] {
    const config::Settings settings = load_settings(o->config_path, o->overrides);
    const io::FrameSequence seq = io::find_frame_sequence(o->folder, o->pattern);
    const auto frames = io::select_frames(seq.frames, o->frames);
    const std::string hash = config::config_hash(settings.effective);
    const auto results = batch::collect_results(frames, o->output_dir, hash, settings.output.format);
    const fs::path out_dir = o->output_dir.empty() ? fs::path(o->folder) : fs::path(o->output_dir);
    const fs::path stem = o->summary.empty() ? out_dir / ("surfrec_summary_" + hash) : fs::path(o->summary);
    batch::write_summary(results, stem, {{"config_hash", hash}, {"pattern", seq.pattern}});
    print_summary_table(results);
    std::size_t missing = 0;
    for (const auto& r : results) missing += r.status != FrameResult::Status::done;
    std::printf("\n%zu frames, %zu without a current mesh\nsummary     %s.json, .csv\n", results.size(), missing,
                io::display(stem).c_str());
    return missing == 0 ? 0 : 3;
  };
}

}  // namespace surfrec::cli
