// `surfrec slurm`: write (and optionally submit) an sbatch job array for a frame sequence.
#include <cstdio>
#include <fstream>

#include "cli_common.hpp"
#include "commands.hpp"
#include "surfrec/batch/slurm_script.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::cli {

namespace fs = std::filesystem;

namespace {

struct SlurmOptions {
  std::string config_path, folder, pattern, frames, output_dir;
  std::vector<std::string> overrides;
  int frames_per_task = 10, max_parallel = 0;
  bool submit = false;
  // Cluster overrides (empty / 0: from the config's "cluster" section or the defaults).
  std::string account, partition, time, mem_per_cpu;
  int cpus_per_task = 0, max_array_size = 0;
  std::vector<std::string> modules, directives;
  bool no_modules = false;
};

void write_text(const fs::path& path, const std::string& text) {
  io::write_atomically(path, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << text;
    if (!out) throw IoError(path, "write failed");
  });
}

// Submits a script with `sbatch --parsable` and returns the job id.
std::string submit(const std::string& options, const fs::path& script) {
  std::string out;
  const int rc = platform::run_command("sbatch --parsable " + options + "'" + io::display(script) + "'", out);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  if (rc != 0 || out.empty())
    throw InvalidInput("sbatch " + io::display(script.filename()) + " failed (exit " + std::to_string(rc) + "): " + out);
  return out.substr(0, out.find(';'));
}

std::string sanitized(std::string s) {
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_') c = '_';
  return s;
}

int run_slurm(const SlurmOptions& o) {
  nlohmann::json raw;
  const config::Settings settings = load_settings(o.config_path, o.overrides, &raw);
  const fs::path folder = fs::absolute(o.folder);
  const io::FrameSequence seq = io::find_frame_sequence(folder, o.pattern);
  const auto frames = io::select_frames(seq.frames, o.frames);
  if (frames.empty()) throw InvalidInput("no frames match --frames " + o.frames);

  batch::SlurmJob job;
  job.cluster = batch::cluster_settings_from_json(raw.value("cluster", nlohmann::json::object()));
  if (!o.account.empty()) job.cluster.account = o.account;
  if (!o.partition.empty()) job.cluster.partition = o.partition;
  if (!o.time.empty()) job.cluster.time = o.time;
  if (!o.mem_per_cpu.empty()) job.cluster.mem_per_cpu = o.mem_per_cpu;
  if (o.cpus_per_task > 0) job.cluster.cpus_per_task = o.cpus_per_task;
  if (o.max_array_size > 0) job.cluster.max_array_size = o.max_array_size;
  if (!o.modules.empty()) job.cluster.modules = o.modules;
  if (o.no_modules) job.cluster.modules.clear();
  for (const auto& d : o.directives) job.cluster.extra_directives.push_back(d);

  const std::string hash = config::config_hash(settings.effective);
  const std::string config_name =
      o.config_path.empty() ? "default" : sanitized(fs::path(o.config_path).stem().string());
  const std::string base = "surfrec_" + config_name + "_" + sanitized(folder.filename().string());
  const fs::path out_dir = o.output_dir.empty() ? folder : fs::absolute(o.output_dir);
  fs::create_directories(out_dir / "logs");

  // The job reads a frozen copy of the effective configuration, so later edits cannot change it.
  nlohmann::json frozen = settings.effective;
  frozen["cluster"] = batch::to_json(job.cluster);
  // Scripts and the frozen config go next to the frames, or into --output-dir when one is given.
  const fs::path script_dir = o.output_dir.empty() ? folder : out_dir;
  const fs::path config_copy = script_dir / (base + "_" + hash + ".json");
  write_text(config_copy, frozen.dump(2) + "\n");

  job.surfrec = platform::executable_path();
  if (job.surfrec.empty()) throw InvalidInput("cannot determine the path of the surfrec executable");
  job.config = config_copy;
  job.folder = folder;
  job.pattern = seq.pattern;
  for (const auto& f : frames) job.frames.push_back(f.number);
  job.step = 1;
  if (!o.frames.empty() && std::count(o.frames.begin(), o.frames.end(), ':') == 2)
    job.step = std::stoll(o.frames.substr(o.frames.rfind(':') + 1));
  job.frames_per_task = o.frames_per_task;
  job.max_parallel = o.max_parallel;
  job.output_dir = out_dir;
  job.log_dir = out_dir / "logs";
  job.job_name = sanitized("surfrec_" + config_name);
  const batch::SlurmScripts scripts = batch::make_slurm_scripts(job);

  const fs::path array_path = script_dir / (base + ".sbatch"), summary_path = script_dir / (base + "_summary.sbatch");
  write_text(array_path, scripts.array_script);
  write_text(summary_path, scripts.summary_script);
  fs::permissions(array_path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  std::printf("script      %s\nsummary     %s\nconfig      %s\nframes      %zu in %d array tasks of up to %d\n",
              io::display(array_path).c_str(), io::display(summary_path).c_str(), io::display(config_copy).c_str(),
              job.frames.size(), scripts.tasks, scripts.frames_per_task);
  if (!o.submit) {
    std::printf("submit with: sbatch %s\n", io::display(array_path).c_str());
    return 0;
  }
  const std::string array_id = submit("", array_path);
  std::printf("array job   %s\n", array_id.c_str());
  const std::string summary_id = submit("--dependency=afterok:" + array_id + " --kill-on-invalid-dep=yes ", summary_path);
  std::printf("summary job %s\n", summary_id.c_str());
  return 0;
}

}  // namespace

Run add_slurm_command(CLI::App& app) {
  auto o = std::make_shared<SlurmOptions>();
  CLI::App* cmd = app.add_subcommand("slurm", "Write an sbatch job-array script for all frames (and submit it)");
  cmd->add_option("config", o->config_path, "JSON parameter file; its \"cluster\" section sets the job");
  cmd->add_option("--folder,-f", o->folder, "simulation folder")->required();
  cmd->add_option("--pattern", o->pattern, "frame file pattern with {} for the number");
  cmd->add_option("--frames", o->frames, "frame range A:B[:S] (default: all)");
  cmd->add_option("--frames-per-task", o->frames_per_task, "frames per array task")->capture_default_str()->check(CLI::Range(1, 1000000));
  cmd->add_option("--max-parallel", o->max_parallel, "at most P array tasks at once (%P)")->check(CLI::Range(0, 1000000));
  cmd->add_option("--output-dir,-o", o->output_dir, "folder for meshes and logs (default: the frames' folder)");
  cmd->add_option("--account,-A", o->account, "cluster project");
  cmd->add_option("--partition,-p", o->partition, "partition (default c23ms)");
  cmd->add_option("--time", o->time, "time limit per array task (default 01:00:00)");
  cmd->add_option("--mem-per-cpu", o->mem_per_cpu, "memory per CPU (default 3900M)");
  cmd->add_option("--cpus-per-task,-c", o->cpus_per_task, "CPUs per array task = surfrec threads (default 8)");
  cmd->add_option("--max-array-size", o->max_array_size, "the cluster's MaxArraySize (default 1001)");
  cmd->add_option("--module", o->modules, "module to load (repeatable; replaces the config's list)");
  cmd->add_flag("--no-modules", o->no_modules, "load no modules");
  cmd->add_option("--directive", o->directives, "extra #SBATCH option, e.g. --directive=--mail-type=FAIL");
  cmd->add_option("--set,-s", o->overrides, "override a config value")->allow_extra_args(false);
  cmd->add_flag("--submit", o->submit, "submit with sbatch and print the job ids");
  return [o] { return run_slurm(*o); };
}

}  // namespace surfrec::cli
