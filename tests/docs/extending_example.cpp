// The worked example of docs/extending.md: a new kernel, registered and used for a reconstruction.
// docs/extending.md includes this file verbatim, so this test is what keeps the guide compiling.
#include <doctest/doctest.h>

#include <algorithm>
#include <memory>
#include <numbers>

#include "helpers/synthetic.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/config/param_reader.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/recon/reconstruct.hpp"

namespace example {

// Step 1: implement the interface. The spiky kernel of Müller et al. 2003 with support H = 2h:
//   W(r) = 15 / (π H⁶) · (H − r)³   for r < H, else 0.
class SpikyKernel final : public surfrec::kernels::Kernel {
 public:
  std::string name() const override { return "spiky"; }
  double value(double r, double h) const override {
    const double big_h = 2.0 * h;
    if (r >= big_h) return 0.0;
    const double d = big_h - r;
    return coefficient(big_h) * d * d * d;
  }
  double derivative(double r, double h) const override {
    const double big_h = 2.0 * h;
    if (r >= big_h) return 0.0;
    const double d = big_h - r;
    return -3.0 * coefficient(big_h) * d * d;
  }

 private:
  static double coefficient(double big_h) {
    const double h3 = big_h * big_h * big_h;
    return 15.0 / (std::numbers::pi * h3 * h3);
  }
};

// Step 2: the factory reads the "params" object through the ParamReader. Every read names its
// default, range and meaning; `surfrec config --reference` lists them, and a key the factory
// does not read is an error for the user.
std::unique_ptr<surfrec::kernels::Kernel> make_spiky_kernel(surfrec::config::ParamReader& params) {
  const long long table_size = params.integer("table_size", 4096, 16, 1 << 20, "samples of the kernel table over r²");
  auto kernel = std::make_unique<SpikyKernel>();
  kernel->set_table_size(static_cast<std::size_t>(table_size));
  return kernel;
}

// Step 3: one registration line. A built-in goes into lib/src/register_builtins.cpp; code outside
// the library calls this before it builds a configuration.
void register_spiky_kernel() {
  surfrec::kernels::kernel_registry().add("spiky", "Mueller et al. 2003 spiky kernel, support 2h", make_spiky_kernel);
}

}  // namespace example

TEST_CASE("extending.md: a new kernel shows up in the registry and reconstructs a closed sphere") {
  using namespace surfrec;
  example::register_spiky_kernel();
  const auto names = kernels::kernel_registry().names();
  CHECK(std::find(names.begin(), names.end(), "spiky") != names.end());

  // Step 4: select it in a configuration, like any built-in.
  nlohmann::json cfg = config::default_config();
  cfg["particle_radius"] = 0.025;
  cfg["kernel"] = {{"type", "spiky"}, {"params", {{"table_size", 2048}}}};
  const config::Settings settings = config::build_settings(cfg);
  CHECK(settings.pipeline.kernel->name() == "spiky");
  CHECK(settings.effective["kernel"]["params"]["table_size"] == 2048);

  const ParticleSet particles = test::jittered_sphere(0.3f, 0.025f);
  const recon::Reconstruction rec = recon::reconstruct_surface(particles, settings.pipeline);
  const MeshTopology topology = analyze_topology(rec.mesh);
  CHECK(rec.mesh.triangles.size() > 1000);
  CHECK(topology.closed_manifold());
  CHECK(topology.components == 1);
  CHECK(signed_volume(rec.mesh) > 0);
}
