// seegrasp._pipeline: the CLI's commands in this process (links every module).
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "errors.hpp"

PYBIND11_MODULE(_pipeline, m) {
  m.doc() = "seegrasp's CLI commands in this process (use seegrasp.generate/train/evaluate)";
  seegrasp::python::register_error_translation(m);
  seegrasp::python::bind_pipeline(m);
}
