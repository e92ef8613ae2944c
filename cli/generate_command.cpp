// `surfrec generate`: a deterministic synthetic splash scene (pool, falling column and drop, a thin
// crown sheet and spray), so that a fresh clone has something real to reconstruct.
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::cli {

namespace {

struct GenerateOptions {
  std::string output_dir = "example";
  double radius = 0.025;
  int frames = 1;
  unsigned seed = 1;
};

// Portable uniform numbers: the same sequence on every platform and standard library.
class Random {
 public:
  explicit Random(unsigned seed) : state_(seed * 0x9E3779B97F4A7C15ull + 1) {}
  double uniform() {  // [0, 1)
    state_ ^= state_ << 13;
    state_ ^= state_ >> 7;
    state_ ^= state_ << 17;
    return static_cast<double>(state_ >> 11) * (1.0 / 9007199254740992.0);
  }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

 private:
  std::uint64_t state_;
};

struct SceneBuilder {
  ParticleSet set;
  Attribute velocity{"velocity", ScalarType::Float32, 3, {}, {}};
  Attribute id{"id", ScalarType::Int32, 1, {}, {}};
  Random rng;
  double d;  // spacing 2r

  SceneBuilder(double r, unsigned seed) : rng(seed), d(2 * r) {}
  void add(double x, double y, double z, double vx, double vy, double vz) {
    const double j = 0.05 * d;
    set.positions.push_back({static_cast<float>(x + rng.uniform(-j, j)), static_cast<float>(y + rng.uniform(-j, j)),
                             static_cast<float>(z + rng.uniform(-j, j))});
    velocity.floats.insert(velocity.floats.end(), {static_cast<float>(vx), static_cast<float>(vy), static_cast<float>(vz)});
    id.ints.push_back(static_cast<std::int32_t>(id.ints.size()));
  }
  // Cell-centred lattice points of a box.
  template <class F>
  void box(double x0, double x1, double y0, double y1, double z0, double z1, F keep_and_velocity) {
    for (double z = z0 + d / 2; z < z1; z += d)
      for (double y = y0 + d / 2; y < y1; y += d)
        for (double x = x0 + d / 2; x < x1; x += d) keep_and_velocity(x, y, z);
  }
};

ParticleSet make_splash_frame(double r, int frame, int frames, unsigned seed) {
  SceneBuilder s(r, seed);
  const double t = frames > 1 ? 0.4 * frame / (frames - 1) : 0.2;  // seconds
  const double g = 9.81;
  // Pool: a shallow slab 2 × 0.1 × 1.2.
  s.box(-1.0, 1.0, 0.0, 0.1, -0.6, 0.6, [&](double x, double y, double z) { s.add(x, y, z, 0, 0, 0); });
  // A falling column (dam-break block) at the left, slumping with time.
  const double slump = 0.3 * t;
  s.box(-1.0, -0.6 + slump, 0.1, 0.6 - slump, -0.3, 0.3, [&](double x, double y, double z) { s.add(x, y, z, 1.5, -0.5, 0); });
  // A drop falling onto the pool.
  const double cy = 0.7 - 0.5 * g * t * t * 0.3, R = 0.15;
  s.box(0.2 - R, 0.2 + R, cy - R, cy + R, -R, R, [&](double x, double y, double z) {
    const double dx = x - 0.2, dy = y - cy, dz = z;
    if (dx * dx + dy * dy + dz * dz <= R * R) s.add(x, y, z, 0, -g * t * 0.3, 0);
  });
  // A thin crown sheet, one particle thick, rising from the pool.
  const double crown_R = 0.25 + 0.3 * t, height = 0.08 + 0.2 * t;
  const int around = static_cast<int>(2 * 3.14159265 * crown_R / s.d);
  for (int k = 0; k < around; ++k) {
    const double a = 2 * 3.14159265 * k / around;
    for (double y = 0.1 + s.d / 2; y < 0.1 + height; y += s.d)
      s.add(0.2 + crown_R * std::cos(a), y, crown_R * std::sin(a), std::cos(a), 1.0, std::sin(a));
  }
  // Spray: singletons and small clumps flying out.
  for (int k = 0; k < 60; ++k) {
    const double a = s.rng.uniform(0, 2 * 3.14159265), speed = s.rng.uniform(0.5, 2.0), up = s.rng.uniform(1.0, 3.0);
    const double x = 0.2 + (crown_R + speed * t) * std::cos(a), z = (crown_R + speed * t) * std::sin(a);
    const double y = 0.1 + height + up * t - 0.5 * g * t * t * 0.5 + 0.05;
    const int clump = k % 4 == 0 ? 1 + static_cast<int>(s.rng.uniform(0, 6)) : 1;
    for (int c = 0; c < clump; ++c)
      s.add(x + (c % 2) * s.d, std::max(0.12, y) + (c / 2) * s.d, z, speed * std::cos(a), up - g * t, speed * std::sin(a));
  }
  s.set.attributes = {s.id, s.velocity};
  return s.set;
}

}  // namespace

Run add_generate_command(CLI::App& app) {
  auto o = std::make_shared<GenerateOptions>();
  CLI::App* cmd = app.add_subcommand("generate", "Write a deterministic synthetic splash scene (BGEO frames)");
  cmd->add_option("--output-dir,-o", o->output_dir, "folder for splash_<k>.bgeo")->capture_default_str();
  cmd->add_option("--radius,-r", o->radius, "particle radius")->capture_default_str()->check(CLI::Range(1e-6, 1e3));
  cmd->add_option("--frames,-n", o->frames, "number of frames")->capture_default_str()->check(CLI::Range(1, 10000));
  cmd->add_option("--seed", o->seed, "random seed")->capture_default_str();
  return [o] {
    // The scene fills about 0.38 cubic units at a spacing of 2r: refuse before allocating for it.
    const double estimate = 0.38 / std::pow(2 * o->radius, 3);
    constexpr double max_particles = 50e6;
    if (estimate > max_particles)
      throw InvalidInput("generate: --radius " + std::to_string(o->radius) + " would make about " +
                         std::to_string(static_cast<long long>(estimate)) + " particles per frame, more than " +
                         std::to_string(static_cast<long long>(max_particles)) + "; use a radius of at least " +
                         std::to_string(0.5 * std::cbrt(0.38 / max_particles)));
    std::filesystem::create_directories(o->output_dir);
    for (int f = 1; f <= o->frames; ++f) {
      const ParticleSet set = make_splash_frame(o->radius, f - 1, o->frames, o->seed);
      const auto path = std::filesystem::path(o->output_dir) / ("splash_" + std::to_string(f) + ".bgeo");
      io::write_particles(set, path);
      std::printf("%s  %zu particles\n", io::display(path).c_str(), set.size());
    }
    return 0;
  };
}

}  // namespace surfrec::cli
