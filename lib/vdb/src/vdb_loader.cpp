#include <cstdlib>
#include <mutex>
#include <string>

#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
#include "surfrec/vdb/vdb_format.hpp"

namespace surfrec::vdb {

namespace {

/// The plugin's write function, loaded once; `error` says why when it could not be.
struct Plugin {
  PluginWrite write = nullptr;
  std::string error;
};

const Plugin& plugin() {
  static const Plugin loaded = [] {
    Plugin p;
    std::string tried;
    for (const auto& candidate : plugin_candidates()) {
      std::error_code ec;
      if (!std::filesystem::is_regular_file(candidate, ec)) {
        tried += (tried.empty() ? "" : ", ") + candidate.string();
        continue;
      }
      std::string reason;
      void* library = platform::load_library(candidate, reason);
      if (!library) {
        p.error = "the OpenVDB plugin " + candidate.string() + " could not be loaded: " + reason;
        return p;
      }
      p.write = reinterpret_cast<PluginWrite>(platform::library_symbol(library, plugin_write_symbol));
      if (!p.write) p.error = "the OpenVDB plugin " + candidate.string() + " has no " + plugin_write_symbol;
      return p;
    }
    p.error = "the OpenVDB plugin was not found (looked for " + tried + "); set SURFREC_VDB_PLUGIN to its path";
    return p;
  }();
  return loaded;
}

class VdbFormat final : public io::VolumeFormat {
 public:
  std::string name() const override { return "vdb"; }
  std::vector<std::string> extensions() const override { return {".vdb"}; }
  void check_available(const std::filesystem::path& path) const override {
    if (!plugin().write) throw IoError(path, "cannot write .vdb: " + plugin().error);
  }
  void write(const io::LevelSetVolume& volume, const std::filesystem::path& path) const override {
    const Plugin& p = plugin();
    if (!p.write) throw IoError(path, "cannot write .vdb: " + p.error);
    if (const char* failure = p.write(&volume, path.string().c_str())) throw IoError(path, failure);
  }
};

}  // namespace

std::vector<std::filesystem::path> plugin_candidates() {
  std::vector<std::filesystem::path> out;
  if (const char* env = std::getenv("SURFREC_VDB_PLUGIN"); env && *env) out.emplace_back(env);
  const std::filesystem::path built = SURFREC_VDB_PLUGIN_FILE;
  out.push_back(built);
  const auto exe = platform::executable_path();
  if (!exe.empty()) out.push_back(exe.parent_path() / built.filename());
  return out;
}

std::unique_ptr<io::VolumeFormat> make_vdb_format() { return std::make_unique<VdbFormat>(); }

void register_vdb_format(io::VolumeFormatRegistry& registry) { registry.add(make_vdb_format()); }

}  // namespace surfrec::vdb
