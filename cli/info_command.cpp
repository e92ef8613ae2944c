// `surfrec info FILE...`: format, particle count, bounding box and attribute ranges.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <limits>

#include "commands.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::cli {

namespace {

struct InfoOptions {
  std::vector<std::string> files;
};

void print_info(const std::string& file) {
  const io::ParticleFormat& format = io::particle_formats().detect(file);
  const ParticleSet set = io::read_particles(file);
  const Aabb box = set.bounds();
  std::printf("%s\n  format     %s\n  particles  %zu\n", file.c_str(), format.name().c_str(), set.size());
  std::printf("  bounds     min (%.6g %.6g %.6g)  max (%.6g %.6g %.6g)\n", box.min.x, box.min.y, box.min.z, box.max.x,
              box.max.y, box.max.z);
  for (const auto& a : set.attributes) {
    std::printf("  attribute  %-12s %s x%d", a.name.c_str(), a.type == ScalarType::Int32 ? "int32" : "float32",
                a.components);
    for (int c = 0; c < a.components; ++c) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (std::size_t i = 0; i < a.size(); ++i) {
        const double v = a.value(i, c);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      std::printf("  [%.6g, %.6g]", lo, hi);
    }
    std::printf("\n");
  }
}

}  // namespace

Run add_info_command(CLI::App& app) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand("info", "Print format, particle count, bounds and attributes of particle files");
  cmd->add_option("files", options->files, "particle files (.bgeo, .bgeo.gz, .vtk, .vtu, .vtp, .ply, .xyz)")->required();
  return [options] {
    int failures = 0;
    for (const auto& f : options->files) {
      try {
        print_info(f);
      } catch (const Error& e) {
        std::cerr << "surfrec: error: " << e.what() << '\n';
        ++failures;
      }
    }
    return failures == 0 ? 0 : 1;
  };
}

}  // namespace surfrec::cli
