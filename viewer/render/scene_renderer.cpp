#include "scene_renderer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <utility>

#include <glm/gtc/type_ptr.hpp>

#include "gl_loader.hpp"
#include "shaders.hpp"
#include "surfrec/core/error.hpp"
#include "view/color_map.hpp"

namespace surfrec::viewer {

namespace gl {

void load_functions() {
  static std::mutex mutex;
  static bool loaded = false;
  const std::lock_guard<std::mutex> lock(mutex);
  if (loaded) return;
#if SURFREC_GLAD_VERSION == 2
  const int version = gladLoaderLoadGL();
  const int major = GLAD_VERSION_MAJOR(version), minor = GLAD_VERSION_MINOR(version);
#else
  const int version = gladLoadGL();
  const int major = GLVersion.major, minor = GLVersion.minor;
#endif
  if (version == 0) throw Error("cannot load the OpenGL functions: no OpenGL context is current on this thread");
  if (major * 10 + minor < 33)
    throw Error("the current OpenGL context provides version " + std::to_string(major) + "." + std::to_string(minor) +
                "; the 3D view needs OpenGL 3.3 (core profile) or later");
  loaded = true;
}

const char* error_name(GLenum error) {
  switch (error) {
    case GL_NO_ERROR:
      return "";
    case GL_INVALID_ENUM:
      return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
      return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
      return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
      return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
      return "GL_OUT_OF_MEMORY";
    default:
      return "unknown GL error";
  }
}

}  // namespace gl

namespace {

static_assert(sizeof(surfrec::Vec3f) == 3 * sizeof(float), "positions are uploaded as tightly packed floats");
static_assert(sizeof(std::array<std::uint32_t, 3>) == 3 * sizeof(std::uint32_t), "triangles upload as packed indices");

constexpr std::size_t kVec3Bytes = 3 * sizeof(float);
constexpr std::size_t kTriangleBytes = 3 * sizeof(std::uint32_t);
// Triangle indices go into several buffers of at most 4 MiB (one draw call each), so that no single
// allocation is large: some drivers clear new buffers, which costs as much as filling them.
constexpr std::size_t kTrianglesPerIndexChunk = (std::size_t(4) << 20) / kTriangleBytes;

// One GL buffer, allocated once at its full size and filled slice by slice.
struct Buffer {
  GLuint id = 0;
  void allocate(GLenum target, std::size_t bytes) {
    if (id == 0) glGenBuffers(1, &id);
    glBindBuffer(target, id);
    glBufferData(target, static_cast<GLsizeiptr>(bytes), nullptr, GL_STATIC_DRAW);
  }
  void write(GLenum target, std::size_t offset, std::size_t bytes, const void* data) const {
    glBindBuffer(target, id);
    glBufferSubData(target, static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes), data);
  }
  void release() {
    if (id != 0) glDeleteBuffers(1, &id);
    id = 0;
  }
};

// What the GPU holds for one mesh.
struct MeshGpu {
  GLuint vao = 0;
  Buffer positions, normals;
  std::vector<Buffer> index_chunks;  // triangle indices, kTrianglesPerIndexChunk triangles per buffer
  std::vector<GLsizei> chunk_index_counts;
  GLsizei index_count = 0;
  GLuint vertex_count = 0;
  void release() {
    if (vao != 0) glDeleteVertexArrays(1, &vao);
    vao = 0;
    positions.release();
    normals.release();
    for (Buffer& chunk : index_chunks) chunk.release();
    index_chunks.clear();
    chunk_index_counts.clear();
    index_count = 0;
  }
};

// What the GPU holds for one particle set.
struct ParticlesGpu {
  GLuint vao = 0;
  Buffer positions, values;
  GLsizei count = 0;
  bool has_values = false;
  float auto_radius = 0.f;
  void release() {
    if (vao != 0) glDeleteVertexArrays(1, &vao);
    vao = 0;
    positions.release();
    values.release();
    count = 0;
    has_values = false;
  }
};

// Copies `total_elements` elements of `element_bytes` each in slices: `write(first, count)` for the next
// slice within the remaining budget (always at least one element so that progress is made).
// Returns the bytes done; `cursor` advances.
template <typename WriteSlice>
std::size_t advance(std::size_t& cursor, std::size_t total_elements, std::size_t element_bytes, std::size_t budget,
                    WriteSlice&& write) {
  if (cursor >= total_elements) return 0;
  const std::size_t max_elements = std::max<std::size_t>(1, budget / element_bytes);
  const std::size_t count = std::min(max_elements, total_elements - cursor);
  write(cursor, count);
  cursor += count;
  return count * element_bytes;
}

// A mesh on its way to the GPU. Phases: (only if the mesh has no normals) accumulate face normals,
// then positions, normals, triangle indices.
struct MeshUpload {
  std::shared_ptr<const surfrec::TriangleMesh> mesh;
  MeshGpu gpu;
  bool compute_normals = false;
  std::vector<glm::vec3> normal_sums;  // per-vertex face normal sums, only when computing normals
  int phase = 0;                       // 0 accumulate, 1 positions, 2 normals, 3 indices, 4 done
  std::size_t cursor = 0;
  std::size_t bytes_done = 0, bytes_total = 0;
};

// Particles on their way to the GPU: positions, then values.
struct ParticleUpload {
  std::shared_ptr<const surfrec::ParticleSet> particles;
  std::vector<float> values;
  ParticlesGpu gpu;
  int phase = 0;  // 0 positions, 1 values, 2 done
  std::size_t cursor = 0;
  std::size_t bytes_done = 0, bytes_total = 0;
};

float automatic_radius(const surfrec::ParticleSet& particles) {
  const std::size_t n = particles.size();
  if (n == 0) return 0.f;
  const surfrec::Aabb box = particles.bounds();
  const surfrec::Vec3f e = box.extent();
  const float longest = std::max({e.x, e.y, e.z});
  if (!(longest > 0.f)) return 0.01f;
  const float floor_extent = longest * 1e-2f;
  const double volume =
      static_cast<double>(std::max(e.x, floor_extent)) * std::max(e.y, floor_extent) * std::max(e.z, floor_extent);
  const double spacing = std::cbrt(volume / static_cast<double>(n));
  return static_cast<float>(0.5 * spacing);
}

// Allocating a GL buffer costs about as much as filling it (drivers may clear the memory), so it
// counts against the budget like the bytes it holds; one that does not fit in what is left of the
// budget waits for the next step. Returns false if the step must end here.
bool allocate_in_step(Buffer& buffer, GLenum target, std::size_t bytes, GLuint vao, std::size_t budget,
                      std::size_t& spent, std::size_t& progress, const std::function<void()>& describe_attribute) {
  if (buffer.id != 0) return spent < budget;
  if (spent > 0 && bytes > budget - spent) return false;
  glBindVertexArray(vao);
  buffer.allocate(target, bytes);
  describe_attribute();
  glBindVertexArray(0);
  spent += bytes;
  progress += bytes;
  return spent < budget;
}

void describe_vec3_attribute(GLuint index) {
  glEnableVertexAttribArray(index);
  glVertexAttribPointer(index, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
}

float effective_opacity(const MeshStyle& style) {
  return std::isfinite(style.opacity) ? std::clamp(style.opacity, 0.f, 1.f) : 1.f;
}

GLint uniform(GLuint program, const char* name) {
  return glGetUniformLocation(program, name);
}

}  // namespace

struct SceneRenderer::Impl {
  GLuint mesh_program = 0, sphere_program = 0, gaussian_program = 0;
  GLuint color_texture = 0;
  std::string color_texture_map;  // name of the map currently in color_texture

  MeshGpu mesh;  // drawn
  ParticlesGpu particles;
  std::optional<MeshUpload> mesh_upload;  // pending
  std::optional<ParticleUpload> particle_upload;

  ~Impl() {
    if (mesh_upload) mesh_upload->gpu.release();
    if (particle_upload) particle_upload->gpu.release();
    mesh.release();
    particles.release();
    if (color_texture != 0) glDeleteTextures(1, &color_texture);
    for (GLuint program : {mesh_program, sphere_program, gaussian_program})
      if (program != 0) glDeleteProgram(program);
  }

  std::size_t step_mesh(std::size_t budget);
  std::size_t step_particles(std::size_t budget);
  void use_color_map(const std::string& name);
  // A transparent mesh is drawn in two passes, its far side and then its near side.
  enum class MeshPass { whole, far_side, near_side };
  void draw_mesh(const glm::mat4& view, const glm::mat4& projection, const MeshStyle& style, MeshPass pass);
  void draw_mesh_triangles() const;
  void draw_particles(const glm::mat4& view, const glm::mat4& projection, const ParticleDisplay& display);
};

SceneRenderer::SceneRenderer() : impl_(std::make_unique<Impl>()) {
  gl::load_functions();
  Impl& s = *impl_;
  s.mesh_program = gl::build_program({gl::version_line, gl::mesh_vertex_shader},
                                     {gl::version_line, gl::lighting_functions, gl::mesh_fragment_shader}, "mesh");
  s.sphere_program = gl::build_program(
      {gl::version_line, gl::sphere_vertex_shader},
      {gl::version_line, gl::lighting_functions, gl::color_lookup_functions, gl::sphere_fragment_shader},
      "particle sphere");
  s.gaussian_program =
      gl::build_program({gl::version_line, gl::gaussian_vertex_shader},
                        {gl::version_line, gl::color_lookup_functions, gl::gaussian_fragment_shader}, "Gaussian splat");
  glGenTextures(1, &s.color_texture);
  glBindTexture(GL_TEXTURE_2D, s.color_texture);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
  glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
  glBindTexture(GL_TEXTURE_2D, 0);
}

SceneRenderer::~SceneRenderer() = default;

void SceneRenderer::set_mesh(std::shared_ptr<const surfrec::TriangleMesh> mesh) {
  Impl& s = *impl_;
  if (s.mesh_upload) s.mesh_upload->gpu.release();
  s.mesh_upload.reset();
  if (!mesh || mesh->triangles.empty() || mesh->vertices.empty()) {
    s.mesh.release();
    return;
  }
  MeshUpload upload;
  upload.compute_normals = mesh->normals.size() != mesh->vertices.size();
  const std::size_t v = mesh->vertices.size(), t = mesh->triangles.size();
  // Normal accumulation (if needed), then each buffer allocated and filled.
  upload.bytes_total =
      (upload.compute_normals ? t * kTriangleBytes : 0) + 2 * (2 * v * kVec3Bytes + t * kTriangleBytes);
  upload.phase = upload.compute_normals ? 0 : 1;
  upload.mesh = std::move(mesh);
  s.mesh_upload = std::move(upload);
}

void SceneRenderer::set_particles(std::shared_ptr<const surfrec::ParticleSet> particles, std::vector<float> values) {
  Impl& s = *impl_;
  if (particles && !values.empty() && values.size() != particles->size())
    throw InvalidInput("particle colouring needs one value per particle: got " + std::to_string(values.size()) +
                       " values for " + std::to_string(particles->size()) + " particles");
  if (s.particle_upload) s.particle_upload->gpu.release();
  s.particle_upload.reset();
  if (!particles || particles->size() == 0) {
    s.particles.release();
    return;
  }
  ParticleUpload upload;
  upload.bytes_total = 2 * (particles->size() * kVec3Bytes + values.size() * sizeof(float));  // allocate, fill
  upload.gpu.auto_radius = automatic_radius(*particles);
  upload.gpu.has_values = !values.empty();
  upload.particles = std::move(particles);
  upload.values = std::move(values);
  s.particle_upload = std::move(upload);
}

std::size_t SceneRenderer::Impl::step_mesh(std::size_t budget) {
  MeshUpload& u = *mesh_upload;
  const surfrec::TriangleMesh& m = *u.mesh;
  const std::size_t v = m.vertices.size(), t = m.triangles.size();
  std::size_t spent = 0;
  if (u.gpu.vao == 0) glGenVertexArrays(1, &u.gpu.vao);
  while (spent < budget && u.phase < 4) {
    const std::size_t left = budget - spent;
    std::size_t done = 0;
    switch (u.phase) {
      case 0:  // area-weighted face normals summed per vertex
        if (u.normal_sums.empty()) u.normal_sums.assign(v, glm::vec3(0.f));
        done = advance(u.cursor, t, kTriangleBytes, left, [&](std::size_t first, std::size_t count) {
          for (std::size_t i = first; i < first + count; ++i) {
            const auto& tri = m.triangles[i];
            if (tri[0] >= v || tri[1] >= v || tri[2] >= v) continue;  // reported in the index phase
            const surfrec::Vec3f a = m.vertices[tri[0]], b = m.vertices[tri[1]], c = m.vertices[tri[2]];
            const surfrec::Vec3f n = surfrec::cross(b - a, c - a);  // length = twice the area
            for (std::uint32_t k : tri) u.normal_sums[k] += glm::vec3(n.x, n.y, n.z);
          }
        });
        break;
      case 1:
        if (!allocate_in_step(u.gpu.positions, GL_ARRAY_BUFFER, v * kVec3Bytes, u.gpu.vao, budget, spent, u.bytes_done,
                              [] { describe_vec3_attribute(0); }))
          return spent;
        done = advance(u.cursor, v, kVec3Bytes, budget - spent, [&](std::size_t first, std::size_t count) {
          u.gpu.positions.write(GL_ARRAY_BUFFER, first * kVec3Bytes, count * kVec3Bytes, &m.vertices[first]);
        });
        break;
      case 2:
        if (!allocate_in_step(u.gpu.normals, GL_ARRAY_BUFFER, v * kVec3Bytes, u.gpu.vao, budget, spent, u.bytes_done,
                              [] { describe_vec3_attribute(1); }))
          return spent;
        done = advance(u.cursor, v, kVec3Bytes, budget - spent, [&](std::size_t first, std::size_t count) {
          if (!u.compute_normals) {
            u.gpu.normals.write(GL_ARRAY_BUFFER, first * kVec3Bytes, count * kVec3Bytes, &m.normals[first]);
            return;
          }
          for (std::size_t i = first; i < first + count; ++i) {  // normalised in place, slice by slice
            const float length = glm::length(u.normal_sums[i]);
            u.normal_sums[i] = length > 0.f ? u.normal_sums[i] / length : glm::vec3(0.f);
          }
          u.gpu.normals.write(GL_ARRAY_BUFFER, first * kVec3Bytes, count * kVec3Bytes, &u.normal_sums[first]);
        });
        break;
      case 3: {
        const std::size_t chunk = u.cursor / kTrianglesPerIndexChunk;
        const std::size_t chunk_first = chunk * kTrianglesPerIndexChunk;
        const std::size_t chunk_triangles = std::min(kTrianglesPerIndexChunk, t - chunk_first);
        if (u.gpu.index_chunks.size() <= chunk) u.gpu.index_chunks.emplace_back();
        // Written through the copy target, so that no VAO's element binding changes meanwhile.
        if (!allocate_in_step(u.gpu.index_chunks[chunk], GL_COPY_WRITE_BUFFER, chunk_triangles * kTriangleBytes,
                              u.gpu.vao, budget, spent, u.bytes_done, [] {}))
          return spent;
        std::size_t local = u.cursor - chunk_first;
        done =
            advance(local, chunk_triangles, kTriangleBytes, budget - spent, [&](std::size_t first, std::size_t count) {
              for (std::size_t i = chunk_first + first; i < chunk_first + first + count; ++i) {
                for (std::uint32_t k : m.triangles[i]) {
                  if (k < v) continue;
                  throw InvalidInput("cannot show the mesh: triangle " + std::to_string(i) + " refers to vertex " +
                                     std::to_string(k) + " but the mesh has " + std::to_string(v) + " vertices");
                }
              }
              u.gpu.index_chunks[chunk].write(GL_COPY_WRITE_BUFFER, first * kTriangleBytes, count * kTriangleBytes,
                                              &m.triangles[chunk_first + first]);
            });
        u.cursor = chunk_first + local;
        break;
      }
    }
    spent += done;
    u.bytes_done += done;
    const std::size_t phase_elements = (u.phase == 0 || u.phase == 3) ? t : v;
    if (u.cursor >= phase_elements) {
      ++u.phase;
      u.cursor = 0;
      if (u.phase == 3) u.normal_sums = {};
    }
  }
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  glBindBuffer(GL_COPY_WRITE_BUFFER, 0);
  if (u.phase == 4) {
    u.gpu.index_count = static_cast<GLsizei>(t * 3);
    u.gpu.vertex_count = static_cast<GLuint>(v);
    for (std::size_t first = 0; first < t; first += kTrianglesPerIndexChunk)
      u.gpu.chunk_index_counts.push_back(static_cast<GLsizei>(3 * std::min(kTrianglesPerIndexChunk, t - first)));
    mesh.release();
    mesh = u.gpu;
    mesh_upload.reset();
  }
  return spent;
}

std::size_t SceneRenderer::Impl::step_particles(std::size_t budget) {
  ParticleUpload& u = *particle_upload;
  const surfrec::ParticleSet& p = *u.particles;
  const std::size_t n = p.size();
  std::size_t spent = 0;
  if (u.gpu.vao == 0) {
    glGenVertexArrays(1, &u.gpu.vao);
    if (!u.gpu.has_values) {
      glBindVertexArray(u.gpu.vao);
      glDisableVertexAttribArray(1);  // value 0 for every particle; the shader uses the uniform colour
      glBindVertexArray(0);
    }
  }
  while (spent < budget && u.phase < 2) {
    std::size_t done = 0;
    if (u.phase == 0) {
      if (!allocate_in_step(u.gpu.positions, GL_ARRAY_BUFFER, n * kVec3Bytes, u.gpu.vao, budget, spent, u.bytes_done,
                            [] {
                              describe_vec3_attribute(0);
                              glVertexAttribDivisor(0, 1);
                            }))
        return spent;
      done = advance(u.cursor, n, kVec3Bytes, budget - spent, [&](std::size_t first, std::size_t count) {
        u.gpu.positions.write(GL_ARRAY_BUFFER, first * kVec3Bytes, count * kVec3Bytes, &p.positions[first]);
      });
    } else if (u.gpu.has_values) {
      if (!allocate_in_step(u.gpu.values, GL_ARRAY_BUFFER, n * sizeof(float), u.gpu.vao, budget, spent, u.bytes_done,
                            [] {
                              glEnableVertexAttribArray(1);
                              glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
                              glVertexAttribDivisor(1, 1);
                            }))
        return spent;
      done = advance(u.cursor, n, sizeof(float), budget - spent, [&](std::size_t first, std::size_t count) {
        u.gpu.values.write(GL_ARRAY_BUFFER, first * sizeof(float), count * sizeof(float), &u.values[first]);
      });
    } else {
      u.cursor = n;
    }
    spent += done;
    u.bytes_done += done;
    if (u.cursor >= n) {
      ++u.phase;
      u.cursor = 0;
    }
  }
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  if (u.phase == 2) {
    u.gpu.count = static_cast<GLsizei>(n);
    u.values = {};
    particles.release();
    particles = u.gpu;
    particle_upload.reset();
  }
  return spent;
}

bool SceneRenderer::upload_step(std::size_t byte_budget) {
  Impl& s = *impl_;
  byte_budget = std::max<std::size_t>(byte_budget, 1);
  std::size_t spent = 0;
  try {
    if (s.mesh_upload) spent += s.step_mesh(byte_budget);
    if (s.particle_upload && spent < byte_budget) s.step_particles(byte_budget - spent);
  } catch (...) {
    // A mesh that cannot be shown is dropped; what was drawn before stays.
    if (s.mesh_upload) s.mesh_upload->gpu.release();
    s.mesh_upload.reset();
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindBuffer(GL_COPY_WRITE_BUFFER, 0);
    throw;
  }
  return !upload_pending();
}

float SceneRenderer::automatic_particle_radius() const {
  return impl_->particle_upload ? impl_->particle_upload->gpu.auto_radius : impl_->particles.auto_radius;
}

bool SceneRenderer::upload_pending() const {
  return impl_->mesh_upload.has_value() || impl_->particle_upload.has_value();
}

float SceneRenderer::upload_fraction() const {
  const Impl& s = *impl_;
  std::size_t done = 0, total = 0;
  if (s.mesh_upload) {
    done += s.mesh_upload->bytes_done;
    total += s.mesh_upload->bytes_total;
  }
  if (s.particle_upload) {
    done += s.particle_upload->bytes_done;
    total += s.particle_upload->bytes_total;
  }
  if (total == 0) return 1.f;
  return std::clamp(static_cast<float>(static_cast<double>(done) / static_cast<double>(total)), 0.f, 1.f);
}

void SceneRenderer::Impl::use_color_map(const std::string& name) {
  glActiveTexture(GL_TEXTURE0);
  glBindTexture(GL_TEXTURE_2D, color_texture);
  if (name == color_texture_map) return;
  const auto table = color_map_table(name);  // throws for an unknown name
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  glTexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, static_cast<GLsizei>(table.size()), 1, 0, GL_RGB, GL_UNSIGNED_BYTE,
               table.data());
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  color_texture_map = name;
}

void SceneRenderer::Impl::draw_mesh_triangles() const {
  for (std::size_t c = 0; c < mesh.index_chunks.size(); ++c) {
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, mesh.index_chunks[c].id);
    // The index range is known (checked during the upload), so the driver need not scan the indices.
    glDrawRangeElements(GL_TRIANGLES, 0, mesh.vertex_count - 1, mesh.chunk_index_counts[c], GL_UNSIGNED_INT, nullptr);
  }
}

void SceneRenderer::Impl::draw_mesh(const glm::mat4& view, const glm::mat4& projection, const MeshStyle& style,
                                    MeshPass pass) {
  glUseProgram(mesh_program);
  glUniformMatrix4fv(uniform(mesh_program, "view"), 1, GL_FALSE, glm::value_ptr(view));
  glUniformMatrix4fv(uniform(mesh_program, "projection"), 1, GL_FALSE, glm::value_ptr(projection));
  glUniform3fv(uniform(mesh_program, "base_color"), 1, glm::value_ptr(style.color));
  const float opacity = effective_opacity(style);
  glUniform1f(uniform(mesh_program, "opacity"), opacity);
  glUniform1i(uniform(mesh_program, "flat_shading"), style.flat_shading ? 1 : 0);
  glPolygonMode(GL_FRONT_AND_BACK, style.wireframe ? GL_LINE : GL_FILL);
  glBindVertexArray(mesh.vao);
  if (opacity < 1.f) {
    // Blended without depth writes; the far side first, then the near side, so that each pixel
    // composes back to front for a closed surface.
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    glEnable(GL_CULL_FACE);
    if (pass != MeshPass::near_side) {
      glCullFace(GL_FRONT);
      draw_mesh_triangles();
    }
    if (pass != MeshPass::far_side) {
      glCullFace(GL_BACK);
      draw_mesh_triangles();
    }
    glDisable(GL_CULL_FACE);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  } else {
    draw_mesh_triangles();
  }
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
}

void SceneRenderer::Impl::draw_particles(const glm::mat4& view, const glm::mat4& projection,
                                         const ParticleDisplay& display) {
  const bool spheres = display.style == ParticleStyle::spheres;
  const GLuint program = spheres ? sphere_program : gaussian_program;
  use_color_map(display.color_map);
  glUseProgram(program);
  float radius = display.radius > 0.f && std::isfinite(display.radius) ? display.radius : particles.auto_radius;
  if (!(radius > 0.f)) radius = 0.01f;
  glUniformMatrix4fv(uniform(program, "view"), 1, GL_FALSE, glm::value_ptr(view));
  glUniformMatrix4fv(uniform(program, "projection"), 1, GL_FALSE, glm::value_ptr(projection));
  glUniform1f(uniform(program, "radius"), radius);
  glUniform1i(uniform(program, "color_table"), 0);
  glUniform1i(uniform(program, "use_values"), particles.has_values ? 1 : 0);
  glUniform3fv(uniform(program, "uniform_color"), 1, glm::value_ptr(display.uniform_color));
  const float span = display.range_max - display.range_min;
  glUniform1f(uniform(program, "range_min"), display.range_min);
  glUniform1f(uniform(program, "range_scale"), span > 0.f && std::isfinite(span) ? 1.f / span : 0.f);
  glBindVertexArray(particles.vao);
  if (spheres) {
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, particles.count);
  } else {
    glUniform1f(uniform(program, "peak_opacity"), 0.8f);
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA);  // premultiplied colours
    glDepthMask(GL_FALSE);
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, particles.count);
    glDepthMask(GL_TRUE);
    glDisable(GL_BLEND);
  }
}

void SceneRenderer::render(const Camera& camera, const MeshStyle& mesh_style, const ParticleDisplay& particle_display,
                           int framebuffer_width, int framebuffer_height, glm::vec3 background) {
  render(camera, mesh_style, particle_display, framebuffer_width, framebuffer_height,
         Viewport{0, 0, framebuffer_width, framebuffer_height}, background);
}

void SceneRenderer::render(const Camera& camera, const MeshStyle& mesh_style, const ParticleDisplay& particle_display,
                           int framebuffer_width, int framebuffer_height, const Viewport& area, glm::vec3 background) {
  Impl& s = *impl_;
  if (framebuffer_width <= 0 || framebuffer_height <= 0) return;
  const bool draw_particles = particle_display.style != ParticleStyle::hidden && s.particles.count > 0;
  if (draw_particles) s.use_color_map(particle_display.color_map);  // an unknown name throws before drawing
  glViewport(0, 0, framebuffer_width, framebuffer_height);
  glClearColor(background.r, background.g, background.b, 1.f);
  glClearDepth(1.0);
  glDepthMask(GL_TRUE);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  if (area.width <= 0 || area.height <= 0) return;
  glViewport(area.x, area.y, area.width, area.height);
  const int viewport_width = area.width, viewport_height = area.height;
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);

  const glm::mat4 view = camera.view_matrix();
  const glm::mat4 projection =
      camera.projection_matrix(static_cast<float>(viewport_width) / static_cast<float>(viewport_height));
  const bool draw_mesh = mesh_style.visible && s.mesh.index_count > 0;
  const bool transparent_mesh = effective_opacity(mesh_style) < 1.f;

  // Opaque things first (the sphere impostors write depth), then the blended ones back to front as far
  // as it is cheap: the far side of a transparent mesh, the Gaussian splats (particles are usually
  // inside the surface), the near side.
  using MeshPass = Impl::MeshPass;
  const bool splats = particle_display.style == ParticleStyle::gaussians;
  if (draw_mesh && !transparent_mesh) s.draw_mesh(view, projection, mesh_style, MeshPass::whole);
  if (draw_particles && !splats) s.draw_particles(view, projection, particle_display);
  if (draw_mesh && transparent_mesh) s.draw_mesh(view, projection, mesh_style, MeshPass::far_side);
  if (draw_particles && splats) s.draw_particles(view, projection, particle_display);
  if (draw_mesh && transparent_mesh) s.draw_mesh(view, projection, mesh_style, MeshPass::near_side);

  glBindVertexArray(0);
  glUseProgram(0);
  glBindTexture(GL_TEXTURE_2D, 0);
  glDisable(GL_DEPTH_TEST);
}

}  // namespace surfrec::viewer
