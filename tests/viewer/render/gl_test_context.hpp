#pragma once
// A hidden GLFW window with an OpenGL 3.3 core context shared by the renderer tests, and image helpers.

#include <cstdint>
#include <vector>

#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::test {

/// Size of the test window's framebuffer.
inline constexpr int gl_width = 320;
inline constexpr int gl_height = 240;

/// Makes the test context current (creating it on first use); fails the test if that is impossible.
void require_gl_context();

/// Waits until the GL has finished all queued work (glFinish).
void finish_gl();

/// A UV sphere of radius `radius` around the origin, outward oriented; with exact unit normals
/// unless `with_normals` is false. Triangles: 2 * slices * (stacks - 1).
TriangleMesh uv_sphere(int slices, int stacks, float radius = 1.f, bool with_normals = true);

/// An RGB8 image, rows from the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  const std::uint8_t* at(int x, int y) const { return &rgb[(static_cast<std::size_t>(y) * width + x) * 3]; }
};

/// Reads the current framebuffer.
Image grab();

/// Pixels differing from `rgb` by more than `tolerance` in some channel.
std::size_t pixels_unlike(const Image& image, const std::uint8_t* rgb, int tolerance = 3);
/// Pixels where two images differ by more than `tolerance` in some channel.
std::size_t pixels_differing(const Image& a, const Image& b, int tolerance = 3);

}  // namespace surfrec::test
