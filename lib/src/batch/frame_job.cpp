#include "surfrec/batch/frame_job.hpp"

#include <chrono>
#include <fstream>

#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::batch {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

json input_stamp(const fs::path& input) {
  std::error_code ec;
  const auto size = fs::file_size(input, ec);
  const auto time = fs::last_write_time(input, ec);
  return {{"path", io::display(fs::absolute(input))},
          {"size", ec ? 0 : size},
          {"mtime", ec ? 0 : static_cast<long long>(time.time_since_epoch().count())}};
}

}  // namespace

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
  return {{"frame", r.number},
          {"input", io::display(r.input)},
          {"output", io::display(r.mesh)},
          {"status", status_name(r.status)},
          {"message", r.message},
          {"particles", s.particles},
          {"vertices", s.vertices},
          {"triangles", s.triangles},
          {"peak_rss_bytes", s.peak_rss_bytes},
          {"seconds", r.seconds},
          {"grid_blocks", s.grid_blocks},
          {"grid_bytes", s.grid_bytes},
          {"stages", stages},
          {"stage_details", details},
          {"warnings", s.warnings}};
}

FrameResult reconstruct_frame_to_file(const fs::path& input, const fs::path& mesh, const config::Settings& settings,
                                      Context& ctx, FrameData* keep) {
  const auto start = std::chrono::steady_clock::now();
  ctx.begin_stage("read", 0);
  ParticleSet particles = io::read_particles(input);
  const double read_seconds = seconds_since(start);
  recon::Reconstruction rec = recon::reconstruct_surface(particles, settings.pipeline, ctx);
  FrameResult result;
  result.input = input;
  result.mesh = mesh;
  result.stats = std::move(rec.stats);
  result.stats.stages.insert(result.stats.stages.begin(), {"read", read_seconds});

  ctx.begin_stage("write", 0);
  ctx.throw_if_cancelled();
  const auto write_start = std::chrono::steady_clock::now();
  io::write_mesh(rec.mesh, mesh, {settings.output.binary});
  result.stats.stages.push_back({"write", seconds_since(write_start)});
  result.seconds = seconds_since(start);
  result.stats.peak_rss_bytes = platform::peak_rss_bytes();
  result.status = FrameResult::Status::done;

  // The sidecar is written last: its presence marks the frame as finished.
  std::error_code ec;
  const json sidecar = {{"surfrec_version", "0.1.0"},
                        {"config_hash", config::config_hash(settings.effective)},
                        {"config", settings.effective},
                        {"input", input_stamp(input)},
                        {"mesh_bytes", fs::file_size(mesh, ec)},
                        {"metrics", metrics_json(result)}};
  const fs::path side = sidecar_path_for(mesh);
  io::write_atomically(side, [&](const fs::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << sidecar.dump(2) << '\n';
    out.flush();
    if (!out) throw IoError(side, "write failed (disk full?)");
  });
  if (keep) {
    keep->particles = std::move(particles);
    keep->mesh = std::move(rec.mesh);
    keep->densities = std::move(rec.densities);
  }
  return result;
}

bool output_is_current(const fs::path& input, const fs::path& mesh, const std::string& config_hash) {
  std::error_code ec;
  const fs::path side = sidecar_path_for(mesh);
  if (!fs::is_regular_file(mesh, ec) || !fs::is_regular_file(side, ec)) return false;
  try {
    std::ifstream in(side, std::ios::binary);
    const json s = json::parse(in);
    const json now = input_stamp(input);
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
    r.stats.vertices = m.at("vertices");
    r.stats.triangles = m.at("triangles");
    r.stats.peak_rss_bytes = m.at("peak_rss_bytes");
    r.seconds = m.at("seconds");
    for (auto it = m.at("stages").begin(); it != m.at("stages").end(); ++it)
      r.stats.stages.push_back({it.key(), it.value().get<double>()});
  } catch (const json::exception& e) {
    throw IoError(sidecar, std::string("sidecar lacks metrics: ") + e.what());
  }
  return r;
}

}  // namespace surfrec::batch
