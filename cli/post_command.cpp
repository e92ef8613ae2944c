// `surfrec post`: a configuration's postprocess steps on meshes that exist already, one file or a
// folder's sequence in parallel; resumable like `surfrec batch`.
#include <chrono>
#include <cstdio>

#include "cli_common.hpp"
#include "commands.hpp"
#include "console_progress.hpp"
#include "surfrec/batch/post_job.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::cli {

namespace fs = std::filesystem;
using batch::FrameResult;

namespace {

struct PostCliOptions {
  std::string config_path, input, folder, pattern, frames, output, output_dir, particles, summary;
  std::vector<std::string> overrides;
  int threads = 0;
  bool force = false, quiet = false;
  double memory_mb = 0;
};

// The folder's mesh sequence (--pattern, --frames) as jobs.
std::vector<batch::PostJob> folder_jobs(const PostCliOptions& o, const nlohmann::json& config,
                                        const config::Settings& settings) {
  const io::FrameSequence seq = batch::find_mesh_sequence(o.folder, o.pattern, batch::raw_mesh_hash(settings.effective));
  const auto meshes = io::select_frames(seq.frames, o.frames);
  if (meshes.empty())
    throw InvalidInput("no meshes of " + seq.pattern + " in " + io::display(o.folder) + " match --frames " + o.frames +
                       " (present: " + io::describe_frame_numbers(seq.frames) + ")");
  if (!o.quiet) {
    std::printf("meshes      %zu of %s (%s)\n", meshes.size(), seq.pattern.c_str(), io::describe_frame_numbers(meshes).c_str());
    for (const auto& other : seq.other_patterns) std::printf("also        %s (not used; see --pattern)\n", other.c_str());
  }
  return batch::post_jobs_for(meshes, o.output_dir, config, o.particles);
}

void print_post_table(const std::vector<FrameResult>& results) {
  std::printf("\n%7s  %-9s %9s %10s %8s %10s  %s\n", "frame", "status", "vertices", "triangles", "seconds", "peak RAM",
              "mesh / error");
  for (const auto& r : results) {
    const bool ok = r.status == FrameResult::Status::done || r.status == FrameResult::Status::skipped;
    std::printf("%7lld  %-9s %9zu %10zu %8.2f %10s  %s\n", r.number, batch::status_name(r.status), r.stats.vertices,
                r.stats.triangles, r.seconds, r.peak_kind != batch::PeakKind::none ? megabytes(r.peak_bytes).c_str() : "-",
                ok ? io::display(r.mesh.filename()).c_str() : r.message.c_str());
  }
  for (const auto& r : results)
    for (const auto& w : r.stats.warnings) std::printf("warning     frame %lld: %s\n", r.number, w.c_str());
}

void note_particle_source(const PostCliOptions& o, const config::Settings& settings) {
  const auto needing = batch::steps_needing_particles(settings);
  if (needing.empty() || o.quiet) return;
  std::string steps;
  for (const auto& s : needing) steps += (steps.empty() ? "" : ", ") + s;
  std::printf("particles   %s need%s the frame's particles: %s\n", steps.c_str(), needing.size() == 1 ? "s" : "",
              o.particles.empty() ? "the files each mesh's sidecar records" : o.particles.c_str());
}

batch::PostOptions post_options(const PostCliOptions& o) {
  batch::PostOptions options;
  options.threads = o.threads;
  options.force = o.force;
  options.memory_limit_bytes = static_cast<std::uint64_t>(o.memory_mb * 1024 * 1024);
  return options;
}

// --input: one mesh; a failure is an error (exit 1), a current output is reported as skipped.
int run_single(const PostCliOptions& o, const nlohmann::json& config, const config::Settings& settings) {
  const std::string hash = batch::post_config_hash(settings.effective);
  const fs::path output =
      o.output.empty() ? batch::post_path_for(o.input, o.output_dir, hash, settings.output.format) : fs::path(o.output);
  Context ctx;
  cancel_on_interrupt(ctx);
  const auto results = batch::run_post({batch::PostJob{0, o.input, output, o.particles, {}}}, config, post_options(o), ctx);
  const FrameResult& r = results[0];
  if (r.status == FrameResult::Status::failed) throw InvalidInput(r.message);
  if (r.status == FrameResult::Status::cancelled) throw Cancelled();
  if (o.quiet) return 0;
  std::printf("input       %s\noutput      %s (%s)\n", io::display(o.input).c_str(), io::display(output).c_str(),
              r.status == FrameResult::Status::skipped ? "current, skipped; --force redoes it" : "written");
  std::printf("mesh        %zu vertices, %zu triangles\ntime        %.3f s (", r.stats.vertices, r.stats.triangles, r.seconds);
  for (std::size_t i = 0; i < r.stats.stages.size(); ++i)
    std::printf("%s%s %.3f", i ? ", " : "", r.stats.stages[i].name.c_str(), r.stats.stages[i].seconds);
  std::printf(")\nmetrics     %s\n", io::display(batch::sidecar_path_for(output)).c_str());
  for (const auto& w : r.stats.warnings) std::printf("warning     %s\n", w.c_str());
  return 0;
}

// --folder: the sequence in parallel with progress, a summary table and files; exit 3 if one failed.
int run_folder(const PostCliOptions& o, const nlohmann::json& config, const config::Settings& settings) {
  const std::vector<batch::PostJob> jobs = folder_jobs(o, config, settings);
  batch::PostOptions options = post_options(o);
  FileProgress progress(platform::stdout_is_terminal(), o.quiet);
  options.on_plan = [&](const batch::BatchPlan& plan) {
    progress.print_line("plan        " + std::to_string(plan.concurrent_frames) +
                        (plan.concurrent_frames == 1 ? " mesh" : " meshes") + " at a time x " +
                        std::to_string(plan.threads_per_frame) + (plan.threads_per_frame == 1 ? " thread" : " threads") +
                        " each; per-mesh estimate " +
                        megabytes(plan.frame_estimate_bytes) + " (" + plan.estimate_source + ")");
  };
  Context ctx;
  cancel_on_interrupt(ctx);
  const auto start = std::chrono::steady_clock::now();
  batch::BatchPlan plan;
  const auto results = batch::run_post(
      jobs, config, options, ctx, [&](const FrameResult& r, std::size_t k, std::size_t n) { progress(r, k, n); }, &plan);
  progress.finish();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::string hash = batch::post_config_hash(settings.effective);
  const fs::path out_dir = o.output_dir.empty() ? fs::path(o.folder) : fs::path(o.output_dir);
  const fs::path stem = o.summary.empty() ? out_dir / ("surfrec_post_" + hash) : fs::path(o.summary);
  batch::write_summary(results, stem,
                       {{"post_hash", hash}, {"folder", io::display(fs::absolute(o.folder))}, {"seconds", elapsed},
                        {"plan", batch::plan_json(plan)}, {"post_steps", settings.effective["postprocess"]}});
  if (!o.quiet) {
    print_post_table(results);
    std::size_t counts[4] = {0, 0, 0, 0};
    for (const auto& r : results) ++counts[static_cast<int>(r.status)];
    std::printf("\n%zu mesh%s: %zu done, %zu skipped (current), %zu failed%s in %.2f s\nsummary     %s.json, .csv\n",
                results.size(), results.size() == 1 ? "" : "es", counts[0], counts[1], counts[2], counts[3] ? ", cancelled" : "", elapsed,
                io::display(stem).c_str());
  }
  return exit_code(results);
}

int run_post_command(const PostCliOptions& o) {
  nlohmann::json raw;
  const config::Settings settings = load_settings(o.config_path, o.overrides, &raw);
  if (settings.pipeline.post_steps.empty())
    throw InvalidInput("the configuration has no \"postprocess\" steps: nothing to do (add some, e.g. --set "
                       "'postprocess=[{\"type\":\"decimate\"}]')");
  note_particle_source(o, settings);
  return o.input.empty() ? run_folder(o, raw, settings) : run_single(o, raw, settings);
}

}  // namespace

Run add_post_command(CLI::App& app) {
  auto o = std::make_shared<PostCliOptions>();
  CLI::App* cmd = app.add_subcommand("post", "Run a configuration's postprocess steps on existing meshes; resumable");
  cmd->add_option("config", o->config_path,
                  "JSON parameter file with the \"postprocess\" steps (defaults and --set when omitted)");
  auto* input = cmd->add_option("--input,-i", o->input, "one mesh file (.vtk, .vtp, .ply, .obj)");
  auto* folder = cmd->add_option("--folder,-f", o->folder, "folder of a mesh sequence (see --pattern)");
  input->excludes(folder);
  cmd->add_option("--pattern", o->pattern,
                  "mesh file pattern with {} for the frame number (default: the raw meshes of the configuration's "
                  "hash, else the only surfrec mesh sequence in the folder)")
      ->needs(folder);
  cmd->add_option("--frames", o->frames, "frame range A:B[:S] or a single frame N (default: all)")->needs(folder);
  cmd->add_option("--output", o->output, "mesh file to write, with --input (format by extension)")->needs(input);
  cmd->add_option("--output-dir,-o", o->output_dir, "folder for the meshes (default: next to the inputs)");
  cmd->add_option("--particles,-p", o->particles,
                  "the frame's particle file (with --input) or the folder of the particle frames (with --folder), for "
                  "steps that read particles (default: the file each mesh's sidecar records)");
  cmd->add_option("--threads,-t", o->threads, "total threads (default: all hardware threads)")->check(CLI::Range(1, 4096));
  cmd->add_option("--memory", o->memory_mb, "memory limit in MB for all concurrent meshes (default: 80% of the RAM)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--summary", o->summary, "summary file stem, with --folder (default: OUTPUT/surfrec_post_<hash>)");
  cmd->add_option("--set,-s", o->overrides, "override a config value")->allow_extra_args(false);
  cmd->add_flag("--force", o->force, "redo meshes whose output is current");
  cmd->add_flag("--quiet,-q", o->quiet, "print only errors");
  return [o] {
    if (o->input.empty() && o->folder.empty()) throw InvalidInput("post: give --input MESH or --folder DIR");
    return run_post_command(*o);
  };
}

}  // namespace surfrec::cli
