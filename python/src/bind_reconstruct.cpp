// surfrec.reconstruct(), surfrec.Reconstructor and surfrec.batch().
#include <mutex>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "context_bridge.hpp"
#include "objects.hpp"
#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "surfrec/recon/reconstructor.hpp"

namespace surfrec::python {

namespace {

// `config` with the keyword arguments that are not None laid over it, validated.
Config with_overrides(const py::handle& source, const py::handle& particle_radius, const py::handle& smoothing_length,
                      const py::handle& cube_size, const py::handle& iso_value) {
  Config c = config_from(source);
  if (source.is_none() && particle_radius.is_none())
    throw ConfigError("/particle_radius", "particle_radius is required (or give a config that sets it)");
  const std::pair<const char*, const py::handle*> keys[] = {{"particle_radius", &particle_radius},
                                                            {"smoothing_length", &smoothing_length},
                                                            {"cube_size", &cube_size},
                                                            {"iso_value", &iso_value}};
  bool changed = false;
  for (const auto& [key, value] : keys)
    if (!value->is_none()) {
      c.raw[key] = to_json(*value);
      changed = true;
    }
  if (changed) c.validate();
  return c;
}

int threads_from(const py::handle& threads) {
  if (threads.is_none()) return 0;
  const int n = threads.cast<int>();
  if (n < 1) throw InvalidInput("threads must be at least 1, got " + std::to_string(n));
  return n;
}

// The particles to reconstruct: a surfrec.Particles as it is, or arrays wrapped without a copy.
Particles particles_from(const py::handle& positions, const py::handle& attributes) {
  if (py::isinstance<Particles>(positions)) {
    if (!attributes.is_none()) throw InvalidInput("attributes go with arrays; a surfrec.Particles brings its own");
    return positions.cast<Particles>();
  }
  return Particles::from_arrays(positions, attributes);
}

/// The Python Reconstructor: the library's one, and a lock so that two Python threads take turns.
class PyReconstructor {
 public:
  explicit PyReconstructor(Config config)
      : config_(std::move(config)), reconstructor_(std::make_unique<recon::Reconstructor>(config_.raw)) {}

  std::shared_ptr<Mesh> reconstruct(const py::handle& positions, const py::handle& attributes, const py::handle& threads,
                                    const py::object& progress) {
    const Particles particles = particles_from(positions, attributes);
    const ParticleView view = particles.view();
    auto mesh = std::make_shared<Mesh>();
    run_with_progress(
        [&](PollingContext& ctx) {
          std::lock_guard lock(mutex_);
          recon::Reconstruction rec = reconstructor_->reconstruct(view, ctx);
          mesh->mesh = std::move(rec.mesh);
          mesh->stats = std::move(rec.stats);
          mesh->densities = std::move(rec.densities);
          for (const auto& w : ctx.warnings()) mesh->stats.warnings.push_back(w);
        },
        progress, threads_from(threads));
    mesh->config_hash = reconstructor_->config_hash();
    mesh->binary = reconstructor_->settings().output.binary;
    return mesh;
  }
  const Config& config() const { return config_; }
  const std::string& config_hash() const { return reconstructor_->config_hash(); }

 private:
  Config config_;
  std::unique_ptr<recon::Reconstructor> reconstructor_;
  std::mutex mutex_;
};

py::list batch(const py::handle& config, const py::handle& folder, const py::handle& output_dir,
               const py::handle& frames, const py::handle& pattern, const py::handle& threads, bool force,
               const py::object& progress) {
  const Config c = config_from(config);
  const std::string range = frames.is_none() ? "" : py::str(frames).cast<std::string>();
  const io::FrameSequence seq =
      io::find_frame_sequence(path_from(folder), pattern.is_none() ? "" : pattern.cast<std::string>());
  const auto selected = io::select_frames(seq.frames, range);
  if (selected.empty())
    throw InvalidInput("no frames of " + seq.pattern + " in " + io::display(path_from(folder)) + " match frames " +
                       range + " (present: " + io::describe_frame_numbers(seq.frames) + ")");
  batch::BatchOptions options;
  if (!output_dir.is_none()) options.output_dir = path_from(output_dir);
  options.threads = threads_from(threads);
  options.force = force;
  std::vector<batch::FrameResult> results;
  run_with_progress(
      [&](PollingContext& ctx) {
        ctx.report("frames", 0.0);
        const auto on_frame = [&](const batch::FrameResult&, std::size_t finished, std::size_t total) {
          ctx.report("frames", total ? static_cast<double>(finished) / static_cast<double>(total) : 1.0);
        };
        results = batch::run_batch(selected, c.raw, options, ctx, on_frame);
      },
      progress, 0);
  py::list out;
  for (const auto& r : results) out.append(to_python(batch::metrics_json(r)));
  return out;
}

constexpr const char* reconstruct_doc = R"doc(
Reconstructs the surface of one frame of particles.

positions: (N, 3) array, float32 (used in place when C-contiguous) or float64 and others
(converted), or a surfrec.Particles. The lengths smoothing_length (l: h = l·r, default 2.0),
cube_size (default 1.0) are multiples of particle_radius (r, world units), as in splashsurf and
the CLI; iso_value is c (default 0.6). A keyword given overrides the same key of ``config`` (None,
a dict, a JSON file path or a surfrec.Config; the defaults are the CLI's). attributes: dict of
per-particle arrays for post steps such as transfer_attributes. threads: OpenMP threads (default:
all). progress: called as progress(stage, fraction) about every 50 ms (fraction -1 when unknown);
returning False cancels (raises surfrec.Cancelled), as does Ctrl-C (KeyboardInterrupt).
The GIL is released while computing. Raises surfrec.ConfigError (with the JSON pointer of the
key), surfrec.InvalidInput, surfrec.IoError, with the CLI's messages.
)doc";

}  // namespace

void bind_reconstruct(py::module_& m) {
  py::class_<PyReconstructor>(m, "Reconstructor", R"doc(
One configuration, built once, for many frames: ``Reconstructor(config, particle_radius=...)``
then ``.reconstruct(positions)`` per frame (the components and their buffers are reused).
)doc")
      .def(py::init([](const py::handle& config, const py::handle& r, const py::handle& l, const py::handle& c,
                       const py::handle& t) { return std::make_unique<PyReconstructor>(with_overrides(config, r, l, c, t)); }),
           py::arg("config") = py::none(), py::kw_only(), py::arg("particle_radius") = py::none(),
           py::arg("smoothing_length") = py::none(), py::arg("cube_size") = py::none(),
           py::arg("iso_value") = py::none())
      .def("reconstruct", &PyReconstructor::reconstruct, py::arg("positions"), py::kw_only(),
           py::arg("attributes") = py::none(), py::arg("threads") = py::none(), py::arg("progress") = py::none(),
           "Reconstructs one frame (see surfrec.reconstruct).")
      .def_property_readonly("config", &PyReconstructor::config, "The validated surfrec.Config.")
      .def_property_readonly("config_hash", &PyReconstructor::config_hash, "Hash used in output file names.");

  m.def(
      "reconstruct",
      [](const py::handle& positions, const py::handle& r, const py::handle& l, const py::handle& c,
         const py::handle& t, const py::handle& config, const py::handle& attributes, const py::handle& threads,
         const py::object& progress) {
        PyReconstructor reconstructor(with_overrides(config, r, l, c, t));
        return reconstructor.reconstruct(positions, attributes, threads, progress);
      },
      py::arg("positions"), py::kw_only(), py::arg("particle_radius") = py::none(),
      py::arg("smoothing_length") = py::none(), py::arg("cube_size") = py::none(), py::arg("iso_value") = py::none(),
      py::arg("config") = py::none(), py::arg("attributes") = py::none(), py::arg("threads") = py::none(),
      py::arg("progress") = py::none(), reconstruct_doc);

  m.def("batch", &batch, py::arg("config"), py::arg("folder"), py::kw_only(), py::arg("output_dir") = py::none(),
        py::arg("frames") = py::none(), py::arg("pattern") = py::none(), py::arg("threads") = py::none(),
        py::arg("force") = false, py::arg("progress") = py::none(), R"doc(
Reconstructs the frames of a simulation folder as ``surfrec batch`` does (frames in parallel,
resumable: frames whose mesh is current are skipped unless force; one bad frame is reported and
the rest go on). frames: a range "A:B[:S]" or a number. Returns one metrics dict per frame, with
``status`` "done", "skipped", "failed" (and ``message``) or "cancelled".
)doc");
}

}  // namespace surfrec::python
