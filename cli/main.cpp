// surfrec: command-line front end. Parses arguments, calls the library, prints results.
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "cli_common.hpp"
#include "commands.hpp"
#include "surfrec/components.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"

namespace {
// Huge pages make a frame's first touch of its memory cheaper (a quarter of a small frame's time)
// but round each allocator arena up to 2 MB pages: for a single frame read from a file under
// 4 MB (the shared datasets: up to 50k particles) that is 2 to 5 MB, a fifth of its peak memory.
bool small_frame_input(const CLI::App& frame) {
  const CLI::Option* input = frame.get_option("--input");
  if (input->count() == 0) return false;
  std::error_code ec;
  const auto size = std::filesystem::file_size(input->as<std::string>(), ec);
  return !ec && size < (std::uintmax_t{4} << 20);
}

// True if the frame's configuration has post steps: their passes over the mesh gain more from huge
// pages than the restart and the pages cost, small frame or not (damsmall 12 with
// configs/splashsurf_post.json: 0.22-0.24 s without, 0.18-0.21 s with them). A configuration
// that does not load counts as none; the command reports it after.
bool frame_post_processes(const CLI::App& frame) {
  try {
    const CLI::Option* config = frame.get_option("config");
    const CLI::Option* sets = frame.get_option("--set");
    const std::string path = config->count() > 0 ? config->as<std::string>() : std::string();
    // Read only a plain file here: a pipe or /dev/stdin would be empty when the command reads it.
    std::error_code ec;
    if (!path.empty() && !std::filesystem::is_regular_file(path, ec)) return false;
    surfrec::register_optional_components();  // the post steps' registry
    const auto overrides = sets->count() > 0 ? sets->as<std::vector<std::string>>() : std::vector<std::string>();
    return !surfrec::cli::load_settings(path, overrides).pipeline.post_steps.empty();
  } catch (...) {
    return false;
  }
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"surfrec: surface meshes from SPH particle simulations"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "surfrec 0.1.0");
  std::map<std::string, surfrec::cli::Run> runs;
  runs["info"] = surfrec::cli::add_info_command(app);
  runs["frame"] = surfrec::cli::add_frame_command(app);
  runs["generate"] = surfrec::cli::add_generate_command(app);
  runs["frames"] = surfrec::cli::add_frames_command(app);
  runs["batch"] = surfrec::cli::add_batch_command(app);
  runs["post"] = surfrec::cli::add_post_command(app);
  runs["slurm"] = surfrec::cli::add_slurm_command(app);
  runs["summarize"] = surfrec::cli::add_summarize_command(app);
  runs["config"] = surfrec::cli::add_config_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  // Reconstructions touch most of their memory once: restart with huge-page malloc (see platform.hpp),
  // except for one small frame without post steps, whose memory is then mostly the allocator's huge
  // pages themselves.
  // (The frame's configuration is only read for this when a restart is due: not in the restarted
  // process.)
  for (auto* sub : app.get_subcommands())
    if (surfrec::platform::tuned_allocator_restart_due() &&
        ((sub->get_name() == "frame" && (!small_frame_input(*sub) || frame_post_processes(*sub))) ||
         sub->get_name() == "batch" || sub->get_name() == "post"))
      surfrec::platform::restart_with_tuned_allocator(argv);
  try {
    surfrec::register_optional_components();
    for (auto* sub : app.get_subcommands()) return runs.at(sub->get_name())();
  } catch (const surfrec::Cancelled&) {
    std::cerr << "surfrec: cancelled\n";
    return 130;
  } catch (const surfrec::Error& e) {
    std::cerr << "surfrec: error: " << e.what() << '\n';
    return 1;
  } catch (const std::bad_alloc&) {
    std::cerr << "surfrec: error: out of memory\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "surfrec: internal error: " << e.what() << '\n';
    return 2;
  }
  return 0;
}
