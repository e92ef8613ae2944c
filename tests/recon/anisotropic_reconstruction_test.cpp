// The `anisotropic` level set through the whole pipeline: its isotropic limit is `sph`, a jittered
// sphere stays one closed surface of the right size, a sparse one-particle-thick sheet stays one
// closed piece, degenerate inputs give finite meshes.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "helpers/synthetic.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/recon/reconstructor.hpp"

using nlohmann::json;
using namespace surfrec;

namespace {
constexpr float r = 0.025f;

TriangleMesh reconstruct(const ParticleSet& particles, const json& level_set, double cube = 0.5) {
  json cfg = config::default_config();
  cfg["particle_radius"] = r;
  cfg["cube_size"] = cube;
  cfg["level_set"] = level_set;
  recon::Reconstructor reconstructor(cfg);
  return reconstructor.reconstruct(particles).mesh;
}

double mean_radius(const TriangleMesh& mesh, Vec3f centre) {
  double sum = 0;
  for (const Vec3f& v : mesh.vertices) sum += norm(v - centre);
  return sum / static_cast<double>(mesh.vertices.size());
}

long long euler_characteristic(const TriangleMesh& mesh, const MeshTopology& t) {
  return static_cast<long long>(mesh.vertices.size()) - static_cast<long long>(t.edges) +
         static_cast<long long>(mesh.triangles.size());
}

// A one-particle-thick square sheet in the xz plane, n × n particles `spacing` apart, jittered.
ParticleSet sheet(int n, float spacing, float jitter, unsigned seed = 3) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-jitter, jitter);
  ParticleSet set;
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < n; ++k)
      set.positions.push_back({i * spacing + u(rng), u(rng), k * spacing + u(rng)});
  return set;
}
}  // namespace

TEST_CASE("anisotropic level set: spheres of the isotropic size at the particles give the sph mesh") {
  const ParticleSet ball = test::jittered_sphere(0.2f, r);
  const TriangleMesh sph = reconstruct(ball, "sph");
  const json spheres = {{"type", "anisotropic"},
                        {"params", {{"k_r", 1.0}, {"k_s", 1.0}, {"normalization", "volume"}, {"lambda", 0.0}, {"min_neighbors", 2}}}};
  const TriangleMesh aniso = reconstruct(ball, spheres);
  REQUIRE(aniso.triangles.size() == sph.triangles.size());
  CHECK(aniso.triangles == sph.triangles);
  float worst = 0;
  for (std::size_t v = 0; v < sph.vertices.size(); ++v) worst = std::max(worst, norm(aniso.vertices[v] - sph.vertices[v]));
  CHECK(worst < 1e-3f * r);  // the same sums in another order
}

TEST_CASE("anisotropic level set: a jittered sphere stays one closed surface, its radius within the isotropic bound") {
  const float R = 0.3f;
  const ParticleSet ball = test::jittered_sphere(R, r, {}, 0.2f, 7);
  const TriangleMesh sph = reconstruct(ball, "sph");
  const TriangleMesh aniso = reconstruct(ball, "anisotropic");
  const MeshTopology t = analyze_topology(aniso);
  CHECK(t.closed_manifold());
  CHECK(t.components == 1);
  CHECK(euler_characteristic(aniso, t) == 2);
  const double error_sph = std::abs(mean_radius(sph, {}) - R), error_aniso = std::abs(mean_radius(aniso, {}) - R);
  CHECK(error_aniso <= std::max(error_sph, 1.0 * r));
}

TEST_CASE("anisotropic level set: a sheet 3.5 r apart stays one closed piece where sph tears it") {
  const ParticleSet s = sheet(24, 3.5f * r, 0.1f * r);
  const TriangleMesh sph = reconstruct(s, "sph");
  const MeshTopology ts = analyze_topology(sph);
  CHECK(euler_characteristic(sph, ts) < -20);  // holes everywhere
  const TriangleMesh aniso = reconstruct(s, "anisotropic");
  const MeshTopology t = analyze_topology(aniso);
  CHECK(t.closed_manifold());
  CHECK(t.components == 1);
  CHECK(euler_characteristic(aniso, t) == 2);
}

TEST_CASE("anisotropic level set: collinear, duplicated and isolated particles give finite closed meshes") {
  ParticleSet degenerate;
  for (int i = 0; i < 30; ++i) degenerate.positions.push_back({i * 1.5f * r, 0, 0});        // a line
  for (int i = 0; i < 20; ++i) degenerate.positions.push_back({0, 0.5f, 0});                 // duplicates
  degenerate.positions.push_back({0, -0.5f, 0});                                              // alone
  const TriangleMesh mesh = reconstruct(degenerate, "anisotropic");
  CHECK(mesh.triangles.size() > 0);
  for (const Vec3f& v : mesh.vertices) CHECK(is_finite(v));
  CHECK(analyze_topology(mesh).closed_manifold());
}
