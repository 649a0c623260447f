// seegrasp._dataset: the dataset reader (links seegrasp::dataset, HDF5).
#include <pybind11/pybind11.h>

#include "bindings.hpp"
#include "errors.hpp"

PYBIND11_MODULE(_dataset, m) {
  m.doc() = "seegrasp's dataset reader (use seegrasp.dataset)";
  seegrasp::python::register_error_translation(m);
  seegrasp::python::bind_dataset(m);
}
