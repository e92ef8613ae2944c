#pragma once
/// \file
/// \brief A level set handed out block by block, so that the whole grid never exists at once.

#include <array>
#include <cstdint>
#include <cstddef>
#include <vector>

namespace surfrec::levelset {

/// \brief Integer block coordinates; block (bx, by, bz) holds lattice points
/// (bx·B … bx·B+B−1, …) for block size B.
using BlockCoord = std::array<std::int32_t, 3>;

/// \brief Counts of what a field proved or evaluated, for the statistics.
struct FieldStats {
  std::size_t blocks = 0;          ///< blocks particles may reach
  std::size_t proven_inside = 0;   ///< blocks proven inside without evaluating a sample
  std::size_t proven_outside = 0;  ///< blocks proven outside (reached, but Φ < 0 everywhere)
  std::size_t released_particles = 0;  ///< particles whose memory release_below() gave back so far
  double classification_seconds = 0;
};

/// \brief A level set Φ on the lattice x = (i, j, k)·cube_size (Φ > 0 inside), handed out block by
/// block: extractors ask for the samples of the blocks they need, a few slabs at a time, and free
/// them when done, so the whole grid never exists at once.
///
/// Blocks are B³ lattice points, block (bx, by, bz) holding points bx·B … bx·B + B − 1 (and so on);
/// every point outside blocks() has the value background(). A block may be classified without
/// evaluation: `inside` means every one of its samples is > 0, `outside` every one is ≤ 0.
/// Extractors evaluate a classified block only where a neighbouring block's surface needs its values,
/// so the mesh is the same as with every block evaluated.
/// \ingroup levelset
class Field {
 public:
  enum class Sign : std::uint8_t { unknown = 0, inside = 1, outside = 2 };

  virtual ~Field() = default;
  virtual float cube_size() const = 0;
  virtual int block_size() const = 0;
  /// \brief Φ at every lattice point outside blocks() (< 0).
  virtual float background() const = 0;
  /// \brief The blocks whose samples may differ from the background, unique, in no particular order.
  virtual const std::vector<BlockCoord>& blocks() const = 0;
  /// \brief What is proven about block `index` of blocks() without evaluating it.
  virtual Sign sign(std::size_t index) const = 0;
  /// \brief Writes the B³ samples of block `index` (x fastest) to `out`, which has room for
  /// B³ + kPadding floats (the padding may be overwritten). Thread-safe.
  virtual void evaluate(std::size_t index, float* out) const = 0;
  /// \brief evaluate() for a block proven inside or outside whose samples only its surroundings'
  /// surface reads: bit (dz + 1)·9 + (dy + 1)·3 + dx + 1 of `exact` flags the neighbours (dx, dy, dz)
  /// not proven of the block's own sign. Only the samples within two lattice steps along every axis
  /// of a flagged neighbour need be exact (a crossing edge has an end there, and its gradient reads
  /// one step further); the others may be any value of the block's sign. The default evaluates
  /// every sample.
  virtual void evaluate_near(std::size_t index, std::uint32_t exact, float* out) const {
    (void)exact;
    evaluate(index, out);
  }
  /// \brief Says that no block below slab `z` (block coordinate z < `z`) will be evaluated again,
  /// so that a field built for a single pass (LevelSetInput::single_pass) may give back what only
  /// those blocks read (the sorted particles and volumes below them). Called between evaluations,
  /// never during one; with growing `z`. The default does nothing.
  virtual void release_below(std::int32_t z) const { (void)z; }
  /// \brief Bytes the field holds (particle copies, densities, classification).
  virtual std::uint64_t memory_bytes() const = 0;
  virtual FieldStats stats() const { return {}; }
  /// \brief Per-particle densities in input order, if the level set has them (else empty). Made on
  /// request, after extraction, so that they do not add to the working set's peak.
  virtual std::vector<float> particle_densities() const { return {}; }

  /// \brief Floats after a block's B³ values in the buffers handed to evaluate().
  static constexpr std::size_t kPadding = 16;
};

}  // namespace surfrec::levelset
