#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#ifdef SURFREC_COMPILE_STB
#define STB_IMAGE_WRITE_IMPLEMENTATION
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>
#endif
#include <stb_image_write.h>

#include "gl_loader.hpp"
#include "scene_renderer.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::viewer {

std::vector<std::uint8_t> read_framebuffer_rgb(int width, int height) {
  if (width <= 0 || height <= 0) return {};
  const std::size_t row_bytes = static_cast<std::size_t>(width) * 3;
  std::vector<std::uint8_t> bottom_up(row_bytes * static_cast<std::size_t>(height));
  GLint read_framebuffer = 0, pack_alignment = 4;
  glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &read_framebuffer);
  glGetIntegerv(GL_PACK_ALIGNMENT, &pack_alignment);
  glReadBuffer(read_framebuffer == 0 ? GL_BACK : GL_COLOR_ATTACHMENT0);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, bottom_up.data());
  glPixelStorei(GL_PACK_ALIGNMENT, pack_alignment);
  // OpenGL's first row is the bottom one; images start at the top.
  std::vector<std::uint8_t> top_down(bottom_up.size());
  for (int y = 0; y < height; ++y)
    std::memcpy(&top_down[static_cast<std::size_t>(y) * row_bytes],
                &bottom_up[static_cast<std::size_t>(height - 1 - y) * row_bytes], row_bytes);
  return top_down;
}

namespace {

void append_bytes(void* context, void* data, int size) {
  auto* out = static_cast<std::vector<std::uint8_t>*>(context);
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  out->insert(out->end(), bytes, bytes + size);
}

}  // namespace

void write_framebuffer_png(const std::filesystem::path& path, int width, int height) {
  if (width <= 0 || height <= 0)
    throw IoError(path, "cannot write a screenshot of an empty framebuffer (" + std::to_string(width) + "x" +
                            std::to_string(height) + " pixels)");
  const std::vector<std::uint8_t> pixels = read_framebuffer_rgb(width, height);
  std::vector<std::uint8_t> png;
  if (stbi_write_png_to_func(append_bytes, &png, width, height, 3, pixels.data(), width * 3) == 0 || png.empty())
    throw IoError(path, "cannot encode the screenshot as PNG");
  io::write_atomically(path, [&](const std::filesystem::path& temp_path) {
    std::ofstream out(temp_path, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError(path, "cannot create the file (is the folder writable?)");
    out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
    out.close();
    if (!out) throw IoError(path, "cannot write the screenshot (disk full?)");
  });
}

}  // namespace surfrec::viewer
