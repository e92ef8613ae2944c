// `surfrec info FILE... [--json]`: for particle files the format, particle count, bounding box and
// attribute ranges; for meshes also cells, topology (closed, boundary and non-manifold edges,
// components, Euler characteristic), area and enclosed volume.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::cli {

namespace {

using nlohmann::json;

struct InfoOptions {
  std::vector<std::string> files;
  bool json_output = false;
};

json bounds_json(const Aabb& box) {
  return {{"min", {box.min.x, box.min.y, box.min.z}}, {"max", {box.max.x, box.max.y, box.max.z}}};
}

json attributes_json(const std::vector<Attribute>& attributes) {
  json out = json::array();
  for (const auto& a : attributes) {
    json ranges = json::array();
    for (int c = 0; c < a.components; ++c) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (std::size_t i = 0; i < a.size(); ++i) {
        const double v = a.value(i, c);
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
      ranges.push_back({lo, hi});
    }
    out.push_back({{"name", a.name},
                   {"type", a.type == ScalarType::Int32 ? "int32" : "float32"},
                   {"components", a.components},
                   {"ranges", ranges}});
  }
  return out;
}

// Area and enclosed (signed) volume of the cells, quads split along a diagonal.
std::pair<double, double> area_and_volume(const TriangleMesh& mesh) {
  double area = 0, volume = 0;
  const auto add = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) {
    const Vec3f p = mesh.vertices[a], q = mesh.vertices[b], r = mesh.vertices[c];
    area += 0.5 * static_cast<double>(norm(cross(q - p, r - p)));
    volume += static_cast<double>(dot(p, cross(q, r))) / 6.0;
  };
  for (const auto& t : mesh.triangles) add(t[0], t[1], t[2]);
  for (const auto& q : mesh.quads) add(q[0], q[1], q[2]), add(q[0], q[2], q[3]);
  return {area, volume};
}

json mesh_json(const std::string& file, const TriangleMesh& mesh) {
  Aabb box;
  for (const Vec3f& v : mesh.vertices) box.extend(v);
  const MeshTopology t = analyze_topology(mesh);
  const auto [area, volume] = area_and_volume(mesh);
  const long long euler = static_cast<long long>(mesh.vertices.size()) - static_cast<long long>(t.edges) +
                          static_cast<long long>(mesh.triangles.size() + mesh.quads.size());
  return {{"file", file},
          {"kind", "mesh"},
          {"format", io::mesh_formats().for_path(file, false).name()},
          {"vertices", mesh.vertices.size()},
          {"triangles", mesh.triangles.size()},
          {"quads", mesh.quads.size()},
          {"normals", !mesh.normals.empty()},
          {"bounds", bounds_json(box)},
          {"attributes", attributes_json(mesh.attributes)},
          {"closed_manifold", t.closed_manifold()},
          {"edges", t.edges},
          {"boundary_edges", t.boundary_edges},
          {"nonmanifold_edges", t.nonmanifold_edges},
          {"misoriented_edges", t.misoriented_edges},
          {"degenerate_cells", t.degenerate_triangles},
          {"components", t.components},
          {"euler_characteristic", euler},
          {"area", area},
          {"volume", volume}};
}

json particles_json(const std::string& file) {
  const io::ParticleFormat& format = io::particle_formats().detect(file);
  const ParticleSet set = io::read_particles(file);
  return {{"file", file},
          {"kind", "particles"},
          {"format", format.name()},
          {"particles", set.size()},
          {"bounds", bounds_json(set.bounds())},
          {"attributes", attributes_json(set.attributes)}};
}

// A mesh if a mesh format reads cells from it; otherwise particles (point clouds in .vtk/.ply too).
json info_json(const std::string& file) {
  const std::string ext = io::lower_extension(file);
  bool mesh_format = false;
  for (const auto& name : {".vtk", ".vtp", ".ply", ".obj"}) mesh_format = mesh_format || ext == name;
  if (mesh_format) {
    try {
      TriangleMesh mesh = io::read_mesh(file);
      if (!mesh.triangles.empty() || !mesh.quads.empty() || ext == ".obj") return mesh_json(file, mesh);
    } catch (const IoError&) {
      if (ext == ".obj") throw;  // a particle reader says why for the others
    }
  }
  return particles_json(file);
}

void print_bounds(const json& b) {
  std::printf("  bounds     min (%.6g %.6g %.6g)  max (%.6g %.6g %.6g)\n", b["min"][0].get<double>(),
              b["min"][1].get<double>(), b["min"][2].get<double>(), b["max"][0].get<double>(),
              b["max"][1].get<double>(), b["max"][2].get<double>());
}

void print_attributes(const json& attributes) {
  for (const auto& a : attributes) {
    std::printf("  attribute  %-12s %s x%d", a["name"].get<std::string>().c_str(), a["type"].get<std::string>().c_str(),
                a["components"].get<int>());
    for (const auto& r : a["ranges"]) std::printf("  [%.6g, %.6g]", r[0].get<double>(), r[1].get<double>());
    std::printf("\n");
  }
}

void print_info(const json& j) {
  std::printf("%s\n  format     %s\n", j["file"].get<std::string>().c_str(), j["format"].get<std::string>().c_str());
  if (j["kind"] == "particles") {
    std::printf("  particles  %zu\n", j["particles"].get<std::size_t>());
  } else {
    std::printf("  vertices   %zu\n  triangles  %zu\n", j["vertices"].get<std::size_t>(), j["triangles"].get<std::size_t>());
    if (j["quads"].get<std::size_t>() > 0) std::printf("  quads      %zu\n", j["quads"].get<std::size_t>());
  }
  print_bounds(j["bounds"]);
  print_attributes(j["attributes"]);
  if (j["kind"] == "mesh") {
    std::printf("  topology   %s: %zu boundary, %zu non-manifold, %zu misoriented edges; %zu components, "
                "Euler characteristic %lld\n",
                j["closed_manifold"].get<bool>() ? "closed manifold" : "open or non-manifold",
                j["boundary_edges"].get<std::size_t>(), j["nonmanifold_edges"].get<std::size_t>(),
                j["misoriented_edges"].get<std::size_t>(), j["components"].get<std::size_t>(),
                j["euler_characteristic"].get<long long>());
    std::printf("  area       %.6g\n  volume     %.6g%s\n", j["area"].get<double>(), j["volume"].get<double>(),
                j["closed_manifold"].get<bool>() ? "" : " (not closed: not a volume)");
    if (j["normals"].get<bool>()) std::printf("  normals    per vertex\n");
  }
}

}  // namespace

Run add_info_command(CLI::App& app) {
  auto options = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info", "Print format, counts, bounds and attributes of particle files, and the topology of meshes");
  cmd->add_option("files", options->files,
                  "particle files (.bgeo, .bgeo.gz, .vtk, .vtu, .vtp, .ply, .xyz) or meshes (.vtk, .vtp, .ply, .obj)")
      ->required();
  cmd->add_flag("--json", options->json_output, "print one JSON object per file (one per line)");
  return [options] {
    int failures = 0;
    for (const auto& f : options->files) {
      try {
        const json j = info_json(f);
        if (options->json_output) std::cout << j.dump() << std::endl;
        else print_info(j);
      } catch (const Error& e) {
        std::cerr << "surfrec: error: " << e.what() << '\n';
        ++failures;
      }
    }
    return failures == 0 ? 0 : 1;
  };
}

}  // namespace surfrec::cli
