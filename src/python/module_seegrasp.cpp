// seegrasp._seegrasp: what a robot program needs (the model, the controller, the ONNX export).
// It links seegrasp::control, nn, vision and onnx_export only: no simulator, no HDF5.
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "errors.hpp"

PYBIND11_MODULE(_seegrasp, m) {
  namespace python = seegrasp::python;
  m.doc() = "seegrasp's model and controller (import seegrasp; docs/python.md)";
  python::register_error_translation(m);
  m.attr("__version__") = SEEGRASP_VERSION;
  python::bind_nn(m);
#if defined(SEEGRASP_HAVE_CONTROL_BINDINGS)
  python::bind_control_configs(m);
  python::bind_control(m);
#endif
#if defined(SEEGRASP_HAVE_VISION_BINDINGS)
  python::bind_vision(m);
#endif
  pybind11::list names;
  for (const auto& item : m.attr("__dict__").cast<pybind11::dict>()) {
    const std::string name = pybind11::str(item.first);
    if (!name.empty() && name[0] != '_') names.append(name);
  }
  m.attr("__all__") = names;
}
