#pragma once
/// \file
/// \brief The C++ objects behind the Python classes `Particles`, `Mesh` and `Config`, and the
/// conversions between them, numpy arrays and JSON.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/recon/reconstruct.hpp"

namespace surfrec::python {

namespace py = pybind11;

/// \brief `surfrec.Particles`: positions and attributes as numpy arrays that view either memory
/// the library read (a file) or the arrays the caller passed (without a copy where the dtype and
/// layout match).
struct Particles {
  std::shared_ptr<const ParticleSet> owned;  ///< what read_particles() read; null for caller arrays
  py::array positions;                       ///< (N, 3) float32, C-contiguous
  std::vector<std::pair<std::string, py::array>> attributes;  ///< (N,) or (N, k) float32 / int32

  /// \brief The particles as the library reads them (valid while this object lives).
  ParticleView view() const;
  /// \brief Views of everything in `set` (arrays whose base keeps `set` alive).
  static Particles of(std::shared_ptr<const ParticleSet> set);
  /// \brief From caller arrays: `positions` any (N, 3) array (float32 C-contiguous ones are used as
  /// they are, others converted), `attributes` a dict name → (N,) or (N, k ≤ 4) array or None.
  static Particles from_arrays(const py::handle& positions, const py::handle& attributes);
};

/// \brief `surfrec.Mesh`: a reconstruction's result, or a mesh read from a file.
struct Mesh {
  TriangleMesh mesh;
  recon::ReconstructionStats stats;
  std::vector<float> densities;  ///< per reconstructed particle (may be empty)
  std::string config_hash;       ///< of the configuration that made it (empty if read)
  bool binary = true;            ///< the configuration's output.binary: Mesh.write()'s default
};

/// \brief `surfrec.Config`: the configuration as given (`raw`) and validated (`effective`).
struct Config {
  nlohmann::json raw;
  nlohmann::json effective;
  std::string origin;  ///< the file it was read from, for messages (empty otherwise)
  /// \brief Validates `raw` and fills `effective`.
  /// \throw ConfigError as the CLI words it (with " (in FILE)" when read from a file)
  void validate();
};

/// \brief A Python object (dict, list, numbers …) as JSON, through Python's json module.
nlohmann::json to_json(const py::handle& value);
/// \brief JSON as Python objects.
py::object to_python(const nlohmann::json& value);
/// \brief A `config` argument: None (the defaults), a dict, a path (str or os.PathLike) or a Config.
Config config_from(const py::handle& source);
/// \brief A path argument (str or os.PathLike).
std::filesystem::path path_from(const py::handle& value);

/// \brief An (n, k) array of `T` viewing `data` (n·k values), kept alive by `base`; (n,) if `k` is 1
/// and `flatten_single`.
template <class T>
py::array view_array(const T* data, std::size_t n, std::size_t k, const py::handle& base, bool flatten_single = false) {
  if (flatten_single && k == 1)
    return py::array_t<T>({static_cast<py::ssize_t>(n)}, {static_cast<py::ssize_t>(sizeof(T))}, data, base);
  return py::array_t<T>({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(k)},
                        {static_cast<py::ssize_t>(k * sizeof(T)), static_cast<py::ssize_t>(sizeof(T))}, data, base);
}

/// \brief The statistics as the CLI's `--json` metrics print them.
py::dict stats_dict(const recon::ReconstructionStats& stats);

}  // namespace surfrec::python
