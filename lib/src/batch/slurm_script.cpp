#include "surfrec/batch/slurm_script.hpp"

#include <algorithm>
#include <sstream>

#include "surfrec/core/error.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::batch {

using nlohmann::json;

namespace {

// Quotes a value for bash (single quotes, embedded quotes escaped).
std::string sh(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}
// The scripts run under bash on the cluster, so paths are written with '/' even when the script is
// generated on Windows (where path / name inserts a backslash).
std::string script_path(const std::filesystem::path& p) {
  const auto u8 = p.generic_u8string();
  return std::string(u8.begin(), u8.end());
}
std::string sh(const std::filesystem::path& p) { return sh(script_path(p)); }

}  // namespace

ClusterSettings cluster_settings_from_json(const json& cluster) {
  ClusterSettings s;
  if (cluster.is_null()) return s;
  if (!cluster.is_object()) throw ConfigError("/cluster", "must be an object");
  const std::vector<std::string> keys = {"account", "partition",      "time",  "mem_per_cpu",     "cpus_per_task",
                                         "max_array_size", "shell", "modules", "extra_directives"};
  for (auto it = cluster.begin(); it != cluster.end(); ++it)
    if (std::find(keys.begin(), keys.end(), it.key()) == keys.end())
      throw ConfigError("/cluster/" + it.key(), "unknown key; valid: " + join_names(keys));
  auto text = [&](const char* key, std::string& out) {
    if (!cluster.contains(key)) return;
    if (!cluster[key].is_string()) throw ConfigError(std::string("/cluster/") + key, "must be a string");
    out = cluster[key].get<std::string>();
  };
  auto integer = [&](const char* key, int& out, int min) {
    if (!cluster.contains(key)) return;
    if (!cluster[key].is_number_integer() || cluster[key].get<long long>() < min || cluster[key].get<long long>() > 1 << 20)
      throw ConfigError(std::string("/cluster/") + key, "must be an integer of at least " + std::to_string(min));
    out = cluster[key].get<int>();
  };
  auto list = [&](const char* key, std::vector<std::string>& out) {
    if (!cluster.contains(key)) return;
    const json& v = cluster[key];
    if (!v.is_array() || !std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_string(); }))
      throw ConfigError(std::string("/cluster/") + key, "must be a list of strings");
    out = v.get<std::vector<std::string>>();
  };
  text("account", s.account);
  text("partition", s.partition);
  text("time", s.time);
  text("mem_per_cpu", s.mem_per_cpu);
  text("shell", s.shell);
  integer("cpus_per_task", s.cpus_per_task, 1);
  integer("max_array_size", s.max_array_size, 1);
  list("modules", s.modules);
  list("extra_directives", s.extra_directives);
  return s;
}

json to_json(const ClusterSettings& s) {
  return {{"account", s.account},     {"partition", s.partition},       {"time", s.time},
          {"mem_per_cpu", s.mem_per_cpu}, {"cpus_per_task", s.cpus_per_task}, {"max_array_size", s.max_array_size},
          {"shell", s.shell},         {"modules", s.modules},           {"extra_directives", s.extra_directives}};
}

SlurmScripts make_slurm_scripts(const SlurmJob& job) {
  if (job.frames.empty()) throw InvalidInput("slurm: no frames to process");
  SlurmScripts out;
  const auto n = static_cast<long long>(job.frames.size());
  long long per_task = std::max(1, job.frames_per_task);
  const long long max_tasks = std::max(1, job.cluster.max_array_size);
  if ((n + per_task - 1) / per_task > max_tasks) per_task = (n + max_tasks - 1) / max_tasks;
  const long long tasks = (n + per_task - 1) / per_task;
  out.tasks = static_cast<int>(tasks);
  out.frames_per_task = static_cast<int>(per_task);

  auto header = [&](std::ostringstream& s, const std::string& name, const std::string& output) {
    s << "#!" << job.cluster.shell << "\n";
    s << "#SBATCH --job-name=" << name << "\n";
    if (!job.cluster.account.empty()) s << "#SBATCH --account=" << job.cluster.account << "\n";
    s << "#SBATCH --partition=" << job.cluster.partition << "\n";
    s << "#SBATCH --time=" << job.cluster.time << "\n";
    s << "#SBATCH --mem-per-cpu=" << job.cluster.mem_per_cpu << "\n";
    s << "#SBATCH --output=" << script_path(job.log_dir / output) << "\n";
  };
  auto preamble = [&](std::ostringstream& s) {
    s << "set -euo pipefail\n";
    if (!job.cluster.modules.empty()) {
      std::string list;
      for (const auto& m : job.cluster.modules) list += (list.empty() ? "" : " ") + m;
      s << "if command -v module >/dev/null 2>&1; then\n  module load " << list
        << "\nelse\n  echo \"surfrec: no module command on $(hostname); not loading " << list << "\" >&2\nfi\n";
    }
    s << "SURFREC=" << sh(job.surfrec) << "\nCONFIG=" << sh(job.config) << "\nFOLDER=" << sh(job.folder)
      << "\nPATTERN=" << sh(job.pattern) << "\n";
    s << "OUTPUT_DIR=" << sh(job.output_dir.empty() ? job.folder : job.output_dir) << "\n";
  };

  std::ostringstream a;
  header(a, job.job_name, "surfrec_%A_%a.out");
  a << "#SBATCH --cpus-per-task=" << job.cluster.cpus_per_task << "\n";
  a << "#SBATCH --array=0-" << tasks - 1;
  if (job.max_parallel > 0) a << "%" << job.max_parallel;
  a << "\n";
  for (const auto& d : job.cluster.extra_directives) a << "#SBATCH " << d << "\n";
  a << "#\n# surfrec: " << n << " frames of " << script_path(job.folder / job.pattern) << ", " << per_task
    << " per array task.\n# Submit with:   sbatch THIS_SCRIPT\n# Then merge:    sbatch --dependency=afterok:<job id> "
       "--kill-on-invalid-dep=yes THE_SUMMARY_SCRIPT\n"
       "# Resubmitting redoes only the frames whose mesh is missing or out of date.\n\n";
  preamble(a);
  a << "FRAMES=(";
  for (long long k = 0; k < n; ++k) a << (k ? " " : "") << job.frames[static_cast<std::size_t>(k)];
  a << ")\nPER_TASK=" << per_task << "\n";
  a << "TASK=${SLURM_ARRAY_TASK_ID:?run this script with sbatch}\n"
       "FIRST=$((TASK * PER_TASK))\n"
       "LAST=$((FIRST + PER_TASK - 1))\n"
       "if [ \"$LAST\" -ge \"${#FRAMES[@]}\" ]; then LAST=$((${#FRAMES[@]} - 1)); fi\n"
       "echo \"task $TASK: frames ${FRAMES[$FIRST]} to ${FRAMES[$LAST]} on $(hostname) with "
       "${SLURM_CPUS_PER_TASK:-1} threads\"\n"
       "exec \"$SURFREC\" batch \"$CONFIG\" --folder \"$FOLDER\" --pattern \"$PATTERN\" \\\n"
       "  --frames \"${FRAMES[$FIRST]}:${FRAMES[$LAST]}:"
    << job.step
    << "\" --output-dir \"$OUTPUT_DIR\" \\\n"
       "  --threads \"${SLURM_CPUS_PER_TASK:-1}\" --summary \"$OUTPUT_DIR/surfrec_task_${SLURM_ARRAY_JOB_ID:-0}_${TASK}\"\n";
  out.array_script = a.str();

  std::ostringstream m;
  header(m, job.job_name + "_summary", "surfrec_summary_%j.out");
  m << "#SBATCH --cpus-per-task=1\n#\n# Merges the per-frame metrics of the array job into one summary.\n\n";
  preamble(m);
  m << "exec \"$SURFREC\" summarize \"$CONFIG\" --folder \"$FOLDER\" --pattern \"$PATTERN\" --frames \""
    << job.frames.front() << ":" << job.frames.back() << ":" << job.step << "\" --output-dir \"$OUTPUT_DIR\"\n";
  out.summary_script = m.str();
  return out;
}

}  // namespace surfrec::batch
