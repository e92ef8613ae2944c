#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "gl_test_context.hpp"
#include "render/scene_renderer.hpp"

using namespace surfrec::viewer;

namespace {

surfrec::test::Image draw(SceneRenderer& renderer, const Camera& camera) {
  renderer.render(camera, MeshStyle{}, ParticleDisplay{}, surfrec::test::gl_width, surfrec::test::gl_height,
                  glm::vec3(0.1f, 0.1f, 0.12f));
  return surfrec::test::grab();
}

}  // namespace

TEST_CASE("a 1M-triangle mesh uploads in bounded slices and looks like a one-shot upload") {
  surfrec::test::require_gl_context();
  // 708 slices x 708 stacks: 2 * 708 * 707 = 1,001,112 triangles; no normals, so they are computed too.
  auto big = std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(708, 708, 1.f, false));
  REQUIRE(big->triangle_count() > 1000000);
  auto small = std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(12, 6, 0.6f));
  Camera camera;
  camera.fit({-1.f, -1.f, -1.f}, {1.f, 1.f, 1.f});

  SceneRenderer renderer;
  renderer.set_mesh(small);
  REQUIRE(renderer.upload_step());
  const surfrec::test::Image small_image = draw(renderer, camera);

  // Incremental: the small mesh stays drawn until the big one is complete.
  const std::size_t budget = std::size_t(8) << 20;
  renderer.set_mesh(big);
  CHECK(renderer.upload_fraction() == 0.f);
  std::vector<double> step_ms;
  float previous_fraction = 0.f;
  bool done = false;
  while (!done) {
    const auto start = std::chrono::steady_clock::now();
    done = renderer.upload_step(budget);
    surfrec::test::finish_gl();
    step_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    if (!done) {
      CHECK(renderer.upload_fraction() > previous_fraction);
      CHECK(renderer.upload_fraction() < 1.f);
      previous_fraction = renderer.upload_fraction();
      if (step_ms.size() == 1) CHECK(surfrec::test::pixels_differing(draw(renderer, camera), small_image, 0) == 0);
    }
    REQUIRE(step_ms.size() < 1000);
  }
  CHECK(renderer.upload_fraction() == 1.f);
  const std::size_t bytes = big->triangle_count() * 12 * 2 + big->vertex_count() * 12 * 2;
  MESSAGE("1M-triangle upload: " << bytes / 1e6 << " MB of vertex and index data in " << step_ms.size()
                                 << " steps of 8 MB");
  CHECK(step_ms.size() >= bytes / budget);
  for (double ms : step_ms) std::printf(" %.1f", ms);
  std::printf(" ms per step\n");
  std::vector<double> sorted = step_ms;
  std::sort(sorted.begin(), sorted.end());
  std::printf("upload_step(8 MB) over %zu steps: median %.1f ms, max %.1f ms\n", sorted.size(),
              sorted[sorted.size() / 2], sorted.back());
  const auto render_start = std::chrono::steady_clock::now();
  const surfrec::test::Image incremental = draw(renderer, camera);
  std::printf("one %dx%d frame of the 1M-triangle mesh (render and read back): %.1f ms\n", surfrec::test::gl_width,
              surfrec::test::gl_height,
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - render_start).count());
  CHECK(surfrec::test::pixels_differing(incremental, small_image) > 1000);

  // One shot into a fresh renderer gives the same picture.
  SceneRenderer one_shot;
  one_shot.set_mesh(big);
  const auto start = std::chrono::steady_clock::now();
  REQUIRE(one_shot.upload_step(std::size_t(-1)));
  surfrec::test::finish_gl();
  std::printf("one-shot upload: %.1f ms\n",
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  CHECK(surfrec::test::pixels_differing(draw(one_shot, camera), incremental, 0) == 0);
}

TEST_CASE("particles upload in slices too, and a new set_mesh restarts the upload") {
  surfrec::test::require_gl_context();
  auto particles = std::make_shared<surfrec::ParticleSet>();
  std::vector<float> values;
  for (int i = 0; i < 100000; ++i) {
    particles->positions.push_back(
        {float(i % 100) * 0.02f - 1.f, float((i / 100) % 100) * 0.02f - 1.f, float(i / 10000) * 0.2f - 1.f});
    values.push_back(float(i % 7));
  }
  SceneRenderer renderer;
  renderer.set_particles(particles, values);
  int steps = 0;
  while (!renderer.upload_step(256 << 10)) ++steps;
  CHECK(steps >= int(100000 * 16 / (256 << 10)) - 1);

  auto mesh = std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(64, 32));
  renderer.set_mesh(mesh);
  CHECK_FALSE(renderer.upload_step(1024));
  renderer.set_mesh(mesh);  // starts again
  CHECK(renderer.upload_fraction() == 0.f);
  CHECK(renderer.upload_step());
  renderer.set_mesh(nullptr);
  CHECK_FALSE(renderer.upload_pending());
}
