// splashsurf 0.14's post-processing steps (mc_cleanup, barnacles, feature-weighted smoothing,
// normals) on Marching Cubes spheres reconstructed by the real pipeline, and on a hand-made star.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <set>

#include <omp.h>

#include "helpers/synthetic.hpp"
#include "post/mesh_metrics.hpp"
#include "post/post_fixtures.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/post/openmesh_steps.hpp"
#include "surfrec/recon/reconstruct.hpp"

using namespace surfrec;
using nlohmann::json;

namespace {



/// A raw reconstruction and what a post step needs (PostInput points into it).
struct Frame {
  ParticleSet particles;
  config::Settings settings;
  kernels::KernelTable table;
  recon::Reconstruction rec;
  mutable ParticleView view;  ///< of `particles`, remade by input()
  post::PostInput input() const {
    const auto& p = settings.pipeline.params;
    view = ParticleView(particles);
    return {&view, rec.densities, &table, p.particle_radius, p.cube_size};
  }
  float cube() const { return settings.pipeline.params.cube_size; }
  void run(const json& steps, TriangleMesh& mesh) const {
    const auto& p = settings.pipeline.params;
    const config::Settings s = test::post_settings(p.particle_radius, p.cube_size / p.particle_radius, steps);
    for (const auto& step : s.pipeline.post_steps) step->apply(mesh, input(), null_context());
  }
};

Frame reconstruct(ParticleSet particles, float r, double cube) {
  Frame f{std::move(particles), test::post_settings(r, cube), {}, {}, {}};
  f.table = f.settings.pipeline.kernel->make_table(f.settings.pipeline.params.smoothing_length);
  f.rec = recon::reconstruct_surface(f.particles, f.settings.pipeline);
  return f;
}

const Vec3f kCentre{0.31f, -0.12f, 0.57f};

Frame sphere(float R = 0.3f, double cube = 1.0) {
  return reconstruct(test::jittered_sphere(R, 0.025f, kCentre, 0.1f, 7), 0.025f, cube);
}

/// Smallest interior angle of each triangle, in degrees.
std::vector<double> min_angles(const TriangleMesh& m) {
  std::vector<double> out;
  for (const auto& t : m.triangles) {
    double smallest = 180;
    for (int k = 0; k < 3; ++k) {
      const Vec3f a = m.vertices[t[k]], b = m.vertices[t[(k + 1) % 3]], c = m.vertices[t[(k + 2) % 3]];
      const double cosine = dot(b - a, c - a) / (norm(b - a) * norm(c - a));
      smallest = std::min(smallest, std::acos(std::clamp(cosine, -1.0, 1.0)) * 180 / std::numbers::pi);
    }
    out.push_back(smallest);
  }
  std::sort(out.begin(), out.end());
  return out;
}

double percentile(const std::vector<double>& sorted, double p) {
  return sorted[static_cast<std::size_t>(p * static_cast<double>(sorted.size() - 1))];
}

void check_closed_sphere(const TriangleMesh& m) {
  const MeshTopology topo = analyze_topology(m);
  CHECK(topo.closed_manifold());
  CHECK(topo.components == 1);
  CHECK(signed_volume(m) > 0);
  CHECK(m.normals.size() == m.vertices.size());
}

double angle_deg(Vec3f a, Vec3f b) {
  return std::acos(std::clamp(static_cast<double>(dot(normalized(a), normalized(b))), -1.0, 1.0)) * 180 / std::numbers::pi;
}

}  // namespace

TEST_CASE("mc_cleanup: fewer triangles, no slivers, still one closed manifold; vertices stay at their grid points") {
  const Frame f = sphere();
  const TriangleMesh& raw = f.rec.mesh;
  const double c = f.cube();
  const auto before = min_angles(raw);
  for (const double snap : {0.5, 0.25, 0.1}) {
    for (const std::string placement : {"mean", "grid_point"}) {
      CAPTURE(snap);
      CAPTURE(placement);
      TriangleMesh mesh = raw;
      f.run({{{"type", "mc_cleanup"}, {"params", {{"snap_distance", snap}, {"placement", placement}}}}}, mesh);
      const auto after = min_angles(mesh);
      MESSAGE("snap " << snap << " " << placement << ": " << raw.triangle_count() << " -> " << mesh.triangle_count()
                      << " triangles; min angle p1 " << percentile(before, 0.01) << " -> " << percentile(after, 0.01)
                      << ", p5 " << percentile(before, 0.05) << " -> " << percentile(after, 0.05) << ", min "
                      << before.front() << " -> " << after.front());
      check_closed_sphere(mesh);
      CHECK(mesh.triangle_count() < (snap >= 0.25 ? 0.9 : 0.97) * static_cast<double>(raw.triangle_count()));
      CHECK(percentile(after, 0.05) > percentile(before, 0.05));
      CHECK(after.front() >= before.front());
      // A vertex that moved went to (or near) the grid point it snapped to.
      const std::set<std::array<float, 3>> kept = [&] {
        std::set<std::array<float, 3>> s;
        for (const Vec3f& v : raw.vertices) s.insert({v.x, v.y, v.z});
        return s;
      }();
      double worst = 0;
      for (const Vec3f& v : mesh.vertices) {
        if (kept.count({v.x, v.y, v.z})) continue;
        const Vec3f g{static_cast<float>(std::round(v.x / c) * c), static_cast<float>(std::round(v.y / c) * c),
                      static_cast<float>(std::round(v.z / c) * c)};
        worst = std::max(worst, static_cast<double>(norm(v - g)) / c);
      }
      if (placement == "grid_point") CHECK(worst < 1e-5);
      else CHECK(worst <= snap + 1e-5);
    }
  }
  // Nothing to do: a second run changes nothing, and snap 0 is off.
  TriangleMesh once = raw;
  f.run({{{"type", "mc_cleanup"}}}, once);
  TriangleMesh twice = once;
  f.run({{{"type", "mc_cleanup"}}}, twice);
  CHECK(twice.triangle_count() == once.triangle_count());
  TriangleMesh off = raw;
  f.run({{{"type", "mc_cleanup"}, {"params", {{"snap_distance", 0}}}}}, off);
  CHECK(off.triangles == raw.triangles);
}

TEST_CASE("mc_cleanup: the same mesh on 1 and 2 threads (grid points of a class merged in parallel)") {
  const Frame f = sphere(0.45f, 0.5);  // 16 to 183 grid points with several vertices a class
  TriangleMesh one = f.rec.mesh, two = f.rec.mesh;
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  f.run({{{"type", "mc_cleanup"}}}, one);
  omp_set_num_threads(2);
  f.run({{{"type", "mc_cleanup"}}}, two);
  omp_set_num_threads(threads);
  MESSAGE(f.rec.mesh.triangle_count() << " -> " << one.triangle_count() << " triangles");
  CHECK(one.triangle_count() < f.rec.mesh.triangle_count());
  check_closed_sphere(one);
  check_closed_sphere(two);
  CHECK(one.triangles == two.triangles);
  CHECK(one.vertices == two.vertices);
}

TEST_CASE("mc_cleanup then Taubin and decimation stay closed and manifold") {
  const Frame f = sphere(0.25f, 0.75);
  TriangleMesh mesh = f.rec.mesh;
  f.run({{{"type", "mc_cleanup"}}, {{"type", "barnacles"}}, {{"type", "taubin"}}, {{"type", "decimate"}, {"params", {{"ratio", 0.3}}}}}, mesh);
  check_closed_sphere(mesh);
}

TEST_CASE("barnacles: a valence-4 star is collapsed into its centre; a reconstructed sphere stays closed") {
  // A dome: centre c, a ring of four valence-5 vertices, an outer ring of four, closed by an apex
  // below. Collapsing the star leaves an octahedron (8 triangles) with c where it was.
  TriangleMesh m;
  m.vertices.push_back({0, 0, 1});
  for (int i = 0; i < 4; ++i) {
    const double a = std::numbers::pi / 2 * i;
    m.vertices.push_back({static_cast<float>(std::cos(a)), static_cast<float>(std::sin(a)), 0.9f});
  }
  for (int i = 0; i < 4; ++i) {
    const double a = std::numbers::pi / 2 * i + std::numbers::pi / 4;
    m.vertices.push_back({static_cast<float>(2 * std::cos(a)), static_cast<float>(2 * std::sin(a)), 0.5f});
  }
  m.vertices.push_back({0, 0, -2});
  auto r = [](int i) { return static_cast<std::uint32_t>(1 + (i + 4) % 4); };
  auto o = [](int i) { return static_cast<std::uint32_t>(5 + (i + 4) % 4); };
  for (int i = 0; i < 4; ++i) {
    m.triangles.push_back({0, r(i), r(i + 1)});
    m.triangles.push_back({r(i), o(i), r(i + 1)});
    m.triangles.push_back({r(i), o(i - 1), o(i)});
    m.triangles.push_back({9, o(i + 1), o(i)});
  }
  REQUIRE(analyze_topology(m).closed_manifold());
  REQUIRE(signed_volume(m) > 0);
  const config::Settings s = test::post_settings(0.025f, 1.0, {{{"type", "barnacles"}}});
  const post::PostInput input{nullptr, {}, nullptr, 0.025f, 0.025f};
  s.pipeline.post_steps[0]->apply(m, input, null_context());
  CHECK(m.triangle_count() == 8);
  CHECK(m.vertex_count() == 6);
  CHECK(analyze_topology(m).closed_manifold());
  CHECK(signed_volume(m) > 0);
  CHECK(std::find(m.vertices.begin(), m.vertices.end(), Vec3f{0, 0, 1}) != m.vertices.end());

  const Frame f = sphere();
  TriangleMesh mesh = f.rec.mesh;
  f.run({{{"type", "barnacles"}}}, mesh);
  MESSAGE("barnacles on a sphere: " << f.rec.mesh.triangle_count() << " -> " << mesh.triangle_count());
  check_closed_sphere(mesh);
}

TEST_CASE("feature weighting keeps a lone droplet while the bulk is smoothed almost like uniform") {
  const float r = 0.025f;
  ParticleSet particles = test::jittered_sphere(0.3f, r, {0, 0, 0}, 0.1f, 1);
  particles.positions.push_back({0, 0, 0.6f});  // a droplet of one particle
  const Frame f = reconstruct(particles, r, 0.5);
  auto volumes = [](const TriangleMesh& m) {
    const auto c = test::components_of(m);
    return std::pair{c.front().volume, c.back().volume};  // droplet, bulk
  };
  const auto [d0, b0] = volumes(f.rec.mesh);
  TriangleMesh uniform = f.rec.mesh, feature = f.rec.mesh;
  f.run({{{"type", "laplacian"}, {"params", {{"iterations", 20}}}}}, uniform);
  f.run({{{"type", "laplacian"}, {"params", {{"iterations", 20}, {"weighting", "feature"}}}}}, feature);
  const auto [du, bu] = volumes(uniform);
  const auto [dw, bw] = volumes(feature);
  MESSAGE("droplet volume after 20 Laplacian passes: uniform " << du / d0 << ", feature " << dw / d0
                                                                << "; bulk: uniform " << bu / b0 << ", feature " << bw / b0);
  CHECK(dw > 0.95 * d0);  // a lone particle has no neighbours: weight 0, not smoothed at all
  CHECK(du < 0.8 * d0);
  // The bulk is smoothed too, if less than by uniform weights (its surface vertices see about half
  // a neighbourhood; see the weak points in docs/user_guide.md).
  CHECK(b0 - bw > 0.4 * (b0 - bu));
  CHECK(b0 - bw < b0 - bu);
  CHECK(analyze_topology(feature).closed_manifold());
}

TEST_CASE("normals: SPH normals of a sphere point radially; smoothing evens out noisy normals") {
  const Frame f = sphere();
  auto deviation = [&](const TriangleMesh& m) {
    double mean = 0, worst = 0;
    for (std::size_t v = 0; v < m.vertices.size(); ++v) {
      const double a = angle_deg(m.normals[v], m.vertices[v] - kCentre);
      mean += a, worst = std::max(worst, a);
    }
    return std::pair{mean / static_cast<double>(m.vertices.size()), worst};
  };
  TriangleMesh sph = f.rec.mesh, faces = f.rec.mesh;
  f.run({{{"type", "normals"}, {"params", {{"source", "sph"}}}}}, sph);
  f.run({{{"type", "normals"}}}, faces);
  const auto [sph_mean, sph_max] = deviation(sph);
  const auto [face_mean, face_max] = deviation(faces);
  MESSAGE("angle to the radial direction: SPH mean " << sph_mean << " max " << sph_max << " deg; faces mean "
                                                     << face_mean << " max " << face_max << " deg");
  // The sphere of jittered particles is bumpy (face normals are off radial too); the SPH normals
  // agree with the extractor's normals (gradient of the sampled level set).
  double vs_grid = 0;
  for (std::size_t v = 0; v < sph.vertices.size(); ++v) vs_grid += angle_deg(sph.normals[v], f.rec.mesh.normals[v]);
  vs_grid /= static_cast<double>(sph.vertices.size());
  MESSAGE("SPH normals vs the extractor's gradient normals: mean " << vs_grid << " deg");
  CHECK(vs_grid < 4);
  CHECK(sph_mean < face_mean * 1.5);
  // One lone particle: its level set is a sphere around it, and the SPH normals are exactly radial.
  ParticleSet one;
  one.positions.push_back(kCentre);
  const Frame drop = reconstruct(one, 0.025f, 0.5);
  TriangleMesh blob = drop.rec.mesh;
  REQUIRE(blob.vertex_count() > 20);
  drop.run({{{"type", "normals"}, {"params", {{"source", "sph"}}}}}, blob);
  double blob_worst = 0;
  for (std::size_t v = 0; v < blob.vertices.size(); ++v)
    blob_worst = std::max(blob_worst, angle_deg(blob.normals[v], blob.vertices[v] - kCentre));
  MESSAGE("single particle: SPH normals at most " << blob_worst << " deg from radial");
  CHECK(blob_worst < 0.5);
  CHECK(sph.vertices == f.rec.mesh.vertices);

  // Noise of about 15 degrees on the SPH normals; 5 smoothing passes bring them back.
  TriangleMesh noisy = sph;
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0, 0.15f);
  for (Vec3f& n : noisy.normals) n = normalized(n + Vec3f{noise(rng), noise(rng), noise(rng)});
  const auto [noisy_mean, noisy_max] = deviation(noisy);
  TriangleMesh smoothed = noisy;
  f.run({{{"type", "normals"}, {"params", {{"source", "existing"}, {"smoothing_iterations", 5}}}}}, smoothed);
  const auto [smooth_mean, smooth_max] = deviation(smoothed);
  MESSAGE("noisy normals: mean " << noisy_mean << " max " << noisy_max << " deg; after 5 smoothing passes mean "
                                 << smooth_mean << " max " << smooth_max);
  CHECK(noisy_mean > 5);
  CHECK(smooth_mean < 0.5 * noisy_mean);
  CHECK(smooth_max < noisy_max);
}
