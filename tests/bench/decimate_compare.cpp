// The `decimate` step's two implementations side by side on one mesh file: time and memory of the
// step, triangles, and the distances between the raw and the decimated surface.
//   build/tests/bench/surfrec_decimate_compare MESH CUBE_SIZE [RATIO=0.25] [MAX_ERROR=0.5] [METHODS=qem,openmesh]
// CUBE_SIZE is the reconstruction's grid spacing in world units (distances are reported in it).
// Distances are sampled at the vertices and triangle centroids of one surface, measured to the
// other's triangles: "mean" is raw → decimated, "hausdorff" the larger of both directions.
// One JSON object per method on stdout.
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <unordered_map>
#include <vector>

#include <nlohmann/json.hpp>

#include "post/mesh_metrics.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/post/openmesh_steps.hpp"

namespace {

using surfrec::TriangleMesh;
using surfrec::Vec3f;

// Triangles of a mesh hashed into cubic cells, for distance queries within a few cells.
class TriangleGrid {
 public:
  TriangleGrid(const TriangleMesh& mesh, float cell) : mesh_(mesh), cell_(cell) {
    for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t) {
      Vec3f lo = mesh.vertices[mesh.triangles[t][0]], hi = lo;
      for (std::uint32_t v : mesh.triangles[t])
        for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], mesh.vertices[v][k]), hi[k] = std::max(hi[k], mesh.vertices[v][k]);
      const auto a = cell_of(lo), b = cell_of(hi);
      for (long x = a[0]; x <= b[0]; ++x)
        for (long y = a[1]; y <= b[1]; ++y)
          for (long z = a[2]; z <= b[2]; ++z) bins_[key(x, y, z)].push_back(t);
    }
  }

  // Distance to the nearest triangle, searched within `reach` cells (beyond: reported as reach cells).
  double distance(Vec3f p, int reach) const {
    const auto c = cell_of(p);
    double best = (reach + 0.0) * cell_;
    for (long x = c[0] - reach; x <= c[0] + reach; ++x)
      for (long y = c[1] - reach; y <= c[1] + reach; ++y)
        for (long z = c[2] - reach; z <= c[2] + reach; ++z) {
          const auto it = bins_.find(key(x, y, z));
          if (it == bins_.end()) continue;
          for (std::uint32_t t : it->second) {
            const auto& tri = mesh_.triangles[t];
            best = std::min(best, surfrec::test::point_triangle_distance(p, mesh_.vertices[tri[0]], mesh_.vertices[tri[1]], mesh_.vertices[tri[2]]));
          }
        }
    return best;
  }

 private:
  std::array<long, 3> cell_of(Vec3f p) const {
    return {static_cast<long>(std::floor(p.x / cell_)), static_cast<long>(std::floor(p.y / cell_)),
            static_cast<long>(std::floor(p.z / cell_))};
  }
  static std::uint64_t key(long x, long y, long z) {
    return (static_cast<std::uint64_t>(x + (1 << 20)) << 42) | (static_cast<std::uint64_t>(y + (1 << 20)) << 21) |
           static_cast<std::uint64_t>(z + (1 << 20));
  }
  const TriangleMesh& mesh_;
  float cell_;
  std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> bins_;
};

struct Distances {
  double mean = 0, max = 0;
};

// From the vertices and centroids of `from` to the surface `to`.
Distances sampled_distances(const TriangleMesh& from, const TriangleMesh& to, float cell) {
  const TriangleGrid grid(to, cell);
  std::vector<Vec3f> samples = from.vertices;
  for (const auto& t : from.triangles)
    samples.push_back((from.vertices[t[0]] + from.vertices[t[1]] + from.vertices[t[2]]) * (1.0f / 3));
  double sum = 0, worst = 0;
#pragma omp parallel for reduction(+ : sum) reduction(max : worst) schedule(dynamic, 4096)
  for (std::int64_t i = 0; i < static_cast<std::int64_t>(samples.size()); ++i) {
    const double d = grid.distance(samples[static_cast<std::size_t>(i)], 2);
    sum += d;
    worst = std::max(worst, d);
  }
  return {sum / static_cast<double>(samples.size()), worst};
}

}  // namespace

int main(int argc, char** argv) try {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s MESH CUBE_SIZE [RATIO=0.25] [MAX_ERROR=0.5] [METHODS=qem,openmesh]\n", argv[0]);
    return 2;
  }
  const std::string path = argv[1];
  const double cube = std::stod(argv[2]);
  const double ratio = argc > 3 ? std::stod(argv[3]) : 0.25;
  const double max_error = argc > 4 ? std::stod(argv[4]) : 0.5;
  std::vector<std::string> methods;
  std::stringstream list(argc > 5 ? argv[5] : "qem,openmesh");
  for (std::string m; std::getline(list, m, ',');) methods.push_back(m);

  surfrec::post::register_post_steps(surfrec::post::post_step_registry());
  const TriangleMesh raw = surfrec::io::read_mesh(path);
  for (const std::string& method : methods) {
    auto cfg = surfrec::config::default_config();
    cfg["particle_radius"] = cube;  // so that cube_size 1 is `cube` in world units
    cfg["cube_size"] = 1.0;
    cfg["postprocess"] = {{{"type", "decimate"}, {"params", {{"method", method}, {"ratio", ratio}, {"max_error", max_error}}}}};
    const auto settings = surfrec::config::build_settings(cfg);
    const surfrec::post::PostInput input{nullptr, {}, nullptr, static_cast<float>(cube), static_cast<float>(cube)};
    TriangleMesh mesh = raw;
    const double base = static_cast<double>(surfrec::platform::current_rss_bytes());
    surfrec::platform::reset_peak_rss();
    const auto start = std::chrono::steady_clock::now();
    settings.pipeline.post_steps.at(0)->apply(mesh, input, surfrec::null_context());
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double peak = static_cast<double>(surfrec::platform::peak_rss_bytes());
    const auto cell = static_cast<float>(2 * cube);
    const Distances raw_to_dec = sampled_distances(raw, mesh, cell), dec_to_raw = sampled_distances(mesh, raw, cell);
    const auto topology = surfrec::analyze_topology(mesh);
    const nlohmann::json out = {
        {"method", method}, {"threads", omp_get_max_threads()}, {"seconds", seconds},
        {"step_peak_mb", (peak - base) / (1024.0 * 1024.0)}, {"triangles_in", raw.triangle_count()},
        {"triangles_out", mesh.triangle_count()}, {"mean_distance_cubes", raw_to_dec.mean / cube},
        {"hausdorff_cubes", std::max(raw_to_dec.max, dec_to_raw.max) / cube},
        {"raw_to_decimated_max_cubes", raw_to_dec.max / cube},
        {"volume_change_percent", 100 * (signed_volume(mesh) / signed_volume(raw) - 1)},
        {"closed_manifold", topology.closed_manifold()}, {"components", topology.components}};
    std::printf("%s\n", out.dump().c_str());
    std::fflush(stdout);
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "surfrec_decimate_compare: %s\n", e.what());
  return 1;
}
