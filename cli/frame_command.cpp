// `surfrec frame`: reconstruct one frame, write the mesh and a sidecar JSON, print the metrics.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "console_progress.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::cli {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct FrameOptions {
  std::string config_path;
  std::string input, folder, output;
  long long frame = -1;
  std::vector<std::string> overrides;
  bool json_output = false, quiet = false;
  int threads = 0;
};

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

std::string mesh_name(const fs::path& input, const std::string& hash, const std::string& format) {
  std::string stem = io::display(input.filename());
  const std::string ext = io::lower_extension(input);
  stem.resize(stem.size() - ext.size());
  return stem + "_surface_" + hash + "." + format;
}

int run_frame(const FrameOptions& o) {
  if (o.threads > 0) omp_set_num_threads(o.threads);
  json config = o.config_path.empty() ? config::default_config() : config::load_json_file(o.config_path);
  for (const auto& assignment : o.overrides) config::apply_override(config, assignment);
  config::Settings settings;
  try {
    settings = config::build_settings(config);
  } catch (const ConfigError& e) {
    throw ConfigError(e.pointer(), std::string(e.what()).substr(e.pointer().empty() ? 8 : e.pointer().size() + 2) +
                                       (o.config_path.empty() ? "" : " (in " + o.config_path + ")"));
  }

  fs::path input;
  if (!o.input.empty()) input = o.input;
  else input = io::find_frame(o.folder, o.frame);

  fs::path output;
  if (!o.output.empty()) {
    output = o.output;
    if (io::lower_extension(output).empty()) throw IoError(output, "output needs an extension (.vtk or .ply)");
  } else {
    output = input.parent_path() / mesh_name(input, config::config_hash(settings.effective), settings.output.format);
  }
  io::mesh_formats().for_path(output, true);  // fail early on an unwritable extension

  ConsoleProgress progress(!o.quiet && !o.json_output && platform::stderr_is_terminal());
  cancel_on_interrupt(progress);
  const auto start = std::chrono::steady_clock::now();
  progress.begin_stage("read", 0);
  const ParticleSet particles = io::read_particles(input);
  const double read_seconds = seconds_since(start);

  recon::Reconstruction result = recon::reconstruct_surface(particles, settings.pipeline, progress);
  auto& stats = result.stats;
  stats.stages.insert(stats.stages.begin(), {"read", read_seconds});

  progress.begin_stage("write", 0);
  const auto write_start = std::chrono::steady_clock::now();
  io::write_mesh(result.mesh, output, {settings.output.binary});
  stats.stages.push_back({"write", seconds_since(write_start)});
  stats.seconds = seconds_since(start);
  stats.peak_rss_bytes = platform::peak_rss_bytes();
  progress.finish();

  json metrics = {{"input", io::display(input)},
                  {"output", io::display(output)},
                  {"particles", stats.particles},
                  {"vertices", stats.vertices},
                  {"triangles", stats.triangles},
                  {"peak_rss_bytes", stats.peak_rss_bytes},
                  {"seconds", stats.seconds},
                  {"threads", omp_get_max_threads()},
                  {"grid_blocks", stats.grid_blocks},
                  {"grid_bytes", stats.grid_bytes}};
  json stages = json::object();
  for (const auto& s : stats.stages) stages[s.name] = s.seconds;
  metrics["stages"] = stages;
  std::vector<std::string> warnings = stats.warnings;
  for (const auto& w : progress.warnings()) warnings.push_back(w);
  metrics["warnings"] = warnings;

  const fs::path sidecar = fs::path(output).replace_extension(".json");
  const json side = {{"config", settings.effective}, {"metrics", metrics}, {"surfrec_version", "0.1.0"}};
  io::write_atomically(sidecar, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << side.dump(2) << '\n';
    if (!out) throw IoError(sidecar, "write failed (disk full?)");
  });

  if (o.json_output) {
    std::cout << metrics.dump() << std::endl;
    return 0;
  }
  if (o.quiet) return 0;
  std::printf("input       %s\n", io::display(input).c_str());
  std::printf("particles   %zu\nvertices    %zu\ntriangles   %zu\n", stats.particles, stats.vertices, stats.triangles);
  std::printf("peak RAM    %.1f MB\n", static_cast<double>(stats.peak_rss_bytes) / (1024.0 * 1024.0));
  std::printf("time        %.3f s on %d threads (", stats.seconds, omp_get_max_threads());
  for (std::size_t i = 0; i < stats.stages.size(); ++i)
    std::printf("%s%s %.3f", i ? ", " : "", stats.stages[i].name.c_str(), stats.stages[i].seconds);
  std::printf(")\nmesh        %s\nmetrics     %s\n", io::display(output).c_str(), io::display(sidecar).c_str());
  for (const auto& w : warnings) std::printf("warning     %s\n", w.c_str());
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
  input->excludes(folder);
  folder->needs(frame);
  frame->needs(folder);
  cmd->add_option("--set,-s", o->overrides, "override a config value, e.g. --set kernel.type=wendland_c2")
      ->allow_extra_args(false);
  cmd->add_option("--output,-o", o->output, "mesh file to write (format by extension: .vtk, .ply)");
  cmd->add_flag("--json", o->json_output, "print the metrics as one JSON object");
  cmd->add_flag("--quiet,-q", o->quiet, "print nothing on success");
  cmd->add_option("--threads,-t", o->threads, "OpenMP threads (default: all hardware threads)")->check(CLI::Range(1, 4096));
  return [o] {
    if (o->input.empty() && o->folder.empty()) throw InvalidInput("frame: give --input FILE or --folder DIR --frame N");
    return run_frame(*o);
  };
}

}  // namespace surfrec::cli
