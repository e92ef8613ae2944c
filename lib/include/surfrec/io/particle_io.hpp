#pragma once
/// \file
/// \brief Reading particle files; formats are looked up in a registry by content and extension.

#include <filesystem>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "surfrec/core/particle_set.hpp"

namespace surfrec::io {

/// \brief What to read of a particle file.
/// \ingroup io
struct ReadOptions {
  /// \brief False: positions only. Formats that can skip their attribute arrays do not hold them
  /// while reading (a frame's peak memory is often its read); the others drop them after.
  bool attributes = true;
};

/// \brief A particle file format. Implementations are stateless and thread-safe.
/// \ingroup io
class ParticleFormat {
 public:
  virtual ~ParticleFormat() = default;
  /// \brief Registry name, e.g. "bgeo".
  virtual std::string name() const = 0;
  /// \brief Lower-case extensions including the dot, e.g. {".bgeo", ".bgeo.gz"}.
  virtual std::vector<std::string> extensions() const = 0;
  /// \brief True if the first bytes of a file (at most 512, possibly fewer) look like this format.
  /// Only used when the extension does not decide.
  virtual bool sniff(std::string_view head) const = 0;
  /// \brief False for formats without a signature (raw `.xyz`): then only the extension selects them.
  virtual bool has_signature() const { return true; }
  /// \brief Reads the whole file.
  /// \throw IoError naming the file and the offset or line of the problem.
  virtual ParticleSet read(const std::filesystem::path& path) const = 0;
  /// \brief read() with `options`; the default reads everything and drops what was not asked for.
  virtual ParticleSet read_with(const std::filesystem::path& path, const ReadOptions& options) const;
  /// \brief True if parse() reads file contents already in memory.
  virtual bool can_parse_memory() const { return false; }
  /// \brief Reads particles from the bytes of a file; `name` only appears in error messages.
  /// \throw IoError naming `name` on any problem, or if the format reads only from files.
  virtual ParticleSet parse(std::span<const std::uint8_t> bytes, const std::filesystem::path& name) const;
  /// \brief True if write() is implemented.
  virtual bool can_write() const { return false; }
  /// \brief Writes `particles` into `path` (the caller handles atomic renaming; see write_particles()).
  /// \throw IoError if the format cannot be written or the write fails.
  virtual void write(const ParticleSet& particles, const std::filesystem::path& path) const;
};

/// \brief The registered particle formats (the built-ins are added by register_builtin_particle_formats()).
/// \ingroup io
class ParticleFormatRegistry {
 public:
  void add(std::unique_ptr<ParticleFormat> format);
  /// \brief Format for `path`: first one whose extension matches and whose sniff accepts the
  /// content, else the first whose sniff accepts the content.
  /// \throw IoError if the file cannot be opened or no format recognises it.
  const ParticleFormat& detect(const std::filesystem::path& path) const;
  const ParticleFormat* find(std::string_view name) const;
  std::vector<std::string> names() const;

 private:
  std::vector<std::unique_ptr<ParticleFormat>> formats_;
};

/// \brief The process-wide particle format registry, with the built-in formats registered.
ParticleFormatRegistry& particle_formats();

/// \brief Writes a particle file atomically, in the format given by the extension (.bgeo, .xyz).
/// \throw IoError naming the file.
void write_particles(const ParticleSet& particles, const std::filesystem::path& path);

/// \brief Reads a particle file, detecting the format; checks for NaN/Inf positions and zero particles.
/// \throw IoError on any problem, naming the file.
ParticleSet read_particles(const std::filesystem::path& path);

/// \brief read_particles() with `options` (e.g. positions only).
/// \throw IoError on any problem, naming the file.
ParticleSet read_particles(const std::filesystem::path& path, const ReadOptions& options);

/// \brief Reads particles from file contents in memory with the registered format `format`
/// (e.g. "bgeo", "ply", "xyz"), with the same checks as read_particles(); `name` is used in messages.
/// \throw IoError on any problem, or if the format is unknown or reads only from files.
ParticleSet read_particles_from_memory(std::span<const std::uint8_t> bytes, std::string_view format,
                                       const std::filesystem::path& name);

}  // namespace surfrec::io
