#pragma once
// seegrasp's C++ exceptions as the package's Python classes (seegrasp/_errors.py):
//   seegrasp::FileError    -> seegrasp.FileError    (an OSError)
//   seegrasp::FormatError  -> seegrasp.FormatError  (a ValueError)
//   seegrasp::ConfigError  -> seegrasp.ConfigError  (a ValueError)
//   other seegrasp::Error  -> seegrasp.Error        (a RuntimeError; the base of the three)
// The message is the C++ one, unchanged. Each extension module registers the translation for
// itself (a module-local translator), so the modules may be loaded in any order.
#include <pybind11/pybind11.h>

#include <string>

namespace seegrasp::python {

void register_error_translation(pybind11::module_& module);

// Raises seegrasp.ConfigError with `message` (arguments the binding checks itself).
[[noreturn]] void throw_config_error(const std::string& message);

}  // namespace seegrasp::python
