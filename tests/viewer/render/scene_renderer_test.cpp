#include <doctest/doctest.h>

#include <memory>

#include "gl_test_context.hpp"
#include "render/scene_renderer.hpp"
#include "surfrec/core/error.hpp"

using namespace surfrec::viewer;
using surfrec::test::Image;

namespace {

const glm::vec3 background{0.1f, 0.1f, 0.12f};

std::array<std::uint8_t, 3> background_rgb() {
  // What the clear colour becomes in an 8-bit framebuffer.
  std::array<std::uint8_t, 3> rgb{};
  for (int k = 0; k < 3; ++k) rgb[std::size_t(k)] = std::uint8_t(std::lround(background[k] * 255.f));
  return rgb;
}

bool is_background(const Image& image, int x, int y) {
  const auto bg = background_rgb();
  for (int k = 0; k < 3; ++k)
    if (std::abs(int(image.at(x, y)[k]) - int(bg[std::size_t(k)])) > 3) return false;
  return true;
}

std::size_t covered(const Image& image) {
  return surfrec::test::pixels_unlike(image, background_rgb().data());
}

Camera framing_camera() {
  Camera camera;
  camera.fit({-1.f, -1.f, -1.f}, {1.f, 1.f, 1.f});
  return camera;
}

// Particles on a ring around the sphere's equator (outside it), valued by their x coordinate.
std::pair<std::shared_ptr<surfrec::ParticleSet>, std::vector<float>> ring_particles() {
  auto particles = std::make_shared<surfrec::ParticleSet>();
  std::vector<float> values;
  for (int i = 0; i < 48; ++i) {
    const float a = 2.f * 3.14159265f * float(i) / 48.f;
    particles->positions.push_back({1.15f * std::cos(a), 0.f, 1.15f * std::sin(a)});
    values.push_back(1.15f * std::cos(a));
  }
  return {particles, values};
}

struct Scene {
  SceneRenderer renderer;
  Camera camera = framing_camera();
  Scene() {
    renderer.set_mesh(std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(32, 16)));
    auto [particles, values] = ring_particles();
    renderer.set_particles(particles, values);
    CHECK(renderer.upload_step(std::size_t(-1)));
    CHECK(renderer.upload_fraction() == 1.f);
  }
  void use_mesh(int slices, int stacks) {
    renderer.set_mesh(std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(slices, stacks)));
    REQUIRE(renderer.upload_step(std::size_t(-1)));
  }
  Image draw(const MeshStyle& mesh, const ParticleDisplay& particles = {}) {
    renderer.render(camera, mesh, particles, surfrec::test::gl_width, surfrec::test::gl_height, background);
    return surfrec::test::grab();
  }
};

ParticleDisplay particle_style(ParticleStyle style) {
  ParticleDisplay display;
  display.style = style;
  display.radius = 0.09f;
  display.color_map = "heat";
  display.range_min = -1.15f;
  display.range_max = 1.15f;
  return display;
}

MeshStyle hidden_mesh() {
  MeshStyle style;
  style.visible = false;
  return style;
}

}  // namespace

TEST_CASE("smooth surface covers the centre, not the corners") {
  surfrec::test::require_gl_context();
  Scene scene;
  const Image image = scene.draw(MeshStyle{});
  const double fraction = double(covered(image)) / double(image.width * image.height);
  MESSAGE("smooth sphere covers " << fraction * 100 << "% of the image");
  CHECK(fraction > 0.1);
  CHECK(fraction < 0.8);
  CHECK_FALSE(is_background(image, image.width / 2, image.height / 2));
  CHECK(is_background(image, 0, 0));
  CHECK(is_background(image, image.width - 1, 0));
  CHECK(is_background(image, 0, image.height - 1));
  CHECK(is_background(image, image.width - 1, image.height - 1));
  // Shaded, not a flat silhouette: the lit side is brighter than the rim.
  const std::uint8_t* centre = image.at(image.width / 2, image.height / 2);
  CHECK(centre[2] > 40);
}

TEST_CASE("wireframe covers far fewer pixels than the surface; flat differs from smooth") {
  surfrec::test::require_gl_context();
  Scene scene;
  scene.use_mesh(12, 8);  // coarse, so that the edges are well apart at this resolution
  const Image surface = scene.draw(MeshStyle{});
  MeshStyle wire;
  wire.wireframe = true;
  const Image wireframe = scene.draw(wire);
  MeshStyle flat;
  flat.flat_shading = true;
  const Image faceted = scene.draw(flat);
  MESSAGE("covered pixels: surface " << covered(surface) << ", wireframe " << covered(wireframe));
  CHECK(covered(wireframe) > 100);
  CHECK(double(covered(wireframe)) < 0.5 * double(covered(surface)));
  // Same silhouette, different shading inside it.
  CHECK(covered(faceted) == doctest::Approx(double(covered(surface))).epsilon(0.02));
  const std::size_t changed = surfrec::test::pixels_differing(surface, faceted);
  MESSAGE("flat vs smooth: " << changed << " pixels differ");
  CHECK(double(changed) > 0.05 * double(covered(surface)));
}

TEST_CASE("a transparent mesh shows the background and what is inside it") {
  surfrec::test::require_gl_context();
  Scene scene;
  const Image opaque = scene.draw(MeshStyle{});
  MeshStyle glass;
  glass.opacity = 0.4f;
  const Image transparent = scene.draw(glass);
  CHECK(surfrec::test::pixels_differing(opaque, transparent) > covered(opaque) / 2);
  // Nearer to the background colour than the opaque surface is.
  const auto bg = background_rgb();
  const auto distance_to_background = [&](const Image& image) {
    const std::uint8_t* p = image.at(image.width / 2, image.height / 2);
    int d = 0;
    for (int k = 0; k < 3; ++k) d += std::abs(int(p[k]) - int(bg[std::size_t(k)]));
    return d;
  };
  CHECK(distance_to_background(transparent) < distance_to_background(opaque));
  CHECK_FALSE(is_background(transparent, transparent.width / 2, transparent.height / 2));

  // A big sphere particle inside the mesh: hidden by the opaque surface, seen through the transparent one.
  auto inside = std::make_shared<surfrec::ParticleSet>();
  inside->positions = {{0.f, 0.f, 0.f}};
  scene.renderer.set_particles(inside, {1.f});
  REQUIRE(scene.renderer.upload_step());
  ParticleDisplay big = particle_style(ParticleStyle::spheres);
  big.radius = 0.6f;
  CHECK(surfrec::test::pixels_differing(scene.draw(MeshStyle{}, big), opaque) == 0);
  CHECK(surfrec::test::pixels_differing(scene.draw(glass, big), transparent) > 500);
}

TEST_CASE("particles as spheres and as Gaussian splats") {
  surfrec::test::require_gl_context();
  Scene scene;
  // The automatic radius: half the spacing of 48 particles spread over the ring's bounding box.
  CHECK(scene.renderer.automatic_particle_radius() > 0.05f);
  CHECK(scene.renderer.automatic_particle_radius() < 0.5f);
  const Image none = scene.draw(hidden_mesh());
  const Image spheres = scene.draw(hidden_mesh(), particle_style(ParticleStyle::spheres));
  const Image gaussians = scene.draw(hidden_mesh(), particle_style(ParticleStyle::gaussians));
  CHECK(covered(none) == 0);
  MESSAGE("covered pixels: spheres " << covered(spheres) << ", Gaussians " << covered(gaussians));
  CHECK(covered(spheres) > 300);
  CHECK(covered(gaussians) > 300);
  CHECK(surfrec::test::pixels_differing(spheres, gaussians) > 300);
  // Coloured through the map: the particle at +x (value 1.15 → white end of "heat") is brighter than the
  // one at -x (→ black end), both on the equator at the picture's mid-height.
  int brightest_x = -1, brightest = -1;
  for (int x = 0; x < spheres.width; ++x)
    for (int yy = 0; yy < spheres.height; ++yy) {
      const std::uint8_t* p = spheres.at(x, yy);
      if (p[0] + p[1] + p[2] > brightest) {
        brightest = p[0] + p[1] + p[2];
        brightest_x = x;
      }
    }
  // +x is on the right half of the picture for the default yaw of 30 degrees.
  CHECK(brightest_x > spheres.width / 2);

  // Without values, one uniform colour; a different colour map changes the picture.
  auto [particles, values] = ring_particles();
  ParticleDisplay gray = particle_style(ParticleStyle::spheres);
  gray.color_map = "gray";
  CHECK(surfrec::test::pixels_differing(scene.draw(hidden_mesh(), gray), spheres) > 100);
  scene.renderer.set_particles(particles, {});
  REQUIRE(scene.renderer.upload_step());
  CHECK(surfrec::test::pixels_differing(scene.draw(hidden_mesh(), particle_style(ParticleStyle::spheres)), spheres) >
        100);
}

TEST_CASE("sphere impostors are depth tested against the mesh with their own per-pixel depth") {
  surfrec::test::require_gl_context();
  Scene scene;
  scene.use_mesh(96, 48);
  // A sphere of radius 0.25 centred inside the unit mesh at 0.8 towards the eye: only its front cap pokes
  // out (its front is at 1.05). A flat quad at the centre's depth would be hidden entirely.
  const glm::vec3 towards_eye = -scene.camera.forward();
  auto poking_out = std::make_shared<surfrec::ParticleSet>();
  const glm::vec3 centre = 0.8f * towards_eye;
  poking_out->positions = {{centre.x, centre.y, centre.z}};
  scene.renderer.set_particles(poking_out, {1.f});
  REQUIRE(scene.renderer.upload_step());
  ParticleDisplay display = particle_style(ParticleStyle::spheres);
  display.radius = 0.25f;
  const Image mesh_only = scene.draw(MeshStyle{});
  const Image both = scene.draw(MeshStyle{}, display);
  const Image particle_only = scene.draw(hidden_mesh(), display);
  const std::size_t disc = covered(particle_only);
  const std::size_t visible = surfrec::test::pixels_differing(mesh_only, both);
  MESSAGE("particle disc " << disc << " pixels, visible through the mesh surface " << visible);
  CHECK(disc > 200);
  // The cap inside the circle where the two spheres meet: about 45% of the disc in orthographic view.
  CHECK(double(visible) > 0.2 * double(disc));
  CHECK(double(visible) < 0.8 * double(disc));
}

TEST_CASE("mesh normals are computed when the mesh has none") {
  surfrec::test::require_gl_context();
  SceneRenderer renderer;
  const Camera camera = framing_camera();
  const auto draw = [&](bool with_normals) {
    renderer.set_mesh(std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(48, 24, 1.f, with_normals)));
    REQUIRE(renderer.upload_step(std::size_t(-1)));
    renderer.render(camera, MeshStyle{}, ParticleDisplay{}, surfrec::test::gl_width, surfrec::test::gl_height,
                    background);
    return surfrec::test::grab();
  };
  const Image exact = draw(true);
  const Image computed = draw(false);
  const std::size_t big_differences = surfrec::test::pixels_differing(exact, computed, 10);
  MESSAGE("computed vs exact normals: " << big_differences << " pixels differ by more than 10");
  CHECK(big_differences < covered(exact) / 50);
  // And the computed normals are smooth, not flat.
  MeshStyle flat;
  flat.flat_shading = true;
  renderer.render(camera, flat, ParticleDisplay{}, surfrec::test::gl_width, surfrec::test::gl_height, background);
  CHECK(surfrec::test::pixels_differing(surfrec::test::grab(), computed, 3) > covered(exact) / 20);
}

TEST_CASE("bad input is refused with a clear error") {
  surfrec::test::require_gl_context();
  SceneRenderer renderer;
  auto [particles, values] = ring_particles();
  values.pop_back();
  CHECK_THROWS_AS(renderer.set_particles(particles, values), surfrec::InvalidInput);

  // A triangle pointing past the vertices: the upload stops with an error, the previous mesh stays.
  renderer.set_mesh(std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(16, 8)));
  REQUIRE(renderer.upload_step());
  const Camera camera = framing_camera();
  renderer.render(camera, MeshStyle{}, ParticleDisplay{}, surfrec::test::gl_width, surfrec::test::gl_height,
                  background);
  const Image before = surfrec::test::grab();
  auto broken = std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(16, 8));
  broken->triangles.back()[1] = 100000;
  renderer.set_mesh(broken);
  try {
    renderer.upload_step();
    FAIL("no error for a triangle referring to a missing vertex");
  } catch (const surfrec::InvalidInput& e) {
    CHECK(std::string(e.what()).find("100000") != std::string::npos);
  }
  CHECK_FALSE(renderer.upload_pending());
  renderer.render(camera, MeshStyle{}, ParticleDisplay{}, surfrec::test::gl_width, surfrec::test::gl_height,
                  background);
  CHECK(surfrec::test::pixels_differing(surfrec::test::grab(), before) == 0);

  ParticleDisplay unknown_map;
  unknown_map.style = ParticleStyle::spheres;
  unknown_map.color_map = "no_such_map";
  renderer.set_particles(particles, {});
  REQUIRE(renderer.upload_step());
  CHECK_THROWS_AS(
      renderer.render(camera, MeshStyle{}, unknown_map, surfrec::test::gl_width, surfrec::test::gl_height, background),
      surfrec::ConfigError);
}
