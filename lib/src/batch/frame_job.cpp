#include "surfrec/batch/frame_job.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>

#include "../core/stopwatch.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/io/volume_io.hpp"

namespace surfrec::batch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using surfrec::detail::seconds_since;

}  // namespace

json file_stamp(const fs::path& input) {
  std::error_code ec;
  const auto size = fs::file_size(input, ec);
  const auto time = fs::last_write_time(input, ec);
  return {{"path", io::display(fs::absolute(input))},
          {"size", ec ? 0 : size},
          {"mtime", ec ? 0 : static_cast<long long>(time.time_since_epoch().count())}};
}

namespace {

// The process's high-water marks from before each reset_peak_rss() (their maximum).
std::atomic<std::uint64_t> peak_before_resets{0};

void note_process_peak(std::uint64_t bytes) {
  std::uint64_t seen = peak_before_resets.load(std::memory_order_relaxed);
  while (seen < bytes && !peak_before_resets.compare_exchange_weak(seen, bytes, std::memory_order_relaxed)) {
  }
}

std::uint64_t attribute_bytes(const std::vector<Attribute>& attributes) {
  std::uint64_t bytes = 0;
  for (const auto& a : attributes) bytes += a.floats.size() * sizeof(float) + a.ints.size() * sizeof(std::int32_t);
  return bytes;
}

// The spray points of the droplet filter (mode "spray"): the count and the first listed ones.
json spray_json(const recon::ParticleFilterStats& f) {
  json positions = json::array();
  for (const Vec3f& p : f.spray_positions) positions.push_back({p.x, p.y, p.z});
  return {{"count", f.droplets},
          {"listed", f.spray_indices.size()},
          {"list_limit", recon::max_listed_spray_points},
          {"indices", f.spray_indices},
          {"positions", std::move(positions)}};
}

PeakKind peak_kind_from_name(const std::string& name) {
  for (PeakKind k : {PeakKind::none, PeakKind::rss, PeakKind::accounted, PeakKind::process})
    if (name == peak_kind_name(k)) return k;
  return PeakKind::none;
}

}  // namespace

bool reset_peak_for_job() {
  note_process_peak(platform::peak_rss_bytes());  // kept for process_peak_rss_bytes()
  return platform::reset_peak_rss();
}

const char* peak_kind_name(PeakKind kind) {
  switch (kind) {
    case PeakKind::none: return "none";
    case PeakKind::rss: return "rss";
    case PeakKind::accounted: return "accounted";
    case PeakKind::process: return "process";
  }
  return "?";
}

std::uint64_t process_peak_rss_bytes() {
  return std::max(peak_before_resets.load(std::memory_order_relaxed), platform::peak_rss_bytes());
}

std::uint64_t accounted_peak_bytes(std::uint64_t working_peak_bytes, const ParticleSet& particles,
                                   const TriangleMesh& mesh) {
  const std::uint64_t particle_bytes =
      particles.positions.size() * sizeof(Vec3f) + attribute_bytes(particles.attributes);
  const std::uint64_t mesh_bytes = (mesh.vertices.size() + mesh.normals.size()) * sizeof(Vec3f) +
                                   mesh.triangles.size() * sizeof(mesh.triangles[0]) + attribute_bytes(mesh.attributes);
  return working_peak_bytes + particle_bytes + mesh_bytes;
}

fs::path mesh_path_for(const fs::path& input, const fs::path& output_dir, const std::string& config_hash,
                       const std::string& format) {
  std::string stem = io::display(input.filename());
  const std::string ext = io::lower_extension(input);
  stem.resize(stem.size() - ext.size());
  const fs::path folder = output_dir.empty() ? input.parent_path() : output_dir;
  return folder / fs::u8path(stem + "_surface_" + config_hash + "." + format);
}

fs::path sidecar_path_for(const fs::path& mesh) { return fs::path(mesh).replace_extension(".json"); }

const char* status_name(FrameResult::Status status) {
  switch (status) {
    case FrameResult::Status::done: return "done";
    case FrameResult::Status::skipped: return "skipped";
    case FrameResult::Status::failed: return "failed";
    case FrameResult::Status::cancelled: return "cancelled";
  }
  return "?";
}

json metrics_json(const FrameResult& r) {
  const auto& s = r.stats;
  json stages = json::object(), details = json::array();
  for (const auto& st : s.stages) {
    stages[st.name] = st.seconds;
    details.push_back({{"name", st.name},
                       {"seconds", st.seconds},
                       {"vertices", st.vertices},
                       {"triangles", st.triangles},
                       {"peak_rss_bytes", st.peak_rss_bytes}});
  }
  json metrics = {{"frame", r.number},
          {"input", io::display(r.input)},
          {"output", io::display(r.mesh)},
          {"status", status_name(r.status)},
          {"message", r.message},
          {"particles", s.particles},
          {"particles_in", s.particle_filter.particles_in},
          {"particles_filtered_box", s.particle_filter.particles_filtered_box},
          {"droplets", s.particle_filter.droplets},
          {"vertices", s.vertices},
          {"triangles", s.triangles},
          {"peak_bytes", r.peak_bytes},
          {"peak_kind", peak_kind_name(r.peak_kind)},
          {"accounted_peak_bytes", r.accounted_bytes},
          {"working_peak_bytes", s.working_peak_bytes},
          {"peak_rss_bytes", s.peak_rss_bytes},
          {"seconds", r.seconds},
          {"grid_blocks", s.grid_blocks},
          {"grid_bytes", s.grid_bytes},
          {"field_blocks", s.field_blocks},
          {"proven_inside_blocks", s.proven_inside_blocks},
          {"proven_outside_blocks", s.proven_outside_blocks},
          {"surface_cell_blocks", s.surface_cell_blocks},
          {"stages", stages},
          {"stage_details", details},
          {"warnings", s.warnings}};
  if (s.particle_filter.spray) metrics["spray"] = spray_json(s.particle_filter);
  return metrics;
}

Frame reconstruct_frame(const fs::path& input, recon::Reconstructor& reconstructor, Context& ctx, PeakKind peak,
                        bool keep_particles, bool more_frames) {
  Frame frame;
  frame.input = input;
  frame.peak = peak;
  if (peak == PeakKind::rss) frame.high_water_reset = reset_peak_for_job();
  frame.start = std::chrono::steady_clock::now();
  ctx.begin_stage("read", 0);
  // Attributes no step reads are not kept, not even while reading (the read is often the peak).
  frame.particles =
      io::read_particles(input, {.attributes = keep_particles || reconstructor.uses_particle_attributes()});
  frame.read_seconds = seconds_since(frame.start);
  frame.particle_bytes = accounted_peak_bytes(0, frame.particles, TriangleMesh{});
  recon::EarlyRelease release;
  if (!keep_particles) {
    release.particles = [&frame] { frame.particles = ParticleSet{}; };
    release.densities = true;
    release.pages = !more_frames;
  }
  frame.reconstruction = reconstructor.reconstruct(frame.particles, release, ctx);
  return frame;
}

namespace {

// The frame's own peak memory, as reconstruct_frame() was told to measure it.
void measure_peak(const Frame& frame, FrameResult& result) {
  const std::uint64_t high_water = platform::peak_rss_bytes();
  note_process_peak(high_water);  // Linux updates VmHWM lazily: what we saw here may be lost after frees
  result.stats.peak_rss_bytes = process_peak_rss_bytes();
  const recon::Reconstruction& rec = frame.reconstruction;
  result.accounted_bytes = accounted_peak_bytes(result.stats.working_peak_bytes, ParticleSet{}, rec.mesh) +
                           frame.particle_bytes;
  if (rec.filtered_particles)  // the filtered copy was held beside the particles read
    result.accounted_bytes += accounted_peak_bytes(0, *rec.filtered_particles, TriangleMesh{});
  if (frame.peak == PeakKind::rss && frame.high_water_reset && high_water > 0) {
    result.peak_bytes = high_water;
    result.peak_kind = PeakKind::rss;
  } else if (frame.peak == PeakKind::process && result.stats.peak_rss_bytes > 0) {
    result.peak_bytes = result.stats.peak_rss_bytes;
    result.peak_kind = PeakKind::process;
  } else {
    result.peak_bytes = result.accounted_bytes;
    result.peak_kind = PeakKind::accounted;
  }
}

void write_sidecar(const fs::path& mesh, const FrameResult& result, const recon::Reconstructor& reconstructor) {
  std::error_code ec;
  const json sidecar = {{"surfrec_version", "0.1.0"},
                        {"config_hash", reconstructor.config_hash()},
                        {"config", reconstructor.effective_config()},
                        {"input", file_stamp(result.input)},
                        {"mesh_bytes", fs::file_size(mesh, ec)},
                        {"metrics", metrics_json(result)}};
  const fs::path side = sidecar_path_for(mesh);
  io::write_atomically(side, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << sidecar.dump(2) << '\n';
    out.flush();
    if (!out) throw IoError(side, "write failed (disk full?)");
  });
}

// The level set, the surface and (where the particles have one) the velocity field as volume grids.
void write_volume_of(const Frame& frame, const fs::path& path, const recon::Pipeline& pipeline) {
  const recon::Reconstruction& r = frame.reconstruction;
  const ParticleView particles(frame.reconstructed_particles());
  const kernels::KernelTable table = pipeline.kernel->make_table(pipeline.params.smoothing_length);
  io::LevelSetVolume volume{.phi = r.level_set.get(), .iso_value = pipeline.params.iso_value, .surface = &r.mesh};
  if (r.densities.size() == particles.size()) {
    volume.particles = &particles;
    volume.densities = r.densities;
    volume.kernel = &table;
  }
  io::write_volume(volume, path);
}
}  // namespace

FrameResult write_frame(const Frame& frame, const fs::path& mesh, const recon::Reconstructor& reconstructor,
                        Context& ctx) {
  FrameResult result;
  result.input = frame.input;
  result.mesh = mesh;
  result.stats = frame.reconstruction.stats;
  result.stats.stages.insert(result.stats.stages.begin(), {"read", frame.read_seconds});

  ctx.begin_stage("write", 0);
  ctx.throw_if_cancelled();
  const auto write_start = std::chrono::steady_clock::now();
  const recon::Reconstruction& r = frame.reconstruction;
  if (io::is_volume_path(mesh))
    write_volume_of(frame, mesh, reconstructor.settings().pipeline);
  else
    io::write_mesh(r.mesh, mesh, {reconstructor.settings().output.binary});
  result.stats.stages.push_back({"write", seconds_since(write_start)});
  result.seconds = seconds_since(frame.start);
  measure_peak(frame, result);
  result.status = FrameResult::Status::done;
  // The sidecar is written last: its presence marks the frame as finished.
  write_sidecar(mesh, result, reconstructor);
  return result;
}

bool output_is_current(const fs::path& input, const fs::path& mesh, const std::string& config_hash) {
  std::error_code ec;
  const fs::path side = sidecar_path_for(mesh);
  if (!fs::is_regular_file(mesh, ec) || !fs::is_regular_file(side, ec)) return false;
  try {
    std::ifstream in(side, std::ios::binary);
    const json s = json::parse(in);
    const json now = file_stamp(input);
    return s.at("config_hash") == config_hash && s.at("input").at("size") == now["size"] &&
           s.at("input").at("mtime") == now["mtime"] && s.at("mesh_bytes") == fs::file_size(mesh, ec);
  } catch (const std::exception&) {
    return false;
  }
}

FrameResult read_sidecar(const fs::path& sidecar) {
  json s;
  try {
    std::ifstream in(sidecar, std::ios::binary);
    if (!in) throw IoError(sidecar, "cannot be opened");
    s = json::parse(in);
  } catch (const json::exception& e) {
    throw IoError(sidecar, std::string("is not a valid sidecar: ") + e.what());
  }
  FrameResult r;
  try {
    const json& m = s.at("metrics");
    r.number = m.value("frame", 0LL);
    r.input = fs::u8path(m.at("input").get<std::string>());
    r.mesh = fs::u8path(m.at("output").get<std::string>());
    r.status = FrameResult::Status::done;
    r.stats.particles = m.at("particles");
    r.stats.particle_filter.particles_in = m.value("particles_in", r.stats.particles);
    r.stats.particle_filter.particles_filtered_box = m.value("particles_filtered_box", std::size_t{0});
    r.stats.particle_filter.droplets = m.value("droplets", std::size_t{0});
    r.stats.vertices = m.at("vertices");
    r.stats.triangles = m.at("triangles");
    r.stats.peak_rss_bytes = m.at("peak_rss_bytes");
    r.stats.working_peak_bytes = m.value("working_peak_bytes", std::uint64_t{0});
    r.accounted_bytes = m.value("accounted_peak_bytes", std::uint64_t{0});
    if (m.contains("peak_bytes")) {
      r.peak_bytes = m.at("peak_bytes");
      r.peak_kind = peak_kind_from_name(m.value("peak_kind", std::string("none")));
    } else {  // written before frames had their own peak
      r.peak_bytes = r.stats.peak_rss_bytes;
      r.peak_kind = PeakKind::process;
    }
    r.seconds = m.at("seconds");
    for (auto it = m.at("stages").begin(); it != m.at("stages").end(); ++it)
      r.stats.stages.push_back({it.key(), it.value().get<double>()});
  } catch (const json::exception& e) {
    throw IoError(sidecar, std::string("sidecar lacks metrics: ") + e.what());
  }
  return r;
}

}  // namespace surfrec::batch
