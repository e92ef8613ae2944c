#include "surfrec/io/volume_io.hpp"

#include "surfrec/core/error.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io {

void VolumeFormatRegistry::add(std::unique_ptr<VolumeFormat> format) {
  for (auto& existing : formats_)
    if (existing->name() == format->name()) {
      existing = std::move(format);
      return;
    }
  formats_.push_back(std::move(format));
}

const VolumeFormat* VolumeFormatRegistry::find(const std::filesystem::path& path) const {
  const std::string ext = lower_extension(path);
  for (const auto& f : formats_)
    for (const auto& e : f->extensions())
      if (e == ext) return f.get();
  return nullptr;
}

std::vector<std::string> VolumeFormatRegistry::extensions() const {
  std::vector<std::string> out;
  for (const auto& f : formats_)
    for (const auto& e : f->extensions()) out.push_back(e);
  return out;
}

VolumeFormatRegistry& volume_formats() {
  static VolumeFormatRegistry registry;
  return registry;
}

bool is_volume_path(const std::filesystem::path& path) { return volume_formats().find(path) != nullptr; }

void write_volume(const LevelSetVolume& volume, const std::filesystem::path& path) {
  const VolumeFormat* format = volume_formats().find(path);
  if (!format) {
    const auto known = volume_formats().extensions();
    throw IoError(path, "cannot write volumes with extension \"" + lower_extension(path) + "\"" +
                            (known.empty() ? std::string("; this build has no volume format (built without OpenVDB)")
                                           : "; supported: " + join_names(known)));
  }
  if (!volume.phi) throw IoError(path, "cannot write a volume: the reconstruction kept no level set");
  format->check_available(path);
  write_atomically(path, [&](const std::filesystem::path& temp) { format->write(volume, temp); });
}

}  // namespace surfrec::io
