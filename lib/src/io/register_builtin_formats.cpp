// The one place where the core's built-in file formats are registered.
#include "formats.hpp"
#include "vtk_legacy_format.hpp"
#include "vtk_xml_format.hpp"
#include "surfrec/core/registry.hpp"

namespace surfrec {

std::string join_names(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

namespace io {

ParticleFormatRegistry& particle_formats() {
  static ParticleFormatRegistry registry = [] {
    ParticleFormatRegistry r;
    r.add(detail::make_bgeo_particle_format());
    r.add(detail::make_ply_particle_format());
    r.add(detail::make_xyz_particle_format());
    r.add(detail::make_vtk_legacy_particle_format());
    r.add(detail::make_vtk_xml_particle_format());
    return r;
  }();
  return registry;
}

MeshFormatRegistry& mesh_formats() {
  static MeshFormatRegistry registry = [] {
    MeshFormatRegistry r;
    r.add(detail::make_vtk_legacy_mesh_format());
    r.add(detail::make_ply_mesh_format());
    r.add(detail::make_vtp_mesh_writer());
    r.add(detail::make_vtp_mesh_reader());
    r.add(detail::make_obj_mesh_format());
    return r;
  }();
  return registry;
}

}  // namespace io
}  // namespace surfrec
