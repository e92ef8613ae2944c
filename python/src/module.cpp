// The `surfrec` Python module (surfrec._surfrec): exceptions, registration, the bound parts.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "surfrec/components.hpp"
#include "surfrec/core/error.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_surfrec, m) {
  m.doc() = "surfrec: surface reconstruction of SPH particle fluids (numpy in, numpy out)";
  surfrec::register_optional_components();

  // The library's exceptions, with its messages (the file and byte offset, or the JSON pointer).
  static py::exception<surfrec::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<surfrec::IoError> io_error(m, "IoError", error.ptr());
  static py::exception<surfrec::ConfigError> config_error(m, "ConfigError", error.ptr());
  static py::exception<surfrec::InvalidInput> invalid_input(m, "InvalidInput", error.ptr());
  static py::exception<surfrec::Cancelled> cancelled(m, "Cancelled", error.ptr());
  for (py::handle type : {error.ptr(), io_error.ptr(), config_error.ptr(), invalid_input.ptr(), cancelled.ptr()})
    type.attr("__module__") = "surfrec";
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const surfrec::IoError& e) {
      io_error(e.what());
    } catch (const surfrec::ConfigError& e) {
      config_error(e.what());
    } catch (const surfrec::InvalidInput& e) {
      invalid_input(e.what());
    } catch (const surfrec::Cancelled& e) {
      cancelled(e.what());
    } catch (const surfrec::Error& e) {
      error(e.what());
    }
  });

  surfrec::python::bind_data(m);
  surfrec::python::bind_config(m);
  surfrec::python::bind_reconstruct(m);
  m.attr("__version__") = "0.1.0";
}
