#include <doctest/doctest.h>

#include <filesystem>
#include <fstream>

#include <stb_image.h>

#include "gl_test_context.hpp"
#include "helpers/test_data.hpp"
#include "render/scene_renderer.hpp"
#include "surfrec/core/error.hpp"

using namespace surfrec::viewer;

TEST_CASE("write_framebuffer_png writes the framebuffer as a PNG that reads back the same") {
  surfrec::test::require_gl_context();
  SceneRenderer renderer;
  renderer.set_mesh(std::make_shared<surfrec::TriangleMesh>(surfrec::test::uv_sphere(24, 12)));
  REQUIRE(renderer.upload_step());
  Camera camera;
  camera.fit({-1.f, -1.f, -1.f}, {1.f, 1.f, 1.f});
  renderer.render(camera, MeshStyle{}, ParticleDisplay{}, surfrec::test::gl_width, surfrec::test::gl_height,
                  glm::vec3(1.f, 1.f, 1.f));
  const surfrec::test::Image expected = surfrec::test::grab();

  const auto folder = surfrec::test::scratch_dir("viewer_render_png");
  const auto path = folder / "shot.png";
  write_framebuffer_png(path, surfrec::test::gl_width, surfrec::test::gl_height);
  REQUIRE(std::filesystem::exists(path));
  // Only the PNG is left in the folder (the temporary was renamed).
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) files += entry.is_regular_file() ? 1 : 0;
  CHECK(files == 1);

  int width = 0, height = 0, channels = 0;
  unsigned char* pixels = stbi_load(path.string().c_str(), &width, &height, &channels, 3);
  REQUIRE(pixels != nullptr);
  CHECK(width == surfrec::test::gl_width);
  CHECK(height == surfrec::test::gl_height);
  CHECK(channels == 3);
  surfrec::test::Image loaded;
  loaded.width = width;
  loaded.height = height;
  loaded.rgb.assign(pixels, pixels + std::size_t(width) * std::size_t(height) * 3);
  stbi_image_free(pixels);
  CHECK(surfrec::test::pixels_differing(loaded, expected, 0) == 0);
  // Top row of the file is the top of the picture: white background there, the sphere in the middle.
  CHECK(loaded.at(width / 2, 0)[0] == 255);
  CHECK(loaded.at(width / 2, height / 2)[0] < 250);
}

TEST_CASE("write_framebuffer_png names the path when it cannot write") {
  surfrec::test::require_gl_context();
  const auto path = surfrec::test::scratch_dir("viewer_render_png_error") / "missing folder" / "shot.png";
  try {
    write_framebuffer_png(path, surfrec::test::gl_width, surfrec::test::gl_height);
    FAIL("no error for a missing folder");
  } catch (const surfrec::IoError& e) {
    CHECK(std::string(e.what()).find("missing folder") != std::string::npos);
    CHECK(e.path() == path);
  }
  CHECK_THROWS_AS(write_framebuffer_png(surfrec::test::scratch_dir("viewer_render_png_empty") / "x.png", 0, 10),
                  surfrec::IoError);
}
