// Post-processing steps (surfrec::post) on surfaces reconstructed by the real pipeline.
#include <doctest/doctest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "post/mesh_metrics.hpp"
#include "post/post_fixtures.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/post/openmesh_steps.hpp"
#include "surfrec/recon/reconstruct.hpp"
#include "surfrec/recon/reconstructor.hpp"

using namespace surfrec;
using nlohmann::json;

namespace {
// The decimators this build has: OpenMesh's only where its plugin was built.
std::vector<std::string> decimate_methods() {
#if SURFREC_TEST_OPENMESH_PLUGIN
  return {"qem", "openmesh"};
#else
  return {"qem"};
#endif
}
}  // namespace

namespace {

const bool registered = (test::register_post_steps_once(), true);

config::Settings settings(float r, double cube, json steps = json::array()) { return test::post_settings(r, cube, std::move(steps)); }

/// A raw reconstruction with everything a post step needs (PostInput points into it).
struct Scene {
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
};

Scene reconstruct(ParticleSet particles, float r, double cube) {
  Scene s{std::move(particles), settings(r, cube), {}, {}, {}};
  s.table = s.settings.pipeline.kernel->make_table(s.settings.pipeline.params.smoothing_length);
  s.rec = recon::reconstruct_surface(s.particles, s.settings.pipeline);
  return s;
}

/// Runs the steps of a postprocess list (validated by build_settings) on `mesh`.
void run_steps(const json& steps, TriangleMesh& mesh, const Scene& scene, Context& ctx = null_context()) {
  const auto& p = scene.settings.pipeline.params;
  const config::Settings s = settings(p.particle_radius, p.cube_size / p.particle_radius, steps);
  for (const auto& step : s.pipeline.post_steps) step->apply(mesh, scene.input(), ctx);
}

const Vec3f kCentre{0.31f, -0.12f, 0.57f};

Scene sphere_scene(float R = 0.3f, float r = 0.025f, double cube = 1.0, unsigned seed = 11) {
  return reconstruct(test::jittered_sphere(R, r, kCentre, 0.1f, seed), r, cube);
}

std::string config_error(const json& steps) {
  try {
    settings(0.025f, 1.0, steps);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("post: every step is registered and describes its parameters") {
  const auto names = post::post_step_registry().names();
  CHECK(names == std::vector<std::string>{"barnacles", "cleanup", "clip_box", "decimate", "laplacian", "mc_cleanup", "normals", "quads", "taubin", "transfer_attributes"});
  for (const auto& name : names) {
    CAPTURE(name);
    config::ParamReader reader(json::object(), "/postprocess/0/params");
    const auto step = post::post_step_registry().find(name)->factory(reader);
    CHECK(step->name() == name);
    CHECK(!reader.infos().empty());
    for (const auto& info : reader.infos()) CHECK(!info.description.empty());
  }
}

TEST_CASE("post: an unknown step, parameter or out-of-range value is a ConfigError listing the valid ones") {
  CHECK(config_error({{{"type", "smooth"}}}) ==
        "/postprocess/0/type: unknown type \"smooth\"; valid: barnacles, cleanup, clip_box, decimate, laplacian, mc_cleanup, normals, quads, taubin, transfer_attributes");
  CHECK(config_error({{{"type", "taubin"}}, {{"type", "taubin"}, {"params", {{"iters", 3}}}}}) ==
        "/postprocess/1/params/iters: unknown parameter; valid: iterations, lambda, mu, weighting, full_weight_neighbors, feature_normalization");
  CHECK(config_error({{{"type", "decimate"}, {"params", {{"ratio", 0.1}, {"max_eror", 1}}}}})
            .find("/postprocess/0/params/max_eror: unknown parameter; valid: method, ratio, triangles, max_error") == 0);
  CHECK(config_error({{{"type", "laplacian"}, {"params", {{"lambda", 1.5}}}}}) ==
        "/postprocess/0/params/lambda: value 1.5 is outside (0.0, 1.0]");
  CHECK(config_error({{{"type", "taubin"}, {"params", {{"lambda", 0.5}, {"mu", -0.4}}}}}) ==
        "/postprocess/0/params/mu: value -0.4 is outside [-1.0, -0.5]");
  CHECK(config_error({{{"type", "taubin"}, {"params", {{"iterations", 2.5}}}}}).find("/postprocess/0/params/iterations: must be an integer") == 0);
  CHECK(config_error({{{"type", "taubin"}, {"params", {{"weighting", "cotan"}}}}}) ==
        "/postprocess/0/params/weighting: must be one of uniform, neighbor_count, feature, got \"cotan\"");
  CHECK(config_error({{{"type", "decimate"}, {"params", {{"ratio", 0}}}}}).find("/postprocess/0/params/ratio: value 0") == 0);
  CHECK(config_error({{{"type", "cleanup"}, {"params", {{"min_triangles", -1}}}}}).find("/postprocess/0/params/min_triangles") == 0);
  CHECK(config_error({{{"type", "transfer_attributes"}, {"params", {{"attributes", 5}}}}}) ==
        "/postprocess/0/params/attributes: must be \"all\" or a non-empty list of names, got 5");
  CHECK(config_error({{{"type", "transfer_attributes"}, {"params", {{"attributes", json::array()}}}}}).find("/postprocess/0/params/attributes") == 0);
  CHECK(config_error({{{"type", "transfer_attributes"}, {"params", {{"attributes", {"velocity"}}}}}}).empty());
  CHECK(config_error(json::array({"taubin", "decimate"})).empty());  // a bare name is {"type": name}

  // The effective config lists every parameter with its default.
  const auto s = settings(0.025f, 1.0, {{{"type", "taubin"}, {"params", {{"lambda", 0.6}}}}, {{"type", "transfer_attributes"}, {"params", {{"attributes", {"velocity", "density"}}}}}});
  const json& p = s.effective["postprocess"][0]["params"];
  CHECK(p["lambda"] == 0.6);
  CHECK(p["iterations"] == 10);
  CHECK(std::abs(p["mu"].get<double>() - 1.0 / (0.1 - 1.0 / 0.6)) < 1e-12);
  CHECK(p["weighting"] == "uniform");
  CHECK(s.effective["postprocess"][1]["params"]["attributes"] == json({"velocity", "density"}));
}

TEST_CASE("post: configs/smooth_decimate.json is a valid configuration") {
  const json cfg = config::load_json_file(std::filesystem::path(SURFREC_SOURCE_DIR) / "configs/smooth_decimate.json");
  const config::Settings s = config::build_settings(cfg);
  REQUIRE(s.pipeline.post_steps.size() == 4);
  CHECK(s.pipeline.post_steps[1]->name() == "taubin");
  CHECK(s.effective["postprocess"] == cfg["postprocess"]);  // every parameter spelled out
}

TEST_CASE("post: smoothing, decimation and cleanup keep a closed manifold sphere closed and manifold") {
  const Scene scene = sphere_scene();
  const TriangleMesh& raw = scene.rec.mesh;
  REQUIRE(analyze_topology(raw).closed_manifold());
  REQUIRE(analyze_topology(raw).components == 1);
  const json cases = json::array({
      {{{"type", "laplacian"}, {"params", {{"iterations", 20}}}}},
      {{{"type", "taubin"}, {"params", {{"iterations", 20}}}}},
      {{{"type", "taubin"}, {"params", {{"weighting", "neighbor_count"}}}}},
      {{{"type", "decimate"}, {"params", {{"ratio", 0.1}}}}},
      {{{"type", "decimate"}, {"params", {{"ratio", 0.02}, {"max_error", 0}, {"aspect_ratio", 0}}}}},
      {{{"type", "decimate"}, {"params", {{"ratio", 0.3}, {"normal_deviation", 60}}}}},
      {{{"type", "cleanup"}}},
      {{{"type", "cleanup"}}, {{"type", "taubin"}}, {{"type", "decimate"}, {"params", {{"ratio", 0.2}}}}},
  });
  for (const auto& steps : cases) {
    CAPTURE(steps.dump());
    TriangleMesh mesh = raw;
    run_steps(steps, mesh, scene);
    const MeshTopology topo = analyze_topology(mesh);
    MESSAGE(steps.dump() << ": " << raw.triangle_count() << " -> " << mesh.triangle_count() << " triangles");
    CHECK(topo.closed_manifold());
    CHECK(topo.components == 1);
    CHECK(signed_volume(mesh) > 0);
    REQUIRE(mesh.normals.size() == mesh.vertices.size());
    std::size_t outward = 0;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) outward += dot(mesh.normals[v], mesh.vertices[v] - kCentre) > 0;
    CHECK(outward == mesh.vertices.size());
  }
}

TEST_CASE("post: Taubin keeps the volume of a reconstructed sphere within 1 % and reduces its curvature variance") {
  // Curvature: per-vertex mean curvature H from the cotangent Laplacian (mesh_metrics.hpp), 1/R on
  // a sphere. Its variance over the vertices, plain and weighted by vertex area (the plain one is
  // dominated by the tiny triangles Marching Cubes makes near grid corners, the weighted one by
  // the bumps of the surface itself).
  const float R = 0.3f;
  const Scene scene = sphere_scene(R);
  const TriangleMesh& raw = scene.rec.mesh;
  const double v0 = signed_volume(raw);
  struct Measure {
    double volume_change;
    test::Stats plain, weighted;
  };
  auto measure = [&](const TriangleMesh& m) {
    const auto H = test::mean_curvature(m);
    return Measure{signed_volume(m) / v0 - 1, test::stats_of(H), test::stats_of(H, test::vertex_areas(m))};
  };
  const Measure before = measure(raw);
  MESSAGE("sphere R = " << R << ", " << raw.triangle_count() << " triangles, 1/R = " << 1 / R << "; raw: H = "
                        << before.weighted.mean << ", std " << std::sqrt(before.plain.variance) << " (area-weighted "
                        << std::sqrt(before.weighted.variance) << ")");
  for (const int iterations : {10, 30}) {
    CAPTURE(iterations);
    TriangleMesh taubin = raw, laplace = raw;
    run_steps({{{"type", "taubin"}, {"params", {{"iterations", iterations}}}}}, taubin, scene);
    run_steps({{{"type", "laplacian"}, {"params", {{"iterations", iterations}}}}}, laplace, scene);
    const Measure t = measure(taubin), l = measure(laplace);
    MESSAGE("taubin x" << iterations << ": volume " << 100 * t.volume_change << " %, H = " << t.weighted.mean << ", std "
                       << std::sqrt(t.plain.variance) << " (area-weighted " << std::sqrt(t.weighted.variance)
                       << "); variance ratio " << t.plain.variance / before.plain.variance << " (area-weighted "
                       << t.weighted.variance / before.weighted.variance << ")");
    MESSAGE("laplacian x" << iterations << ": volume " << 100 * l.volume_change << " %");
    CHECK(std::abs(t.volume_change) < 0.01);
    CHECK(t.plain.variance < 0.5 * before.plain.variance);
    CHECK(t.weighted.variance < 0.9 * before.weighted.variance);
    CHECK(std::abs(t.weighted.mean - 1 / R) < 0.05 / R);
    CHECK(std::abs(l.volume_change) > 2 * std::abs(t.volume_change));  // plain Laplacian shrinks
  }
}

TEST_CASE("post: decimation to 10 % lands near the target, every original vertex within half a cube of the result") {
  const Scene scene = sphere_scene(0.4f, 0.025f, 0.75);
  const TriangleMesh& raw = scene.rec.mesh;
  const float cube = scene.settings.pipeline.params.cube_size;
  // OpenMesh reaches 10 % within the default bound of half a cube; surfrec's own decimator stops
  // within 7 % above it there (the bound refuses the rest). The bound is one-sided (every original
  // vertex lies within it of the result); the sampled two-sided distance is checked against it for
  // OpenMesh and against twice it for qem, whose triangles sag further on this coarse sphere.
  for (const json& params : {json{{"method", "openmesh"}, {"ratio", 0.1}},
                             json{{"method", "qem"}, {"ratio", 0.1}},
                             json{{"method", "qem"}, {"triangles", raw.triangle_count() / 10}}}) {
    const auto methods = decimate_methods();
    if (std::find(methods.begin(), methods.end(), params["method"].get<std::string>()) == methods.end()) continue;
    CAPTURE(params.dump());
    TriangleMesh mesh = raw;
    run_steps({{{"type", "decimate"}, {"params", params}}}, mesh, scene);
    const double target = 0.1 * static_cast<double>(raw.triangle_count());
    const double bound = 0.5 * cube;
    const double d = test::hausdorff(raw, mesh, cube);
    TriangleMesh raw_points;  // the original vertices as degenerate "triangles", sampled once each
    raw_points.vertices = raw.vertices;
    for (std::uint32_t v = 0; v < raw.vertices.size(); ++v) raw_points.triangles.push_back({v, v, v});
    const double d_vertices = test::one_sided_hausdorff(raw_points, mesh, cube, 1);
    MESSAGE(raw.triangle_count() << " -> " << mesh.triangle_count() << " triangles (target " << target
                                 << "), two-sided Hausdorff " << d / cube << " cube sizes, original vertices within "
                                 << d_vertices / cube);
    CHECK(std::abs(static_cast<double>(mesh.triangle_count()) - target) <= (params["method"] == "qem" ? 0.07 : 0.01) * target);
    CHECK(d_vertices <= bound * 1.001);
    CHECK(d < (params["method"] == "qem" ? 2 : 1) * bound);
    CHECK(analyze_topology(mesh).closed_manifold());
    CHECK(std::abs(signed_volume(mesh) / signed_volume(raw) - 1) < 0.01);
  }
}

TEST_CASE("post: decimation stops at max_error, measured from the original vertices") {
  const Scene scene = sphere_scene(0.4f, 0.025f, 0.75);
  const TriangleMesh& raw = scene.rec.mesh;
  const float cube = scene.settings.pipeline.params.cube_size;
  for (const std::string& method : decimate_methods()) {
    CAPTURE(method);
    TriangleMesh loose = raw, tight = raw;
    run_steps({{{"type", "decimate"}, {"params", {{"method", method}, {"ratio", 0.01}, {"max_error", 0}}}}}, loose, scene);
    run_steps({{{"type", "decimate"}, {"params", {{"method", method}, {"ratio", 0.01}, {"max_error", 0.05}}}}}, tight, scene);
    TriangleMesh raw_points;  // the original vertices as degenerate "triangles", sampled once each
    raw_points.vertices = raw.vertices;
    for (std::uint32_t v = 0; v < raw.vertices.size(); ++v) raw_points.triangles.push_back({v, v, v});
    const double d_tight = test::one_sided_hausdorff(raw_points, tight, cube, 1);
    MESSAGE(method << ", ratio 0.01: unlimited " << loose.triangle_count() << " triangles; max_error 0.05 cubes "
                   << tight.triangle_count() << " triangles, vertex distance " << d_tight / cube << " cubes");
    CHECK(tight.triangle_count() > loose.triangle_count());
    CHECK(d_tight <= 0.05 * cube * 1.001);
    CHECK(analyze_topology(tight).closed_manifold());
    CHECK(analyze_topology(loose).closed_manifold());
  }
}

TEST_CASE("post: both decimators keep a reconstructed sphere's volume within 1 % at a quarter of its triangles") {
  const Scene scene = sphere_scene(0.4f, 0.025f, 0.75);
  const TriangleMesh& raw = scene.rec.mesh;
  for (const std::string& method : decimate_methods()) {
    CAPTURE(method);
    TriangleMesh mesh = raw;
    run_steps({{{"type", "decimate"}, {"params", {{"method", method}, {"ratio", 0.25}}}}}, mesh, scene);
    const double change = signed_volume(mesh) / signed_volume(raw) - 1;
    MESSAGE(method << ": " << raw.triangle_count() << " -> " << mesh.triangle_count() << ", volume change " << 100 * change << " %");
    CHECK(std::abs(static_cast<double>(mesh.triangle_count()) - 0.25 * static_cast<double>(raw.triangle_count())) <= 2);
    CHECK(std::abs(change) < 0.01);
    CHECK(analyze_topology(mesh).closed_manifold());
  }
}

TEST_CASE("post: the qem decimator's tiles give the same mesh on 1 and 2 threads") {
  // A sphere large enough for the tiled path (over 20000 triangles).
  const Scene scene = sphere_scene(0.4f, 0.01f, 0.75);
  REQUIRE(scene.rec.mesh.triangle_count() > 20000);
  TriangleMesh one = scene.rec.mesh, two = scene.rec.mesh;
  // With the error bound (its default, stated): the filing of the original vertices is compared too.
  const json steps = {{{"type", "decimate"}, {"params", {{"ratio", 0.2}, {"max_error", 0.5}}}}};
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  run_steps(steps, one, scene);
  omp_set_num_threads(2);
  run_steps(steps, two, scene);
  omp_set_num_threads(threads);
  MESSAGE(scene.rec.mesh.triangle_count() << " -> " << one.triangle_count() << " (1 thread), " << two.triangle_count() << " (2 threads)");
  CHECK(analyze_topology(one).closed_manifold());
  CHECK(analyze_topology(two).closed_manifold());
  CHECK(std::abs(static_cast<double>(two.triangle_count()) - 0.2 * static_cast<double>(scene.rec.mesh.triangle_count())) <= 2);
  CHECK(one.triangles == two.triangles);
  CHECK(one.vertices == two.vertices);
}

TEST_CASE("post: a linear velocity field is reproduced on the surface within the SPH interpolation error") {
  const float r = 0.025f, R = 0.3f;
  ParticleSet particles = test::jittered_sphere(R, r, kCentre, 0.1f, 5);
  // v(x) = A x + b, and a constant scalar.
  const double A[3][3] = {{0.5, -1.0, 0.25}, {2.0, 0.1, -0.7}, {-0.3, 0.8, 1.2}};
  const double b[3] = {1.0, -2.0, 0.5};
  auto field = [&](Vec3f x, int i) { return A[i][0] * x.x + A[i][1] * x.y + A[i][2] * x.z + b[i]; };
  Attribute velocity{"velocity", ScalarType::Float32, 3, {}, {}}, constant{"temperature", ScalarType::Float32, 1, {}, {}};
  Attribute id{"id", ScalarType::Int32, 1, {}, {}};
  for (std::size_t j = 0; j < particles.size(); ++j) {
    for (int i = 0; i < 3; ++i) velocity.floats.push_back(static_cast<float>(field(particles.positions[j], i)));
    constant.floats.push_back(293.5f);
    id.ints.push_back(static_cast<std::int32_t>(j));
  }
  particles.attributes = {velocity, constant, id};

  // After smoothing, so that vertices are off the Φ = 0 samples of the grid.
  const Scene scene = reconstruct(particles, r, 1.0);
  TriangleMesh mesh = scene.rec.mesh;
  run_steps({{{"type", "taubin"}}, {{"type", "transfer_attributes"}}}, mesh, scene);
  const Attribute* v = mesh.attribute("velocity");
  const Attribute* t = mesh.attribute("temperature");
  REQUIRE(v);
  REQUIRE(t);
  CHECK(mesh.attribute("id") == nullptr);  // "all" takes float attributes only
  CHECK(v->components == 3);
  REQUIRE(v->size() == mesh.vertex_count());

  // Shepard interpolation of a linear field gives A x̄(v) + b, with x̄(v) the Σ W/ρ-weighted mean
  // of the neighbour positions: exact for constants, and off by A (x̄(v) − v) for linear fields.
  // At the surface the neighbours all lie inside, so |x̄(v) − v| is a fraction of the kernel support
  // 2h: the tolerance is ‖A‖₂ · h (h = smoothing length), and we check the exact expression too.
  const kernels::KernelTable& table = scene.table;
  const double h = scene.settings.pipeline.params.smoothing_length;
  double norm_a = 0;  // Frobenius norm ≥ spectral norm
  for (auto& row : A)
    for (double x : row) norm_a += x * x;
  norm_a = std::sqrt(norm_a);
  double worst_error = 0, worst_vs_reference = 0, worst_constant = 0, worst_offset = 0;
  for (std::size_t i = 0; i < mesh.vertex_count(); i += 7) {
    const Vec3f x = mesh.vertices[i];
    double wsum = 0, mean[3] = {0, 0, 0};
    for (std::size_t j = 0; j < particles.size(); ++j) {
      const float d2 = squared_norm(x - particles.positions[j]);
      const double w = table.value(d2) / scene.rec.densities[j];
      wsum += w;
      mean[0] += w * particles.positions[j].x, mean[1] += w * particles.positions[j].y, mean[2] += w * particles.positions[j].z;
    }
    REQUIRE(wsum > 0);
    const Vec3f centroid{static_cast<float>(mean[0] / wsum), static_cast<float>(mean[1] / wsum), static_cast<float>(mean[2] / wsum)};
    worst_offset = std::max(worst_offset, static_cast<double>(norm(centroid - x)));
    for (int c = 0; c < 3; ++c) {
      worst_error = std::max(worst_error, std::abs(v->value(i, c) - field(x, c)));
      worst_vs_reference = std::max(worst_vs_reference, std::abs(v->value(i, c) - field(centroid, c)));
    }
    worst_constant = std::max(worst_constant, std::abs(t->value(i) - 293.5));
  }
  MESSAGE("linear field: max |v - (Ax + b)| = " << worst_error << ", tolerance ||A|| h = " << norm_a * h
                                                << "; max |x_bar - v| = " << worst_offset / h << " h");
  MESSAGE("max |v - (A x_bar + b)| = " << worst_vs_reference << ", constant field max error " << worst_constant);
  CHECK(worst_error < norm_a * h);
  CHECK(worst_vs_reference < 2e-4);
  CHECK(worst_constant < 1e-3);

  // Named attributes, ints included; an unknown name is an error naming what exists.
  TriangleMesh copy = scene.rec.mesh;
  run_steps({{{"type", "transfer_attributes"}, {"params", {{"attributes", {"id"}}}}}}, copy, scene);
  REQUIRE(copy.attributes.size() == 1);
  CHECK(copy.attributes[0].type == ScalarType::Float32);
  try {
    run_steps({{{"type", "transfer_attributes"}, {"params", {{"attributes", {"pressure"}}}}}}, copy, scene);
    FAIL("expected InvalidInput");
  } catch (const InvalidInput& e) {
    CHECK(std::string(e.what()) ==
          "transfer_attributes: the particles have no attribute \"pressure\"; they have: velocity, temperature, id");
  }
}

TEST_CASE("post: cleanup removes exactly the components below the threshold and keeps spray by default") {
  const float r = 0.025f;
  ParticleSet particles = test::jittered_sphere(0.3f, r, {0, 0, 0}, 0.1f, 1);
  auto add = [&](const ParticleSet& more) {
    particles.positions.insert(particles.positions.end(), more.positions.begin(), more.positions.end());
  };
  add(test::jittered_sphere(0.12f, r, {1.0f, 0, 0}, 0.1f, 2));  // medium blob
  add(test::jittered_sphere(0.06f, r, {0, 1.0f, 0}, 0.1f, 3));  // small blob
  particles.positions.push_back({0, 0, 1.0f});                   // one stray particle
  particles.positions.push_back({0.7f, 0.7f, 0});                // a pair of them
  particles.positions.push_back({0.7f + 2 * r, 0.7f, 0});
  const Scene scene = reconstruct(particles, r, 1.0);
  const auto before = test::components_of(scene.rec.mesh);
  REQUIRE(before.size() == 5);
  for (const auto& c : before) MESSAGE("component: " << c.triangles << " triangles, volume " << c.volume / std::pow(2 * r, 3) << " (2r)^3");

  // Default cleanup keeps every component (it only merges the few vertices Marching Cubes puts
  // within 1e-4 cubes of each other near grid corners, dropping the slivers between them).
  TriangleMesh kept = scene.rec.mesh;
  run_steps({{{"type", "cleanup"}}}, kept, scene);
  const auto baseline = test::components_of(kept);
  REQUIRE(baseline.size() == 5);
  CHECK(analyze_topology(kept).closed_manifold());
  MESSAGE("default cleanup: " << scene.rec.mesh.triangle_count() << " -> " << kept.triangle_count() << " triangles");

  for (std::size_t k = 1; k < before.size(); ++k) {
    // A threshold between the k-th and (k+1)-th smallest component, by triangles and by volume.
    const auto min_triangles = static_cast<long long>((baseline[k - 1].triangles + baseline[k].triangles) / 2);
    const double min_volume = 0.5 * (baseline[k - 1].volume + baseline[k].volume) / std::pow(2 * r, 3);
    for (const json& params : {json{{"min_triangles", min_triangles}}, json{{"min_volume", min_volume}}}) {
      CAPTURE(params.dump());
      TriangleMesh mesh = scene.rec.mesh;
      run_steps({{{"type", "cleanup"}, {"params", params}}}, mesh, scene);
      const auto after = test::components_of(mesh);
      REQUIRE(after.size() == before.size() - k);
      for (std::size_t i = 0; i < after.size(); ++i) CHECK(after[i].triangles == baseline[k + i].triangles);
      CHECK(analyze_topology(mesh).closed_manifold());
      CHECK(mesh.normals.size() == mesh.vertices.size());
    }
  }
}

TEST_CASE("post: cleanup merges duplicate vertices and drops degenerate and duplicate triangles") {
  // An octahedron with every triangle on its own three vertices, plus junk.
  const TriangleMesh octa = test::octahedron();
  TriangleMesh soup;
  for (const auto& t : octa.triangles) {
    const auto base = static_cast<std::uint32_t>(soup.vertices.size());
    for (std::uint32_t v : t) soup.vertices.push_back(octa.vertices[v] + Vec3f{1e-7f, 0, 0} * static_cast<float>(base % 3));
    soup.triangles.push_back({base, base + 1, base + 2});
  }
  Attribute tag{"tag", ScalarType::Float32, 1, std::vector<float>(soup.vertices.size(), 1.0f), {}};
  soup.attributes.push_back(tag);
  soup.triangles.push_back({0, 0, 1});            // repeats a vertex
  soup.triangles.push_back(soup.triangles[2]);    // exact duplicate
  soup.triangles.push_back({5, 4, 3});            // triangle 1 reversed, i.e. a fin with its duplicate
  soup.triangles.push_back({3, 4, 5});
  soup.vertices.push_back({9, 9, 9});             // unused
  soup.attributes[0].floats.push_back(2.0f);
  REQUIRE(!analyze_topology(soup).closed_manifold());

  post::PostInput input{nullptr, {}, nullptr, 0.025f, 0.025f};
  const config::Settings s = settings(0.025f, 1.0, {{{"type", "cleanup"}}});
  s.pipeline.post_steps[0]->apply(soup, input, null_context());
  CHECK(soup.vertex_count() == 6);
  CHECK(soup.triangle_count() == 8);
  CHECK(analyze_topology(soup).closed_manifold());
  CHECK(std::abs(signed_volume(soup) - signed_volume(octa)) < 1e-6);
  REQUIRE(soup.attribute("tag"));
  CHECK(soup.attribute("tag")->size() == 6);
}

TEST_CASE("post: decimating a pinched vertex: OpenMesh warns and keeps going, qem leaves the vertex alone") {
  // Two octahedra touching at one vertex: a vertex with two separate fans.
  TriangleMesh mesh = test::octahedron();
  const TriangleMesh second = test::octahedron();
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  for (const Vec3f& v : second.vertices) mesh.vertices.push_back(v + Vec3f{2, 0, 0});
  for (auto t : second.triangles) {
    for (auto& v : t) v = (v == 1) ? 0u : v + base;  // its vertex (-1,0,0)+2 is the first one's (1,0,0)
    mesh.triangles.push_back(t);
  }
  mesh.normals.clear();
  struct Recorder : Context {
    std::vector<std::string> warnings;
    void warn(std::string_view m) override { warnings.emplace_back(m); }
  } ctx;
  const post::PostInput input{nullptr, {}, nullptr, 0.025f, 0.025f};
  const TriangleMesh pinched = mesh;
  for (const std::string& method : decimate_methods()) {
    CAPTURE(method);
    mesh = pinched;
    ctx.warnings.clear();
    const config::Settings s =
        settings(0.025f, 1.0, {{{"type", "decimate"}, {"params", {{"method", method}, {"ratio", 0.5}, {"max_error", 0}}}}});
    const std::size_t before = mesh.triangle_count();
    s.pipeline.post_steps[0]->apply(mesh, input, ctx);
    MESSAGE(before << " -> " << mesh.triangle_count() << " triangles; warnings: " << (ctx.warnings.empty() ? "" : ctx.warnings[0]));
    if (method == "openmesh") {
      REQUIRE(ctx.warnings.size() == 1);
      CHECK(ctx.warnings[0].find("kept apart") != std::string::npos);
    } else {
      CHECK(ctx.warnings.empty());
      // The pinched vertex (position (1, 0, 0)) still joins both octahedra.
      bool left = false, right = false;
      for (const auto& t : mesh.triangles) {
        if (mesh.vertices[t[0]] != Vec3f{1, 0, 0} && mesh.vertices[t[1]] != Vec3f{1, 0, 0} && mesh.vertices[t[2]] != Vec3f{1, 0, 0}) continue;
        for (std::uint32_t v : t) left |= mesh.vertices[v].x < 0.5f, right |= mesh.vertices[v].x > 1.5f;
      }
      CHECK((left && right));
    }
    CHECK(mesh.triangle_count() <= before);
    CHECK(analyze_topology(mesh).nonmanifold_edges == 0);
    CHECK(mesh.normals.size() == mesh.vertices.size());
  }
}

TEST_CASE("post: neighbour-count weighting smooths a lone droplet less than the bulk") {
  const float r = 0.025f;
  ParticleSet particles = test::jittered_sphere(0.3f, r, {0, 0, 0}, 0.1f, 1);
  particles.positions.push_back({0, 0, 0.6f});  // a droplet of one particle
  const Scene scene = reconstruct(particles, r, 0.5);
  auto droplet_volume = [](const TriangleMesh& m) { return test::components_of(m).front().volume; };
  const double v0 = droplet_volume(scene.rec.mesh);
  TriangleMesh uniform = scene.rec.mesh, weighted = scene.rec.mesh;
  run_steps({{{"type", "laplacian"}, {"params", {{"iterations", 20}}}}}, uniform, scene);
  run_steps({{{"type", "laplacian"}, {"params", {{"iterations", 20}, {"weighting", "neighbor_count"}}}}}, weighted, scene);
  const double vu = droplet_volume(uniform), vw = droplet_volume(weighted);
  MESSAGE("droplet volume: raw " << v0 << ", uniform Laplacian " << vu / v0 << " of it, neighbour-weighted " << vw / v0);
  CHECK(vw > vu);
  CHECK(vw > 0.8 * v0);
  // The bulk sphere is smoothed the same way by both (its vertices see many particles).
  const auto bu = test::components_of(uniform).back().volume, bw = test::components_of(weighted).back().volume;
  CHECK(std::abs(bw / bu - 1) < 0.01);
}

TEST_CASE("post: the pipeline records a stage per step, and cancellation stops a step") {
  const float r = 0.025f;
  const ParticleSet particles = test::jittered_sphere(0.2f, r, kCentre, 0.1f, 3);
  const auto s = settings(r, 1.0, {{{"type", "cleanup"}}, {{"type", "taubin"}}, {{"type", "decimate"}, {"params", {{"ratio", 0.5}}}}});
  const auto rec = recon::reconstruct_surface(particles, s.pipeline);
  std::vector<std::string> names;
  for (const auto& st : rec.stats.stages) names.push_back(st.name);
  REQUIRE(names.size() >= 3);
  CHECK(std::vector<std::string>(names.end() - 3, names.end()) == std::vector<std::string>{"post:cleanup", "post:taubin", "post:decimate"});
  const auto& extraction = rec.stats.stages[rec.stats.stages.size() - 4];
  const auto& last = rec.stats.stages.back();
  CHECK(last.triangles == rec.mesh.triangle_count());
  CHECK(std::abs(static_cast<double>(last.triangles) - 0.5 * static_cast<double>(extraction.triangles)) <= 2);
  CHECK(last.peak_rss_bytes > 0);

  Context cancelled;
  cancelled.request_cancel();
  ParticleSet with_velocity = particles;
  with_velocity.attributes.push_back({"velocity", ScalarType::Float32, 3, std::vector<float>(3 * particles.size(), 1.0f), {}});
  const Scene scene = reconstruct(with_velocity, r, 1.0);
  for (const std::string type : {"taubin", "decimate", "cleanup", "transfer_attributes"}) {
    CAPTURE(type);
    TriangleMesh mesh = scene.rec.mesh;
    CHECK_THROWS_AS(run_steps({{{"type", type}}}, mesh, scene, cancelled), Cancelled);
  }
}

TEST_CASE("post: shared data: damsmall frame 12 stays closed and manifold through cleanup, Taubin and decimation") {
  const auto data = test::require_shared_data("post damsmall");
  if (!data) return;
  const auto file = *data / "sph/damsmall/bgeo/ParticleData_Fluid_12.bgeo";
  const config::Settings s = [] {
    json cfg = config::default_config();
    cfg["particle_radius"] = 0.016;
    cfg["postprocess"] = {{{"type", "cleanup"}}, {{"type", "taubin"}}, {{"type", "decimate"}, {"params", {{"ratio", 0.25}}}},
                          {{"type", "transfer_attributes"}, {"params", {{"attributes", {"velocity"}}}}}};
    return config::build_settings(cfg);
  }();
  const ParticleSet particles = io::read_particles(file);
  const auto rec = recon::reconstruct_surface(particles, s.pipeline);
  const auto& stages = rec.stats.stages;
  const auto& extraction = stages[stages.size() - 5];
  MESSAGE("damsmall 12: " << extraction.triangles << " -> " << rec.mesh.triangle_count() << " triangles");
  const MeshTopology topo = analyze_topology(rec.mesh);
  CHECK(topo.closed_manifold());
  CHECK(rec.mesh.attribute("velocity"));
}

TEST_CASE("post: configs/splashsurf_post.json is valid and keeps a sphere closed, with fewer triangles and unit normals") {
  const json cfg = config::load_json_file(std::filesystem::path(SURFREC_SOURCE_DIR) / "configs/splashsurf_post.json");
  const config::Settings s = config::build_settings(cfg);
  REQUIRE(s.pipeline.post_steps.size() == 3);
  CHECK(s.pipeline.post_steps[0]->name() == "mc_cleanup");
  const Scene scene = sphere_scene();
  TriangleMesh mesh = scene.rec.mesh;
  run_steps(cfg["postprocess"], mesh, scene);
  MESSAGE("sphere: " << scene.rec.mesh.triangle_count() << " -> " << mesh.triangle_count() << " triangles");
  CHECK(mesh.triangle_count() < scene.rec.mesh.triangle_count());
  CHECK(analyze_topology(mesh).closed_manifold());
  REQUIRE(mesh.normals.size() == mesh.vertices.size());
  for (const Vec3f& n : mesh.normals) CHECK(std::abs(norm(n) - 1) < 1e-4f);
}

TEST_CASE("post: shared data: every dataset stays closed and manifold through the splashsurf pipeline and decimation") {
  const auto data = test::require_shared_data("post splashsurf pipeline");
  if (!data) return;
  json cfg = config::load_json_file(std::filesystem::path(SURFREC_SOURCE_DIR) / "configs/splashsurf_post.json");
  cfg["postprocess"].push_back({{"type", "decimate"}, {"params", {{"ratio", 0.25}}}});
  std::vector<std::pair<std::filesystem::path, double>> files{{*data / "sph/damsmall/bgeo/ParticleData_Fluid_12.bgeo", 0.016}};
  for (const auto& entry : std::filesystem::directory_iterator(*data / "splashsurf")) {
    const auto ext = entry.path().extension();
    if (ext == ".vtk" || ext == ".bgeo" || ext == ".vtu") files.emplace_back(entry.path(), 0.025);
  }
  std::sort(files.begin(), files.end());
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // Sanitizer builds run ten times slower: every third dataset there, all of them in the others.
  std::vector<std::pair<std::filesystem::path, double>> some;
  for (std::size_t k = 0; k < files.size(); k += 3) some.push_back(files[k]);
  files = std::move(some);
#endif
  for (const auto& [file, r] : files) {
    CAPTURE(file);
    cfg["particle_radius"] = r;
    const config::Settings s = config::build_settings(cfg);
    const auto rec = recon::reconstruct_surface(io::read_particles(file), s.pipeline);
    const MeshTopology topo = analyze_topology(rec.mesh);
    MESSAGE(file.filename().string() << ": " << rec.mesh.triangle_count() << " triangles, " << topo.components << " components");
    CHECK(topo.closed_manifold());
    CHECK(rec.mesh.triangle_count() > 0);
  }
}

TEST_CASE("post: a step that reads the particles keeps them through an early release") {
  const ParticleSet original = test::jittered_sphere(0.25f, 0.025f, {}, 0.1f, 3);
  json cfg = config::default_config();
  cfg["particle_radius"] = 0.025;
  cfg["postprocess"] =
      json::array({{{"type", "laplacian"}, {"params", {{"iterations", 3}, {"weighting", "neighbor_count"}}}}});
  recon::Reconstructor smoothing(cfg);
  ParticleSet particles = original;
  int released = 0;
  const auto smoothed = smoothing.reconstruct(particles, recon::EarlyRelease{[&] { ++released; }, true});
  CHECK(released == 0);
  CHECK(particles.size() == original.size());
  const auto reference = smoothing.reconstruct(original);
  CHECK(smoothed.mesh.triangles == reference.mesh.triangles);
  CHECK(smoothed.mesh.vertices == reference.mesh.vertices);
}

#if !SURFREC_TEST_OPENMESH_PLUGIN
TEST_CASE("post: a build without the OpenMesh plugin says so when decimate's method \"openmesh\" runs") {
  const Scene scene = sphere_scene(0.4f, 0.025f, 0.75);
  TriangleMesh mesh = scene.rec.mesh;
  CHECK_THROWS_WITH_AS(run_steps({{{"type", "decimate"}, {"params", {{"method", "openmesh"}, {"ratio", 0.5}}}}}, mesh, scene),
                       doctest::Contains("this build has no OpenMesh plugin"), InvalidInput);
}
#endif
