// surfrec.Particles, surfrec.Mesh, read_particles(), read_mesh().
#include <algorithm>

#include <pybind11/stl.h>

#include "bindings.hpp"
#include "objects.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::python {

namespace {

py::dict attribute_views(const std::vector<Attribute>& attributes, const py::handle& base) {
  py::dict out;
  for (const Attribute& a : attributes) {
    const auto k = static_cast<std::size_t>(a.components);
    out[py::str(a.name)] = a.type == ScalarType::Float32 ? view_array(a.floats.data(), a.size(), k, base, true)
                                                         : view_array(a.ints.data(), a.size(), k, base, true);
  }
  return out;
}

void bind_particles(py::module_& m) {
  py::class_<Particles>(m, "Particles", R"doc(
Particle positions and attributes as numpy arrays.

``read_particles`` returns views on the memory surfrec read; ``Particles(positions, attributes)``
wraps your arrays, without a copy where they already are float32 (or int32) and C-contiguous.
)doc")
      .def(py::init([](const py::handle& positions, const py::handle& attributes) {
             return Particles::from_arrays(positions, attributes);
           }),
           py::arg("positions"), py::arg("attributes") = py::none(),
           "Wraps an (N, 3) positions array and optional dict of (N,) or (N, k) attribute arrays.")
      .def_property_readonly(
          "positions", [](const Particles& p) { return p.positions; }, "(N, 3) float32 array of positions.")
      .def_property_readonly(
          "attributes",
          [](const Particles& p) {
            py::dict out;
            for (const auto& [name, a] : p.attributes) out[py::str(name)] = a;
            return out;
          },
          "dict of attribute name → (N,) or (N, k) array (velocity, density, id …).")
      .def("__len__", [](const Particles& p) { return p.positions.shape(0); })
      .def("__repr__", [](const Particles& p) {
        std::string names;
        for (const auto& [name, a] : p.attributes) names += (names.empty() ? "" : ", ") + name;
        return "<surfrec.Particles " + std::to_string(p.positions.shape(0)) + " particles, attributes [" + names + "]>";
      });

  m.def(
      "read_particles",
      [](const py::handle& path) {
        const std::filesystem::path file = path_from(path);
        std::shared_ptr<const ParticleSet> set;
        {
          py::gil_scoped_release release;
          set = std::make_shared<const ParticleSet>(io::read_particles(file));
        }
        return Particles::of(std::move(set));
      },
      py::arg("path"), R"doc(
Reads a particle file (.bgeo, .vtk, .vtu, .vtp, .ply, .xyz, .json …, the formats of ``surfrec frame``).

The positions and attributes of the result view the memory read (no copies).
Raises ``surfrec.IoError`` naming the file (and the byte offset) for unreadable files.
)doc");
}

void bind_mesh(py::module_& m) {
  py::class_<Mesh, std::shared_ptr<Mesh>>(m, "Mesh", R"doc(
A triangle mesh: ``vertices`` (V, 3) float32, ``triangles`` (T, 3) uint32, ``normals`` (V, 3) or
(0, 3), ``quads`` (Q, 4) uint32 (if a ``quads`` step made them), ``attributes`` per vertex.
Every array views the mesh's own memory, which the arrays keep alive.
)doc")
      .def_property_readonly(
          "vertices",
          [](const py::object& self) {
            const Mesh& m = self.cast<const Mesh&>();
            return view_array(reinterpret_cast<const float*>(m.mesh.vertices.data()), m.mesh.vertices.size(), 3, self);
          },
          "(V, 3) float32 vertex positions.")
      .def_property_readonly(
          "triangles",
          [](const py::object& self) {
            const Mesh& m = self.cast<const Mesh&>();
            return view_array(reinterpret_cast<const std::uint32_t*>(m.mesh.triangles.data()), m.mesh.triangles.size(), 3,
                              self);
          },
          "(T, 3) uint32 vertex indices, counter-clockwise seen from outside.")
      .def_property_readonly(
          "quads",
          [](const py::object& self) {
            const Mesh& m = self.cast<const Mesh&>();
            return view_array(reinterpret_cast<const std::uint32_t*>(m.mesh.quads.data()), m.mesh.quads.size(), 4, self);
          },
          "(Q, 4) uint32 quads (empty unless a quads step made them).")
      .def_property_readonly(
          "normals",
          [](const py::object& self) {
            const Mesh& m = self.cast<const Mesh&>();
            return view_array(reinterpret_cast<const float*>(m.mesh.normals.data()), m.mesh.normals.size(), 3, self);
          },
          "(V, 3) float32 unit vertex normals, or (0, 3) if no step computed them.")
      .def_property_readonly(
          "attributes", [](const py::object& self) { return attribute_views(self.cast<const Mesh&>().mesh.attributes, self); },
          "dict of per-vertex arrays (e.g. velocity from transfer_attributes).")
      .def_property_readonly(
          "densities",
          [](const py::object& self) {
            const Mesh& m = self.cast<const Mesh&>();
            return view_array(m.densities.data(), m.densities.size(), 1, self, true);
          },
          "per-particle densities of the reconstruction (empty for a mesh read from a file).")
      .def_property_readonly(
          "stats", [](const Mesh& m) { return stats_dict(m.stats); },
          "the reconstruction's metrics, as `surfrec frame --json` prints them (stages, counts, memory).")
      .def_property_readonly(
          "config_hash", [](const Mesh& m) { return m.config_hash; }, "hash of the configuration that made the mesh.")
      .def(
          "write",
          [](const Mesh& m, const py::handle& path, const py::object& binary) {
            const std::filesystem::path file = path_from(path);
            const bool as_binary = binary.is_none() ? m.binary : binary.cast<bool>();
            py::gil_scoped_release release;
            io::write_mesh(m.mesh, file, {as_binary});
          },
          py::arg("path"), py::arg("binary") = py::none(), R"doc(
Writes the mesh, its format chosen by the extension (.vtk, .ply, .vtp, .obj), atomically.
``binary`` defaults to the configuration's ``output.binary``.
)doc")
      .def(
          "edge_table",
          [](const Mesh& m) {
            EdgeTable table;
            {
              py::gil_scoped_release release;
              table = edge_table(m.mesh);
            }
            py::array_t<std::uint32_t> edges({static_cast<py::ssize_t>(table.edges.size()), py::ssize_t{2}});
            py::array_t<std::uint32_t> loop_edges(static_cast<py::ssize_t>(table.loop_edges.size()));
            std::copy_n(&table.edges.data()->front(), 2 * table.edges.size(), edges.mutable_data());
            std::copy_n(table.loop_edges.data(), table.loop_edges.size(), loop_edges.mutable_data());
            return py::make_tuple(edges, loop_edges);
          },
          R"doc(
The unique edges and the edge of every corner, for polygon-mesh structures such as Blender's:
``(edges, loop_edges)``, ``edges`` (E, 2) uint32 (lower, higher vertex), ``loop_edges`` (3T + 4Q,)
uint32, the edge from each corner of the triangles (then of the quads) to the next corner.
)doc")
      .def("__repr__", [](const Mesh& m) {
        return "<surfrec.Mesh " + std::to_string(m.mesh.vertex_count()) + " vertices, " +
               std::to_string(m.mesh.triangle_count()) + " triangles>";
      });

  m.def(
      "read_mesh",
      [](const py::handle& path) {
        const std::filesystem::path file = path_from(path);
        auto mesh = std::make_shared<Mesh>();
        py::gil_scoped_release release;
        mesh->mesh = io::read_mesh(file);
        return mesh;
      },
      py::arg("path"), "Reads a triangle mesh (.vtk, .ply, .vtp, .obj).");
}

}  // namespace

void bind_data(py::module_& m) {
  bind_particles(m);
  bind_mesh(m);
}

}  // namespace surfrec::python
