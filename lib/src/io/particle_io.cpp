#include "surfrec/io/particle_io.hpp"

#include "surfrec/core/registry.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io {

void ParticleFormatRegistry::add(std::unique_ptr<ParticleFormat> format) {
  for (auto& existing : formats_)
    if (existing->name() == format->name()) {
      existing = std::move(format);
      return;
    }
  formats_.push_back(std::move(format));
}

const ParticleFormat* ParticleFormatRegistry::find(std::string_view name) const {
  for (const auto& f : formats_)
    if (f->name() == name) return f.get();
  return nullptr;
}

std::vector<std::string> ParticleFormatRegistry::names() const {
  std::vector<std::string> out;
  for (const auto& f : formats_) out.push_back(f->name());
  return out;
}

const ParticleFormat& ParticleFormatRegistry::detect(const std::filesystem::path& path) const {
  const std::string head = read_file_head(path, 512);
  const std::string ext = lower_extension(path);
  for (const auto& f : formats_)
    for (const auto& e : f->extensions())
      if (e == ext && f->sniff(head)) return *f;
  for (const auto& f : formats_)
    if (f->has_signature() && f->sniff(head)) return *f;
  std::vector<std::string> known;
  for (const auto& f : formats_)
    for (const auto& e : f->extensions()) known.push_back(e);
  if (head.empty()) throw IoError(path, "file is empty");
  throw IoError(path, "not a recognised particle file (by content); supported: " + join_names(known), 0);
}

ParticleSet ParticleFormat::read_with(const std::filesystem::path& path, const ReadOptions& options) const {
  ParticleSet set = read(path);
  if (!options.attributes) std::vector<Attribute>().swap(set.attributes);
  return set;
}

void ParticleFormat::write(const ParticleSet&, const std::filesystem::path& path) const {
  throw IoError(path, "the " + name() + " format cannot be written");
}

void write_particles(const ParticleSet& particles, const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  for (const auto& name : particle_formats().names()) {
    const ParticleFormat* f = particle_formats().find(name);
    if (!f->can_write()) continue;
    for (const auto& e : f->extensions())
      if (e == ext) {
        write_atomically(path, [&](const std::filesystem::path& temp) { f->write(particles, temp); });
        return;
      }
  }
  throw IoError(path, "cannot write particles with extension \"" + ext + "\" (writable: .bgeo, .xyz)");
}

ParticleSet ParticleFormat::parse(std::span<const std::uint8_t>, const std::filesystem::path& name) const {
  throw IoError(name, "the " + this->name() + " format reads only from files, not from memory");
}

namespace {
ParticleSet checked(ParticleSet set, const std::filesystem::path& path) {
  if (set.positions.empty()) throw IoError(path, "contains no particles");
  for (std::size_t i = 0; i < set.positions.size(); ++i)
    if (!is_finite(set.positions[i]))
      throw IoError(path, "particle " + std::to_string(i) + " has a non-finite position (NaN or Inf)");
  for (const auto& a : set.attributes)
    if (a.size() != set.positions.size())
      throw IoError(path, "attribute \"" + a.name + "\" has " + std::to_string(a.size()) + " values for " +
                              std::to_string(set.positions.size()) + " particles");
  return set;
}
}  // namespace

ParticleSet read_particles(const std::filesystem::path& path) {
  return checked(particle_formats().detect(path).read(path), path);
}

ParticleSet read_particles(const std::filesystem::path& path, const ReadOptions& options) {
  return checked(particle_formats().detect(path).read_with(path, options), path);
}

ParticleSet read_particles_from_memory(std::span<const std::uint8_t> bytes, std::string_view format,
                                       const std::filesystem::path& name) {
  const ParticleFormat* f = particle_formats().find(format);
  if (!f) throw IoError(name, "unknown particle format \"" + std::string(format) + "\"; known: " +
                                  join_names(particle_formats().names()));
  return checked(f->parse(bytes, name), name);
}

}  // namespace surfrec::io
