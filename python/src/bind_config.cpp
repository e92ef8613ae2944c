// surfrec.Config and surfrec.components().
#include <fstream>
#include <pybind11/stl.h>
#include <sstream>

#include "bindings.hpp"
#include "objects.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/level_set.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"
#include "surfrec/post/post_step.hpp"
#include "surfrec/recon/surface_extractor.hpp"

namespace surfrec::python {

namespace {

// The value at a dotted path ("kernel.params.table_size", "postprocess.0.type") of `config`.
const nlohmann::json& at_path(const nlohmann::json& config, const std::string& path) {
  const nlohmann::json* node = &config;
  std::stringstream parts(path);
  std::string part, pointer;
  while (std::getline(parts, part, '.')) {
    pointer += "/" + part;
    if (node->is_array()) {
      std::size_t index = 0;
      try {
        index = std::stoul(part);
      } catch (...) {
        throw ConfigError(pointer, "is a list; use a number to pick an element");
      }
      if (index >= node->size()) throw ConfigError(pointer, "no such list element");
      node = &(*node)[index];
    } else if (node->is_object() && node->contains(part)) {
      node = &(*node)[part];
    } else {
      throw ConfigError(pointer, "no such key");
    }
  }
  return *node;
}

py::dict param_dict(const config::ParamInfo& info) {
  py::dict d;
  d["key"] = info.key;
  d["kind"] = info.kind;
  d["default"] = to_python(info.default_value);
  if (info.kind == "number" || info.kind == "integer" || info.kind == "vector3") {
    d["min"] = info.min;
    d["max"] = info.max;
    d["min_exclusive"] = info.min_exclusive;
    d["max_exclusive"] = info.max_exclusive;
  }
  if (!info.choices.empty()) d["choices"] = info.choices;
  d["description"] = info.description;
  d["affects_output"] = info.affects_output;
  return d;
}

py::list param_list(const std::vector<config::ParamInfo>& infos) {
  py::list out;
  for (const auto& info : infos) out.append(param_dict(info));
  return out;
}

template <class I>
py::list component_list(const Registry<I>& registry, const std::string& slot) {
  py::list out;
  for (const std::string& name : registry.names()) {
    py::dict c;
    c["name"] = name;
    c["description"] = registry.find(name)->description;
    c["params"] = param_list(config::component_params(slot, name));
    out.append(c);
  }
  return out;
}

py::dict components() {
  py::dict out;
  out["top_level"] = param_list(config::top_level_params());
  out["kernel"] = component_list(kernels::kernel_registry(), "kernel");
  out["neighbor_search"] = component_list(neighbors::neighbor_search_registry(), "neighbor_search");
  out["level_set"] = component_list(levelset::level_set_registry(), "level_set");
  out["extractor"] = component_list(recon::extractor_registry(), "extractor");
  out["postprocess"] = component_list(post::post_step_registry(), "postprocess");
  out["particle_filter"] = param_list(config::particle_filter_params());
  return out;
}

void save(const Config& c, const py::handle& path) {
  const std::filesystem::path file = path_from(path);
  io::write_atomically(file, [&](const std::filesystem::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out << c.effective.dump(2) << '\n';
    out.flush();
    if (!out) throw IoError(file, "write failed (disk full?)");
  });
}

}  // namespace

void bind_config(py::module_& m) {
  py::class_<Config>(m, "Config", R"doc(
A surfrec configuration: the same JSON as ``surfrec frame -c FILE`` and the viewer, validated.

``Config()`` is the defaults, ``Config({...})`` a dict, ``Config("file.json")`` a file.
``set("kernel.type", "poly6")`` changes a value by dotted path (as ``--set``); the hash and the
output file names are those of the CLI.
)doc")
      .def(py::init([](const py::handle& source) { return config_from(source); }), py::arg("source") = py::none())
      .def(
          "set",
          [](Config& c, const std::string& path, const py::handle& value) {
            Config changed = c;
            config::apply_override(changed.raw, path + "=" + py::str(py::module_::import("json").attr("dumps")(value)).cast<std::string>());
            changed.validate();
            c = std::move(changed);
          },
          py::arg("path"), py::arg("value"),
          "Sets a value by dotted path (e.g. ``\"kernel.type\"``, ``\"postprocess.0.params.iterations\"``) and "
          "validates; raises surfrec.ConfigError (and leaves the config unchanged) if the result is invalid.")
      .def(
          "get", [](const Config& c, const std::string& path) { return to_python(at_path(c.effective, path)); },
          py::arg("path"), "The effective value at a dotted path (defaults filled in).")
      .def(
          "to_dict", [](const Config& c) { return to_python(c.effective); },
          "The effective configuration (every default filled in) as a dict.")
      .def("save", &save, py::arg("path"), "Writes the effective configuration as JSON (atomically).")
      .def_property_readonly(
          "hash", [](const Config& c) { return config::config_hash(c.effective); },
          "The eight hex digits in output file names: those of the CLI for the same configuration.")
      .def(
          "mesh_path",
          [](const Config& c, const py::handle& input, const py::handle& output_dir) {
            const std::filesystem::path folder = output_dir.is_none() ? std::filesystem::path() : path_from(output_dir);
            const std::string format = c.effective.at("output").at("format").get<std::string>();
            return io::display(batch::mesh_path_for(path_from(input), folder, config::config_hash(c.effective), format));
          },
          py::arg("input"), py::arg("output_dir") = py::none(),
          "Where the CLI writes the mesh of particle file `input`: <dir>/<stem>_surface_<hash>.<format>.")
      .def("__repr__", [](const Config& c) { return "<surfrec.Config " + config::config_hash(c.effective) + ">"; });

  m.def("components", &components, R"doc(
Every registered component with its parameters: a dict of slot → list of
``{"name", "description", "params": [{"key", "kind", "default", "min", "max", "choices",
"description", "affects_output"}]}``, plus ``"top_level"`` and ``"particle_filter"`` parameter lists.
)doc");
  m.def("default_config", [] { return to_python(config::default_config()); }, "The built-in defaults as a dict.");
}

}  // namespace surfrec::python
