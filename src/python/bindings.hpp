#pragma once
// The parts of the extension modules, one function per file (bind_<part>.cpp).
#include <pybind11/pybind11.h>

namespace seegrasp::python {

void bind_nn(pybind11::module_& m);       // seegrasp.Model (bind_nn.cpp)
void bind_control(pybind11::module_& m);  // Controller, CommandFilter, ... (bind_control.cpp)
void bind_control_configs(pybind11::module_& m);  // ControllerConfig (bind_control_configs.cpp)
void bind_vision(pybind11::module_& m);           // Detector (bind_vision.cpp)
void bind_dataset(pybind11::module_& m);          // seegrasp._dataset (bind_dataset.cpp)
void bind_pipeline(pybind11::module_& m);         // seegrasp._pipeline (bind_pipeline.cpp)

}  // namespace seegrasp::python
