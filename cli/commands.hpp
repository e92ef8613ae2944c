#pragma once
// The surfrec subcommands. Each registers its options on the CLI11 app and returns the
// function that runs it (exit code).

#include <functional>

#include <CLI/CLI.hpp>

namespace surfrec::cli {

using Run = std::function<int()>;

Run add_info_command(CLI::App& app);
Run add_frame_command(CLI::App& app);
Run add_generate_command(CLI::App& app);
Run add_batch_command(CLI::App& app);
Run add_post_command(CLI::App& app);
Run add_frames_command(CLI::App& app);
Run add_summarize_command(CLI::App& app);
Run add_slurm_command(CLI::App& app);
Run add_config_command(CLI::App& app);

}  // namespace surfrec::cli
