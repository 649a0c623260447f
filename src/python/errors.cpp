#include "errors.hpp"

#include <stdexcept>

#include "seegrasp/core/error.hpp"

namespace py = pybind11;

namespace seegrasp::python {
namespace {

void set_python_error(const char* class_name, const char* message) {
  // Looked up at each error (rare), not cached: a cached object would outlive the interpreter.
  const py::object cls = py::module_::import("seegrasp._errors").attr(class_name);
  PyErr_SetString(cls.ptr(), message);
}

}  // namespace

void register_error_translation(py::module_& module) {
  (void)module;
  py::register_local_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const FileError& e) {
      set_python_error("FileError", e.what());
    } catch (const FormatError& e) {
      set_python_error("FormatError", e.what());
    } catch (const ConfigError& e) {
      set_python_error("ConfigError", e.what());
    } catch (const Error& e) {
      set_python_error("Error", e.what());
    }
  });
}

void throw_config_error(const std::string& message) { throw ConfigError(message); }

}  // namespace seegrasp::python
