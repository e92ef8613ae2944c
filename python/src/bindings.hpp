#pragma once
/// \file
/// \brief The parts of the `surfrec` Python module, each adding its classes and functions.

#include <pybind11/pybind11.h>

namespace surfrec::python {

/// \brief Particles, Mesh, read_particles(), read_mesh().
void bind_data(pybind11::module_& m);
/// \brief Config and components().
void bind_config(pybind11::module_& m);
/// \brief reconstruct(), Reconstructor and batch().
void bind_reconstruct(pybind11::module_& m);

}  // namespace surfrec::python
