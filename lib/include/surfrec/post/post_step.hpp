#pragma once
/// \file
/// \brief Mesh post-processing steps (smoothing, decimation, cleanup, attribute transfer) run in
/// the order the configuration lists them.

#include <memory>
#include <span>
#include <string>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/kernels/kernel.hpp"

namespace surfrec::post {

/// \brief What a step may use besides the mesh: the frame's particles and SPH quantities.
struct PostInput {
  const ParticleView* particles = nullptr;         ///< the reconstructed frame
  std::span<const float> densities;                ///< ρ_i per particle (eq. 14), may be empty
  const kernels::KernelTable* kernel = nullptr;    ///< the reconstruction's kernel table
  float particle_radius = 0;                       ///< r, world units
  float cube_size = 0;                             ///< grid spacing, world units
};

/// \brief One post-processing step; changes the mesh in place.
/// \ingroup post
class PostStep {
 public:
  virtual ~PostStep() = default;
  /// \brief Registry name, e.g. "taubin".
  virtual std::string name() const = 0;
  /// \throw InvalidInput if the mesh or input does not suit the step; Cancelled via ctx.
  virtual void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const = 0;
  /// \brief True if apply() reads the particles' attributes (velocity, …); when no step does,
  /// a frame drops them after reading, which saves their memory.
  virtual bool uses_particle_attributes() const { return false; }
  /// \brief True if apply() reads PostInput::particles with these parameters (attribute transfer,
  /// weighted smoothing, SPH normals): post-processing a mesh read from a file needs the frame's
  /// particles then.
  virtual bool uses_particles() const { return uses_particle_attributes(); }
  /// \brief True if apply() reads PostInput::densities (it computes them from the particles with
  /// the kernel when they are missing, once per step).
  virtual bool uses_densities() const { return false; }
};

/// \brief Registry of post-processing steps. Empty in the core library; the post-processing
/// module adds its steps with register_post_steps() (see surfrec/post/openmesh_steps.hpp).
Registry<PostStep>& post_step_registry();

}  // namespace surfrec::post
