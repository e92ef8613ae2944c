#include "surfrec/batch/post_job.hpp"

#include <omp.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>

#include "../core/stopwatch.hpp"
#include "job_schedule.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/levelset/density.hpp"

namespace surfrec::batch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using surfrec::detail::seconds_since;

// True if `stem` ends with `marker` and eight hex digits.
bool ends_with_hash(const std::string& stem, const std::string& marker) {
  if (stem.size() < marker.size() + 8) return false;
  const std::string tail = stem.substr(stem.size() - 8);
  return stem.compare(stem.size() - 8 - marker.size(), marker.size(), marker) == 0 &&
         std::all_of(tail.begin(), tail.end(), [](unsigned char c) { return std::isxdigit(c); });
}

bool readable_mesh_extension(const std::string& ext) {
  if (ext.empty()) return false;
  try {
    io::mesh_formats().for_path(fs::path("mesh" + ext), false);
    return true;
  } catch (const IoError&) {
    return false;
  }
}

// A mesh file name read as a frame: its pattern ("{}" for the number) and, for surfrec's raw
// meshes, the configuration hash.
struct MeshName {
  std::string pattern, hash;
  long long number = 0;
};

std::optional<MeshName> mesh_frame_name(const std::string& name) {
  const std::string ext = io::lower_extension(fs::path(name));
  if (name.find(".tmp-") != std::string::npos || !readable_mesh_extension(ext)) return std::nullopt;
  std::string stem = name.substr(0, name.size() - ext.size()), tail = name.substr(name.size() - ext.size());
  if (ends_with_hash(stem, "_post_")) return std::nullopt;
  MeshName out;
  if (ends_with_hash(stem, "_surface_")) {
    out.hash = stem.substr(stem.size() - 8);
    tail = stem.substr(stem.size() - 17) + tail;
    stem.resize(stem.size() - 17);
  }
  std::size_t start = stem.size();
  while (start > 0 && std::isdigit(static_cast<unsigned char>(stem[start - 1]))) --start;
  if (start == stem.size() || stem.size() - start > 15) return std::nullopt;
  out.number = std::stoll(stem.substr(start));
  out.pattern = stem.substr(0, start) + "{}" + tail;
  return out;
}

struct MeshGroup {
  std::string hash;  // empty: not a surfrec mesh
  std::size_t files = 0;
};

// The pattern find_mesh_sequence() takes among the groups (see there).
std::string choose_mesh_pattern(const std::map<std::string, MeshGroup>& groups, const std::string& preferred,
                                const fs::path& folder) {
  std::vector<std::string> surfrec;
  for (const auto& [pattern, group] : groups) {
    if (!preferred.empty() && group.hash == preferred) return pattern;
    if (!group.hash.empty()) surfrec.push_back(pattern);
  }
  if (surfrec.size() == 1) return surfrec[0];
  if (surfrec.size() > 1) {
    std::string list;
    for (const auto& p : surfrec) list += (list.empty() ? "" : ", ") + p + " (" + std::to_string(groups.at(p).files) + ")";
    throw IoError(folder, "holds the meshes of several configurations (" + list + ") and none of hash " + preferred +
                              "; choose one with --pattern, e.g. \"" + surfrec[0] + "\"");
  }
  auto best = groups.begin();
  for (auto it = groups.begin(); it != groups.end(); ++it)
    if (it->second.files > best->second.files) best = it;
  return best->first;
}

json step_subset(const json& effective) {
  json subset = json::object();
  for (const char* key : {"particle_radius", "smoothing_length", "cube_size", "kernel", "particle_filter", "postprocess"})
    if (effective.contains(key)) subset[key] = effective[key];
  return subset;
}

json read_json_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path, "cannot be opened");
  return json::parse(in);
}

}  // namespace

std::string post_config_hash(const json& effective) { return config::config_hash(step_subset(effective)); }

std::string raw_mesh_hash(const json& effective) {
  json raw = effective;
  raw["postprocess"] = json::array();
  return config::config_hash(raw);
}

fs::path post_path_for(const fs::path& input, const fs::path& output_dir, const std::string& post_hash,
                       const std::string& format) {
  std::string stem = io::display(input.filename());
  stem.resize(stem.size() - io::lower_extension(input).size());
  const fs::path folder = output_dir.empty() ? input.parent_path() : output_dir;
  return folder / fs::u8path(stem + "_post_" + post_hash + "." + format);
}

io::FrameSequence find_mesh_sequence(const fs::path& folder, const std::string& pattern,
                                     const std::string& preferred_hash) {
  if (!pattern.empty()) return io::find_frame_sequence(folder, pattern);
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw IoError(folder, "is not a folder");
  std::map<std::string, MeshGroup> groups;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    if (const auto name = mesh_frame_name(io::display(entry.path().filename()))) {
      MeshGroup& group = groups[name->pattern];
      group.hash = name->hash;
      ++group.files;
    }
  }
  if (groups.empty())
    throw IoError(folder, "contains no numbered meshes (such as ParticleData_Fluid_1_surface_<hash>.vtk)");
  io::FrameSequence seq = io::find_frame_sequence(folder, choose_mesh_pattern(groups, preferred_hash, folder));
  for (const auto& [p, group] : groups)
    if (p != seq.pattern) seq.other_patterns.push_back(p + " (" + std::to_string(group.files) + " files)");
  return seq;
}

std::optional<fs::path> recorded_particle_file(const fs::path& mesh) {
  try {
    const json sidecar = read_json_file(sidecar_path_for(mesh));
    const json& source = sidecar.contains("particles") && sidecar["particles"].is_object() ? sidecar["particles"]
                                                                                            : sidecar.at("input");
    return fs::u8path(source.at("path").get<std::string>());
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

std::vector<PostJob> post_jobs_for(const std::vector<io::FrameFile>& meshes, const fs::path& output_dir,
                                   const json& config, const fs::path& particle_folder) {
  const config::Settings settings = config::build_settings(config);
  const std::string hash = post_config_hash(settings.effective);
  std::map<long long, fs::path> particles;
  if (!particle_folder.empty())
    for (const auto& f : io::find_frames(particle_folder)) particles[f.number] = f.path;
  std::vector<PostJob> jobs;
  for (const auto& m : meshes) {
    PostJob job{m.number, m.path, post_path_for(m.path, output_dir, hash, settings.output.format), {}, {}};
    if (const auto it = particles.find(m.number); it != particles.end()) job.particles = it->second;
    else if (!particle_folder.empty())
      job.particles_note = "the particle folder " + io::display(particle_folder) + " has no frame " + std::to_string(m.number);
    jobs.push_back(std::move(job));
  }
  return jobs;
}

std::vector<std::string> steps_needing_particles(const config::Settings& settings) {
  std::vector<std::string> names;
  const auto& steps = settings.pipeline.post_steps;
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i]->uses_particles())
      names.push_back(steps[i]->name() + " (postprocess step " + std::to_string(i + 1) + ")");
  return names;
}

namespace {

bool any_step(const config::Settings& settings, bool (post::PostStep::*needs)() const) {
  const auto& steps = settings.pipeline.post_steps;
  return std::any_of(steps.begin(), steps.end(), [&](const auto& step) { return ((*step).*needs)(); });
}

// Runs `work` as the stage `name` of `stats`, with the mesh size after it.
template <class F>
void timed_stage(recon::ReconstructionStats& stats, const std::string& name, const TriangleMesh* mesh, F&& work) {
  const auto start = std::chrono::steady_clock::now();
  work();
  recon::StageTime stage{name, seconds_since(start)};
  if (mesh) stage.vertices = mesh->vertex_count(), stage.triangles = mesh->triangle_count();
  stage.peak_rss_bytes = platform::peak_rss_bytes();
  stats.stages.push_back(stage);
}

// The frame's particles for the steps that read them: as read, after the particle filter, densities.
struct FrameParticles {
  fs::path path;
  ParticleSet read;
  std::optional<ParticleSet> filtered;
  std::vector<float> densities;
  const ParticleSet& used() const { return filtered ? *filtered : read; }
  /// Positions, attributes and densities held.
  std::uint64_t bytes() const {
    return accounted_peak_bytes(0, read, TriangleMesh{}) + (filtered ? accounted_peak_bytes(0, *filtered, TriangleMesh{}) : 0) +
           densities.size() * sizeof(float);
  }
};

// Where the particles of `job` are, or an error naming the steps and what to do.
fs::path particle_path(const PostJob& job, const config::Settings& settings) {
  std::string why = job.particles_note;
  if (!job.particles.empty()) return job.particles;
  if (why.empty()) {
    if (const auto recorded = recorded_particle_file(job.mesh)) {
      std::error_code ec;
      if (fs::is_regular_file(*recorded, ec)) return *recorded;
      why = "its sidecar records " + io::display(*recorded) + ", which does not exist";
    } else {
      why = "it has no sidecar (" + io::display(sidecar_path_for(job.mesh).filename()) + ") recording its particle file";
    }
  }
  std::string steps;
  for (const auto& s : steps_needing_particles(settings)) steps += (steps.empty() ? "" : ", ") + s;
  const std::string whose = job.number > 0 ? "frame " + std::to_string(job.number) + " (mesh " + io::display(job.mesh) + ")"
                                           : "the mesh " + io::display(job.mesh);
  throw InvalidInput(steps + " needs the particles of " + whose + ", and " + why +
                     ": give its particle file (surfrec post --particles)");
}

// Reads the particles, filters them as the reconstruction did and computes their densities if
// a step reads them (eq. 14, with the configuration's kernel and neighbour search).
std::optional<FrameParticles> load_particles(const PostJob& job, const config::Settings& settings,
                                             const kernels::KernelTable& table, recon::ReconstructionStats& stats,
                                             Context& ctx) {
  if (!any_step(settings, &post::PostStep::uses_particles)) return std::nullopt;
  FrameParticles p;
  p.path = particle_path(job, settings);
  timed_stage(stats, "read_particles", nullptr, [&] {
    ctx.begin_stage("read particles", 0);
    p.read = io::read_particles(p.path);
  });
  if (!any_step(settings, &post::PostStep::uses_particle_attributes)) std::vector<Attribute>().swap(p.read.attributes);
  const recon::ParticleFilterSettings& filter = settings.pipeline.particle_filter;
  stats.particle_filter.particles_in = p.read.size();
  if (filter.active())
    timed_stage(stats, "particle_filter", nullptr, [&] {
      ctx.begin_stage("particle filter", 0);
      recon::ParticleSelection selection = recon::select_particles(p.read.positions, filter, table.support(), ctx);
      stats.particle_filter = std::move(selection.stats);
      if (selection.kept.size() < p.read.size()) p.filtered = recon::gather_particles(p.read, selection.kept);
    });
  stats.particles = p.used().size();
  auto* search = settings.pipeline.neighbor_search.get();
  if (search && !p.used().positions.empty() && any_step(settings, &post::PostStep::uses_densities))
    timed_stage(stats, "densities", nullptr, [&] {
      ctx.begin_stage("densities", 0);
      search->build(p.used().positions, table.support(), ctx);
      p.densities = levelset::compute_densities(p.used().positions, *search, table, ctx);
    });
  return p;
}

// The job's own peak memory, as `peak` asked (see PeakKind); `accounted`: the mesh as read and the
// particles held (the steps' own working memory is not reserved anywhere, so not counted).
void measure_post_peak(PeakKind peak, bool reset, std::uint64_t accounted, FrameResult& result) {
  const std::uint64_t high_water = platform::peak_rss_bytes();
  result.stats.peak_rss_bytes = std::max(process_peak_rss_bytes(), high_water);
  result.accounted_bytes = accounted;
  if (peak == PeakKind::rss && reset && high_water > 0) {
    result.peak_bytes = high_water;
    result.peak_kind = PeakKind::rss;
  } else if (peak == PeakKind::process && result.stats.peak_rss_bytes > 0) {
    result.peak_bytes = result.stats.peak_rss_bytes;
    result.peak_kind = PeakKind::process;
  } else {
    result.peak_bytes = accounted;
    result.peak_kind = PeakKind::accounted;
  }
}

// The size of the mesh as read.
struct InputMesh {
  std::size_t vertices = 0, triangles = 0;
  std::uint64_t bytes = 0;
};

void write_post_sidecar(const FrameResult& result, const config::Settings& settings, const InputMesh& input_mesh,
                        const std::optional<FrameParticles>& particles) {
  std::error_code ec;
  json metrics = metrics_json(result);
  metrics["input_vertices"] = input_mesh.vertices;
  metrics["input_triangles"] = input_mesh.triangles;
  const json sidecar = {{"surfrec_version", "0.1.0"},
                        {"kind", "post"},
                        {"config_hash", post_config_hash(settings.effective)},
                        {"config", settings.effective},
                        {"post_steps", settings.effective.value("postprocess", json::array())},
                        {"input", file_stamp(result.input)},
                        {"particles", particles ? file_stamp(particles->path) : json()},
                        {"mesh_bytes", fs::file_size(result.mesh, ec)},
                        {"metrics", std::move(metrics)}};
  const fs::path side = sidecar_path_for(result.mesh);
  io::write_atomically(side, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << sidecar.dump(2) << '\n';
    out.flush();
    if (!out) throw IoError(side, "write failed (disk full?)");
  });
}

// A warning for each value the steps read that differs from what the mesh was made with (as its
// sidecar records): the steps use the configuration's.
void note_parameter_mismatch(const PostJob& job, const config::Settings& settings, recon::ReconstructionStats& stats) {
  json recorded;
  try {
    recorded = read_json_file(sidecar_path_for(job.mesh)).at("config");
  } catch (const std::exception&) {
    return;  // no sidecar (another tool's mesh): nothing to compare with
  }
  for (const char* key : {"particle_radius", "smoothing_length", "cube_size", "kernel"})
    if (recorded.contains(key) && settings.effective.contains(key) && recorded[key] != settings.effective[key])
      stats.warnings.push_back("the mesh was made with " + std::string(key) + " " + recorded[key].dump() +
                               ", the steps use " + settings.effective[key].dump() + " (the configuration's)");
}

// The steps in order, each a stage "post:<step>" with the mesh size after it.
void run_steps(TriangleMesh& mesh, const config::Settings& settings, const kernels::KernelTable& table,
               const std::optional<FrameParticles>& particles, recon::ReconstructionStats& stats, Context& ctx) {
  const ParticleView view = particles ? ParticleView(particles->used()) : ParticleView();
  const post::PostInput input{particles ? &view : nullptr,
                              particles ? std::span<const float>(particles->densities) : std::span<const float>(),
                              &table, settings.pipeline.params.particle_radius, settings.pipeline.params.cube_size};
  for (const auto& step : settings.pipeline.post_steps)
    timed_stage(stats, "post:" + step->name(), &mesh, [&] {
      ctx.begin_stage(step->name(), 0);
      step->apply(mesh, input, ctx);
    });
}

void check_output_path(const PostJob& job) {
  io::mesh_formats().for_path(job.output, true);  // an unwritable extension fails before any work
  if (fs::absolute(job.output).lexically_normal() == fs::absolute(job.mesh).lexically_normal())
    throw InvalidInput("the output " + io::display(job.output) + " would overwrite its input mesh");
}

}  // namespace

FrameResult post_process_mesh(const PostJob& job, const config::Settings& settings, Context& ctx, PeakKind peak) {
  check_output_path(job);
  const bool reset = peak == PeakKind::rss && reset_peak_for_job();
  const auto start = std::chrono::steady_clock::now();
  FrameResult result;
  result.number = job.number;
  result.input = job.mesh;
  result.mesh = job.output;
  recon::ReconstructionStats& stats = result.stats;
  TriangleMesh mesh;
  timed_stage(stats, "read", &mesh, [&] {
    ctx.begin_stage("read", 0);
    mesh = io::read_mesh(job.mesh);
  });
  const InputMesh input_mesh{mesh.vertex_count(), mesh.triangle_count(), accounted_peak_bytes(0, ParticleSet{}, mesh)};
  note_parameter_mismatch(job, settings, stats);
  const kernels::KernelTable table = settings.pipeline.kernel->make_table(settings.pipeline.params.smoothing_length);
  const std::optional<FrameParticles> particles = load_particles(job, settings, table, stats, ctx);
  run_steps(mesh, settings, table, particles, stats, ctx);
  ctx.throw_if_cancelled();
  timed_stage(stats, "write", nullptr, [&] {
    ctx.begin_stage("write", 0);
    io::write_mesh(mesh, job.output, {settings.output.binary});
  });
  stats.vertices = mesh.vertex_count();
  stats.triangles = mesh.triangle_count();
  result.seconds = seconds_since(start);
  stats.seconds = result.seconds;
  const std::uint64_t accounted = input_mesh.bytes + (particles ? particles->bytes() : 0);
  measure_post_peak(peak, reset, accounted, result);
  result.status = FrameResult::Status::done;
  write_post_sidecar(result, settings, input_mesh, particles);  // last: its presence marks the output done
  return result;
}

bool post_output_is_current(const PostJob& job, const std::string& post_hash) {
  if (!output_is_current(job.mesh, job.output, post_hash)) return false;
  try {
    const json sidecar = read_json_file(sidecar_path_for(job.output));
    const json used = sidecar.value("particles", json());
    if (used.is_null()) return true;
    const fs::path now = !job.particles.empty() ? job.particles : recorded_particle_file(job.mesh).value_or(fs::path());
    return !now.empty() && file_stamp(now) == used;
  } catch (const std::exception&) {
    return false;
  }
}

std::vector<FrameResult> run_post(const std::vector<PostJob>& jobs, const json& config, const PostOptions& options,
                                  Context& ctx, const FrameCallback& on_file, BatchPlan* plan_out) {
  const config::Settings checked = config::build_settings(config);  // fail early on a bad config
  const std::string hash = post_config_hash(checked.effective);
  std::vector<FrameResult> results(jobs.size());
  std::vector<fs::path> outputs;
  for (std::size_t i = 0; i < jobs.size(); ++i) {
    results[i].number = jobs[i].number;
    results[i].input = jobs[i].mesh;
    results[i].mesh = jobs[i].output;
    outputs.push_back(jobs[i].output);
    std::error_code ec;
    if (!jobs[i].output.parent_path().empty()) fs::create_directories(jobs[i].output.parent_path(), ec);
  }
  detail::remove_stale_temporaries(outputs);  // left by a run that was killed mid-write
  detail::Reporter report(on_file, jobs.size());
  const std::vector<std::size_t> todo = detail::skip_current_jobs(
      results, options.force, [&](std::size_t i) { return post_output_is_current(jobs[i], hash); }, std::ref(report));
  // A worker: its own steps and neighbour search (which keeps per-frame state).
  auto make_worker = [&](std::uint64_t) -> detail::JobRun {
    auto settings = std::make_shared<config::Settings>(config::build_settings(checked.effective));
    return [&, settings](std::size_t i, PeakKind peak) {
      detail::JobContext job_ctx(ctx);
      detail::run_guarded(results[i], ctx, [&] { return post_process_mesh(jobs[i], *settings, job_ctx, peak); });
      report(results[i]);
    };
  };
  const int threads = options.threads > 0 ? options.threads : std::max(1, omp_get_num_procs());
  const std::uint64_t limit =
      options.memory_limit_bytes > 0 ? options.memory_limit_bytes : platform::default_memory_budget_bytes();
  auto before_start = [&](BatchPlan& plan) {
    if (options.on_plan) options.on_plan(plan);
  };
  const BatchPlan plan = detail::run_jobs(todo, results, threads, limit, make_worker, before_start, ctx);
  if (plan_out) *plan_out = plan;
  for (std::size_t i : todo)
    if (results[i].message == "not started (cancelled)") report(results[i]);
  return results;
}

}  // namespace surfrec::batch
