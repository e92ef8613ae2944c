// `surfrec frame`: reconstruct one frame, write the mesh and a sidecar JSON, print the metrics.
#include <algorithm>
#include <omp.h>

#include <cstdio>
#include <iostream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "console_progress.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/volume_io.hpp"

namespace surfrec::cli {

namespace fs = std::filesystem;

namespace {

struct FrameOptions {
  std::string config_path;
  std::string input, folder, output, pattern;
  long long frame = -1;
  std::vector<std::string> overrides;
  bool json_output = false, quiet = false;
  int threads = 0;
};

int run_frame(const FrameOptions& o) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  std::vector<std::string> overrides = o.overrides;
  // A volume --output (.vdb) needs the level set kept: its extension becomes the output format.
  if (!o.output.empty() && io::is_volume_path(o.output))
    overrides.push_back("output.format=" + io::lower_extension(o.output).substr(1));
  recon::Reconstructor reconstructor(load_settings(o.config_path, overrides));
  const fs::path input = !o.input.empty() ? fs::path(o.input) : io::find_frame(o.folder, o.frame, o.pattern);
  fs::path output;
  if (!o.output.empty()) {
    output = o.output;
    if (io::lower_extension(output).empty()) throw IoError(output, "output needs an extension (.vtk or .ply)");
  } else {
    output = batch::mesh_path_for(input, "", reconstructor.config_hash(), reconstructor.settings().output.format);
  }
  // The metrics go beside the mesh as <mesh>.json: never over the configuration just read.
  if (std::error_code ec; !o.config_path.empty() && fs::equivalent(batch::sidecar_path_for(output), o.config_path, ec))
    throw IoError(output, "its metrics file " + io::display(batch::sidecar_path_for(output)) +
                              " would overwrite the configuration " + o.config_path + "; choose another mesh name");
  // Fail early on an unwritable extension, or a volume format that cannot write here.
  if (const io::VolumeFormat* volume = io::volume_formats().find(output))
    volume->check_available(output);
  else
    io::mesh_formats().for_path(output, true);

  ConsoleProgress progress(!o.quiet && !o.json_output && platform::stderr_is_terminal());
  cancel_on_interrupt(progress);
  batch::FrameResult result;
  {
    const batch::Frame frame = batch::reconstruct_frame(input, reconstructor, progress);
    result = batch::write_frame(frame, output, reconstructor, progress);
  }  // the frame's memory is released before the report
  progress.finish();
  for (const auto& w : progress.warnings()) result.stats.warnings.push_back(w);

  nlohmann::json metrics = batch::metrics_json(result);
  metrics["threads"] = omp_get_max_threads();
  if (o.json_output) {
    std::cout << metrics.dump() << std::endl;
    return 0;
  }
  if (o.quiet) return 0;
  const auto& s = result.stats;
  std::printf("input       %s\n", io::display(input).c_str());
  std::printf("particles   %zu\nvertices    %zu\ntriangles   %zu\n", s.particles, s.vertices, s.triangles);
  if (s.particle_filter.particles_in != s.particles)
    std::printf("filtered    %zu of %zu particles: %zu outside the box, %zu droplets\n",
                s.particle_filter.particles_in - s.particles, s.particle_filter.particles_in,
                s.particle_filter.particles_filtered_box, s.particle_filter.droplets);
  std::printf("peak RAM    %s (working set %s)\n", megabytes(s.peak_rss_bytes).c_str(),
              megabytes(s.working_peak_bytes).c_str());
  if (s.field_blocks > 0)
    std::printf("blocks      %zu reached, %zu proven inside, %zu proven outside, %zu evaluated (%.0f %% skipped)\n",
                s.field_blocks, s.proven_inside_blocks, s.proven_outside_blocks, s.grid_blocks,
                100.0 * static_cast<double>(s.field_blocks - std::min(s.grid_blocks, s.field_blocks)) /
                    static_cast<double>(s.field_blocks));
  std::printf("time        %.3f s on %d threads (", result.seconds, omp_get_max_threads());
  for (std::size_t i = 0; i < s.stages.size(); ++i)
    std::printf("%s%s %.3f", i ? ", " : "", s.stages[i].name.c_str(), s.stages[i].seconds);
  std::printf(")\n");
  for (const auto& st : s.stages)
    if (st.name.rfind("post:", 0) == 0)
      std::printf("%-11s %zu vertices, %zu triangles after it\n", st.name.c_str(), st.vertices, st.triangles);
  std::printf("mesh        %s\nmetrics     %s\n", io::display(output).c_str(),
              io::display(batch::sidecar_path_for(output)).c_str());
  for (const auto& w : s.warnings) std::printf("warning     %s\n", w.c_str());
  return 0;
}

}  // namespace

Run add_frame_command(CLI::App& app) {
  auto o = std::make_shared<FrameOptions>();
  CLI::App* cmd = app.add_subcommand("frame", "Reconstruct the surface of one frame");
  cmd->add_option("config", o->config_path, "JSON parameter file (defaults when omitted)");
  auto* input = cmd->add_option("--input,-i", o->input, "particle file");
  auto* folder = cmd->add_option("--folder,-f", o->folder, "simulation folder");
  auto* frame = cmd->add_option("--frame,-n", o->frame, "frame number in --folder");
  cmd->add_option("--pattern", o->pattern, "frame file pattern, e.g. ParticleData_Fluid_{}.bgeo (default: detected)");
  input->excludes(folder);
  folder->needs(frame);
  frame->needs(folder);
  cmd->add_option("--set,-s", o->overrides, "override a config value, e.g. --set kernel.type=wendland_c2")
      ->allow_extra_args(false);
  cmd->add_option("--output,-o", o->output, "mesh file to write (format by extension: .vtk, .ply, .vtp, .obj; .vdb writes the level set)");
  cmd->add_flag("--json", o->json_output, "print the metrics as one JSON object");
  cmd->add_flag("--quiet,-q", o->quiet, "print nothing on success");
  cmd->add_option("--threads,-t", o->threads, "OpenMP threads (default: all hardware threads)")->check(CLI::Range(1, 4096));
  return [o] {
    if (o->input.empty() && o->folder.empty()) throw InvalidInput("frame: give --input FILE or --folder DIR --frame N");
    return run_frame(*o);
  };
}

}  // namespace surfrec::cli
