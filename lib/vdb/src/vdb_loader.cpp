#include <string>

#include "surfrec/core/error.hpp"
#include "surfrec/core/plugin.hpp"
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
    const PluginFunction found =
        load_plugin_function("the OpenVDB plugin", plugin_candidates(), plugin_write_symbol, "SURFREC_VDB_PLUGIN");
    return Plugin{reinterpret_cast<PluginWrite>(found.address), found.error};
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
  return surfrec::plugin_candidates("SURFREC_VDB_PLUGIN", SURFREC_VDB_PLUGIN_FILE);
}

std::unique_ptr<io::VolumeFormat> make_vdb_format() { return std::make_unique<VdbFormat>(); }

void register_vdb_format(io::VolumeFormatRegistry& registry) { registry.add(make_vdb_format()); }

}  // namespace surfrec::vdb
