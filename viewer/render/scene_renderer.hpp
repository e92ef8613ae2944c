#pragma once
/// \file
/// \brief The OpenGL 3.3 core renderer of the viewer's 3D view: one triangle mesh and one particle set,
/// uploaded to the GPU in bounded slices so that a large mesh never stalls the user interface.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "view/camera.hpp"

namespace surfrec::viewer {

/// \brief How the mesh is drawn.
struct MeshStyle {
  bool visible = true;
  bool wireframe = false;     ///< triangle edges only
  bool flat_shading = false;  ///< one normal per triangle (from screen-space derivatives) instead of vertex normals
  float opacity = 1.f;        ///< < 1: blended over the particles and the background, depth writes off
  glm::vec3 color{0.55f, 0.70f, 0.90f};
};

/// \brief How particles are drawn.
enum class ParticleStyle {
  hidden,    ///< not drawn
  spheres,   ///< ray-cast sphere impostors, shaded, with correct depth against the mesh
  gaussians  ///< soft Gaussian splats blended over the scene
};

/// \brief Particle appearance; `values` given to SceneRenderer::set_particles() are mapped through
/// `color_map` with `range_min` → 0 and `range_max` → 1.
struct ParticleDisplay {
  ParticleStyle style = ParticleStyle::hidden;
  float radius = 0.f;  ///< world units; 0 picks one from the particle count and bounding box
  std::string color_map = "cool_warm";
  float range_min = 0.f, range_max = 1.f;
  glm::vec3 uniform_color{0.95f, 0.62f, 0.25f};  ///< used when no values were given
};

/// \brief Draws the scene into the current framebuffer; owns its GL objects.
///
/// All member functions must be called on the thread whose GL 3.3 (or later) core context is current,
/// the same context for the object's whole life.
/// \brief A rectangle of the framebuffer in pixels, origin at the bottom left (as glViewport takes it).
struct Viewport {
  int x = 0, y = 0, width = 0, height = 0;
};

class SceneRenderer {
 public:
  /// \brief Loads the GL functions (once per process) and builds the shaders.
  /// \throw surfrec::Error if no suitable context is current or a shader does not compile.
  SceneRenderer();
  /// \brief Frees the GL objects (the context must still be current).
  ~SceneRenderer();
  SceneRenderer(const SceneRenderer&) = delete;
  SceneRenderer& operator=(const SceneRenderer&) = delete;

  /// \brief Starts an incremental upload of `mesh` (nullptr: no mesh, at once). The previous mesh
  /// stays drawn until the new one is complete. The mesh must not change while it is uploaded.
  void set_mesh(std::shared_ptr<const surfrec::TriangleMesh> mesh);
  /// \brief Starts an incremental upload of the particles (nullptr: none, at once); `values` holds one
  /// scalar per particle (e.g. from particle_scalar()) or is empty for a uniform colour.
  /// \throw surfrec::InvalidInput if `values` is neither empty nor one per particle.
  void set_particles(std::shared_ptr<const surfrec::ParticleSet> particles, std::vector<float> values);
  /// \brief Uploads at most about `byte_budget` bytes of the pending mesh and particles; call once per
  /// user-interface frame. Returns true when nothing is left to upload.
  bool upload_step(std::size_t byte_budget = std::size_t(8) << 20);
  /// \brief Fraction (0..1) of the pending uploads done so far; 1 if nothing is pending.
  float upload_fraction() const;
  /// \brief The radius used when ParticleDisplay::radius is 0: half the mean particle spacing estimated
  /// from the count and bounding box of the particles last given to set_particles() (0 if none).
  float automatic_particle_radius() const;
  /// \brief True while an upload started by set_mesh() or set_particles() is not complete.
  bool upload_pending() const;

  /// \brief Clears the viewport (0, 0, width, height) to `background` and draws the uploaded mesh and
  /// particles. Leaves blending, culling and depth writes in their default state and fill polygon mode.
  void render(const Camera& camera, const MeshStyle& mesh, const ParticleDisplay& particles, int framebuffer_width,
              int framebuffer_height, glm::vec3 background);
  /// \brief As above, but the scene is drawn into `area` only (e.g. the space between the UI panels),
  /// with the projection's aspect ratio taken from it; the whole framebuffer is cleared.
  void render(const Camera& camera, const MeshStyle& mesh, const ParticleDisplay& particles, int framebuffer_width,
              int framebuffer_height, const Viewport& area, glm::vec3 background);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// \brief Reads the colour buffer of the current framebuffer (the back buffer of the default one)
/// as RGB8 and writes it as a PNG, atomically (temporary name, then rename).
/// \throw surfrec::IoError naming `path` if it cannot be written.
void write_framebuffer_png(const std::filesystem::path& path, int width, int height);

/// \brief Reads the colour buffer of the current framebuffer as RGB8, rows from top to bottom.
std::vector<std::uint8_t> read_framebuffer_rgb(int width, int height);

}  // namespace surfrec::viewer
