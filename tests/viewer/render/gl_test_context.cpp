#include "gl_test_context.hpp"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "render/scene_renderer.hpp"

namespace surfrec::test {
namespace {

GLFWwindow* create_window() {
  glfwSetErrorCallback(
      [](int code, const char* description) { std::fprintf(stderr, "GLFW error %d: %s\n", code, description); });
  if (glfwInit() != GLFW_TRUE) return nullptr;
  std::atexit(glfwTerminate);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  return glfwCreateWindow(gl_width, gl_height, "surfrec renderer test", nullptr, nullptr);
}

}  // namespace

void require_gl_context() {
  static GLFWwindow* window = create_window();
  REQUIRE_MESSAGE(window != nullptr, "cannot create a window with an OpenGL 3.3 core context (is there a display?)");
  glfwMakeContextCurrent(window);
  int width = 0, height = 0;
  glfwGetFramebufferSize(window, &width, &height);
  REQUIRE(width == gl_width);
  REQUIRE(height == gl_height);
}

void finish_gl() {
  using FinishFunction = void (*)();
  static const auto finish = reinterpret_cast<FinishFunction>(glfwGetProcAddress("glFinish"));
  REQUIRE(bool(finish));
  finish();
}

TriangleMesh uv_sphere(int slices, int stacks, float radius, bool with_normals) {
  TriangleMesh mesh;
  const float pi = 3.14159265358979f;
  // Rows 1..stacks-1 of a latitude/longitude grid plus the two poles.
  mesh.vertices.push_back({0.f, radius, 0.f});
  for (int i = 1; i < stacks; ++i) {
    const float theta = pi * float(i) / float(stacks);
    for (int j = 0; j < slices; ++j) {
      const float phi = 2.f * pi * float(j) / float(slices);
      mesh.vertices.push_back({radius * std::sin(theta) * std::cos(phi), radius * std::cos(theta),
                               radius * std::sin(theta) * std::sin(phi)});
    }
  }
  mesh.vertices.push_back({0.f, -radius, 0.f});
  const auto ring = [&](int i, int j) { return std::uint32_t(1 + (i - 1) * slices + (j % slices)); };
  const std::uint32_t south = std::uint32_t(mesh.vertices.size() - 1);
  const auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    // Counter-clockwise seen from outside.
    const Vec3f n = cross(mesh.vertices[b] - mesh.vertices[a], mesh.vertices[c] - mesh.vertices[a]);
    const Vec3f centre = (mesh.vertices[a] + mesh.vertices[b] + mesh.vertices[c]) * (1.f / 3.f);
    if (dot(n, centre) >= 0.f)
      mesh.triangles.push_back({a, b, c});
    else
      mesh.triangles.push_back({a, c, b});
  };
  for (int j = 0; j < slices; ++j) add(0, ring(1, j), ring(1, j + 1));
  for (int i = 1; i + 1 < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      add(ring(i, j), ring(i + 1, j), ring(i + 1, j + 1));
      add(ring(i, j), ring(i + 1, j + 1), ring(i, j + 1));
    }
  for (int j = 0; j < slices; ++j) add(south, ring(stacks - 1, j + 1), ring(stacks - 1, j));
  if (with_normals) {
    mesh.normals.reserve(mesh.vertices.size());
    for (const Vec3f& v : mesh.vertices) mesh.normals.push_back(normalized(v));
  }
  return mesh;
}

Image grab() {
  Image image;
  image.width = gl_width;
  image.height = gl_height;
  image.rgb = surfrec::viewer::read_framebuffer_rgb(gl_width, gl_height);
  return image;
}

std::size_t pixels_unlike(const Image& image, const std::uint8_t* rgb, int tolerance) {
  std::size_t count = 0;
  for (std::size_t i = 0; i + 2 < image.rgb.size(); i += 3)
    for (int k = 0; k < 3; ++k)
      if (std::abs(int(image.rgb[i + std::size_t(k)]) - int(rgb[k])) > tolerance) {
        ++count;
        break;
      }
  return count;
}

std::size_t pixels_differing(const Image& a, const Image& b, int tolerance) {
  REQUIRE(a.rgb.size() == b.rgb.size());
  std::size_t count = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3)
    for (std::size_t k = 0; k < 3; ++k)
      if (std::abs(int(a.rgb[i + k]) - int(b.rgb[i + k])) > tolerance) {
        ++count;
        break;
      }
  return count;
}

}  // namespace surfrec::test
