#include "objects.hpp"

#include "surfrec/batch/frame_job.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::python {

namespace {
std::string shape_text(const py::array& a) {
  std::string out = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) out += (d ? ", " : "") + std::to_string(a.shape(d));
  return out + (a.ndim() == 1 ? ",)" : ")");
}

// An attribute array: integers become int32, everything else float32; (N,) or (N, k ≤ 4).
std::pair<std::string, py::array> attribute_array(const std::string& name, const py::handle& value, std::size_t n) {
  const py::array given = py::array::ensure(value);
  if (!given) throw InvalidInput("attribute \"" + name + "\" is not an array");
  py::array a;
  if (py::dtype::of<std::int32_t>().kind() == given.dtype().kind() || given.dtype().kind() == 'u')
    a = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>::ensure(given);
  else
    a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(given);
  const bool ok = (a.ndim() == 1 || (a.ndim() == 2 && a.shape(1) >= 1 && a.shape(1) <= 4)) &&
                  static_cast<std::size_t>(a.shape(0)) == n;
  if (!ok)
    throw InvalidInput("attribute \"" + name + "\" must have shape (" + std::to_string(n) + ",) or (" +
                       std::to_string(n) + ", k) with k ≤ 4 (one row per particle), got " + shape_text(given));
  return {name, a};
}
}  // namespace

ParticleView Particles::view() const {
  ParticleView v;
  v.positions = {static_cast<const Vec3f*>(positions.data()), static_cast<std::size_t>(positions.shape(0))};
  for (const auto& [name, a] : attributes) {
    AttributeView av;
    av.name = name;
    av.components = a.ndim() == 1 ? 1 : static_cast<int>(a.shape(1));
    const auto count = static_cast<std::size_t>(a.size());
    if (py::isinstance<py::array_t<std::int32_t>>(a)) {
      av.type = ScalarType::Int32;
      av.ints = {static_cast<const std::int32_t*>(a.data()), count};
    } else {
      av.floats = {static_cast<const float*>(a.data()), count};
    }
    v.attributes.push_back(std::move(av));
  }
  return v;
}

Particles Particles::of(std::shared_ptr<const ParticleSet> set) {
  Particles p;
  // The capsule owns a reference to the set: every array below keeps it alive.
  const py::capsule owner(new std::shared_ptr<const ParticleSet>(set),
                          [](void* ptr) { delete static_cast<std::shared_ptr<const ParticleSet>*>(ptr); });
  p.positions = view_array(reinterpret_cast<const float*>(set->positions.data()), set->size(), 3, owner);
  for (const Attribute& a : set->attributes) {
    const auto k = static_cast<std::size_t>(a.components);
    p.attributes.emplace_back(a.name, a.type == ScalarType::Float32
                                          ? view_array(a.floats.data(), a.size(), k, owner, true)
                                          : view_array(a.ints.data(), a.size(), k, owner, true));
  }
  p.owned = std::move(set);
  return p;
}

Particles Particles::from_arrays(const py::handle& positions, const py::handle& attributes) {
  Particles p;
  const py::array given = py::array::ensure(positions);
  if (!given) throw InvalidInput("positions must be an (N, 3) array of numbers");
  p.positions = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(given);
  if (!p.positions || p.positions.ndim() != 2 || p.positions.shape(1) != 3)
    throw InvalidInput("positions must be an (N, 3) array, got shape " + shape_text(given));
  const auto n = static_cast<std::size_t>(p.positions.shape(0));
  if (!attributes.is_none()) {
    if (!py::isinstance<py::dict>(attributes)) throw InvalidInput("attributes must be a dict of name → array");
    for (const auto& [key, value] : attributes.cast<py::dict>())
      p.attributes.push_back(attribute_array(py::str(key), value, n));
  }
  return p;
}

nlohmann::json to_json(const py::handle& value) {
  const py::object dumps = py::module_::import("json").attr("dumps");
  std::string text;
  try {
    text = py::str(dumps(value));
  } catch (const py::error_already_set& e) {
    throw ConfigError("", std::string("the configuration is not JSON-serializable: ") + e.what());
  }
  return config::parse_json_text(text, "the configuration dict");
}

py::object to_python(const nlohmann::json& value) {
  return py::module_::import("json").attr("loads")(value.dump());
}

std::filesystem::path path_from(const py::handle& value) {
  const py::object fspath = py::module_::import("os").attr("fspath");
  return std::filesystem::u8path(fspath(value).cast<std::string>());
}

void Config::validate() {
  try {
    effective = config::build_settings(raw).effective;
  } catch (const ConfigError& e) {
    if (origin.empty()) throw;
    const std::string what = e.what();
    throw ConfigError(e.pointer(), what.substr(what.find(": ") + 2) + " (in " + origin + ")");
  }
}

Config config_from(const py::handle& source) {
  if (py::isinstance<Config>(source)) return source.cast<Config>();
  Config c;
  if (source.is_none()) {
    c.raw = config::default_config();
  } else if (py::isinstance<py::dict>(source)) {
    c.raw = to_json(source);
  } else if (py::isinstance<py::str>(source) || py::hasattr(source, "__fspath__")) {
    const std::filesystem::path path = path_from(source);
    c.raw = config::load_json_file(path);
    c.origin = io::display(path);
  } else {
    throw ConfigError("", "config must be None, a dict, a path or a surfrec.Config");
  }
  c.validate();
  return c;
}

py::dict stats_dict(const recon::ReconstructionStats& stats) {
  batch::FrameResult result;
  result.stats = stats;
  result.status = batch::FrameResult::Status::done;
  result.seconds = stats.seconds;
  nlohmann::json metrics = batch::metrics_json(result);
  for (const char* key : {"frame", "input", "output", "status", "message", "peak_bytes", "peak_kind",
                          "accounted_peak_bytes"})
    metrics.erase(key);
  return to_python(metrics).cast<py::dict>();
}

}  // namespace surfrec::python
