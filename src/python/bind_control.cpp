// The control API a robot program calls (include/seegrasp/control): Observation, Command,
// Controller, CommandFilter, AsyncController. Names, units and frames are the C++ ones
// (docs/integration.md); what the C++ headers promise about allocation and exceptions holds for
// the C++ call inside each method (the Python wrapper allocates its result objects).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <chrono>
#include <cstring>
#include <memory>
#include <optional>
#include <sstream>
#include <string>

#include "bindings.hpp"
#include "errors.hpp"
#include "numpy_image.hpp"
#include "py_model.hpp"
#include "seegrasp/control/async_controller.hpp"
#include "seegrasp/control/command.hpp"
#include "seegrasp/control/command_filter.hpp"
#include "seegrasp/control/controller.hpp"
#include "seegrasp/control/observation.hpp"

namespace py = pybind11;

namespace seegrasp::python {
namespace {

using control::Command;
using control::Observation;

// A Controller, or nothing once an AsyncController took it.
struct PyController {
  std::optional<control::Controller> controller;

  control::Controller& get() {
    if (!controller) throw py::value_error("this Controller was handed to an AsyncController");
    return *controller;
  }
};

struct PyAsyncController {
  std::unique_ptr<control::AsyncController> async;
};

// A numpy array as a matrix of pixels: the copy a cv::Mat needs for the image types (one copy,
// through OpenCV's clone, whatever the strides).
py::array_t<std::uint8_t> numpy_from_mat(const cv::Mat& mat) {
  const cv::Mat packed = mat.isContinuous() ? mat : mat.clone();
  std::vector<py::ssize_t> shape = {packed.rows, packed.cols};
  if (packed.channels() > 1) shape.push_back(packed.channels());
  py::array_t<std::uint8_t> out(shape);
  std::memcpy(out.mutable_data(), packed.data, packed.total() * packed.elemSize());
  return out;
}

// An observation, or a numpy array taken as an iconic image (copied, as from_iconic does).
Observation observation_from(const py::handle& value) {
  if (py::isinstance<Observation>(value)) return value.cast<Observation>();
  if (py::isinstance<py::array>(value)) {
    std::vector<std::uint8_t> storage;
    return Observation::from_iconic(
        mat_from_numpy(py::reinterpret_borrow<py::array>(value), "iconic image", storage));
  }
  throw py::type_error("expected a seegrasp.Observation or a numpy uint8 iconic image");
}

std::string kind_name(Observation::Kind kind) {
  switch (kind) {
    case Observation::Kind::None:
      return "none";
    case Observation::Kind::Circle:
      return "circle";
    case Observation::Kind::Iconic:
      return "iconic";
    case Observation::Kind::Invalid:
      return "invalid";
  }
  return "?";
}

vision::MaskEncoding parse_encoding(const std::string& name) {
  if (name == "binary") return vision::MaskEncoding::Binary;
  if (name == "coverage") return vision::MaskEncoding::Coverage;
  throw_config_error("encoding = \"" + name + "\": expected \"binary\" or \"coverage\"");
}

std::string command_repr(const Command& c) {
  std::ostringstream out;
  out << "seegrasp.Command(camera_linear_velocity=[" << c.camera_linear_velocity.x() << ", "
      << c.camera_linear_velocity.y() << ", " << c.camera_linear_velocity.z()
      << "] m/s camera frame, camera_yaw_rate=" << c.camera_yaw_rate
      << " rad/s, gripper_width=" << c.gripper_width
      << " m, status=" << control::to_string(c.status) << ", reason=\"" << c.reason
      << "\", sequence=" << c.sequence << ")";
  return out.str();
}

void bind_observation(py::module_& m) {
  py::class_<Observation> o(
      m, "Observation",
      "What the detector saw this frame, reduced to a circle when it is made (so the mask may "
      "be reused at once) or an iconic image (copied). Data that cannot be used gives an "
      "Observation of kind \"invalid\": tick() then reports Fault with the reason.");
  o.def_static(
      "from_mask",
      [](const py::array& mask, const std::string& encoding) {
        std::vector<std::uint8_t> storage;
        const cv::Mat m = mat_from_numpy(mask, "mask", storage);
        return Observation::from_mask(m, parse_encoding(encoding));
      },
      py::arg("mask"), py::arg("encoding") = "binary",
      "A segmentation mask (H, W) uint8 at the camera image's size: binary (any non-zero pixel "
      "is the object) or coverage (0..255).");
  o.def_static(
      "from_box",
      [](std::array<double, 4> box, std::array<int, 2> image_size) {
        return Observation::from_box({box[0], box[1], box[2], box[3]},
                                     {image_size[0], image_size[1]});
      },
      py::arg("box"), py::arg("image_size"),
      "A detector's box (x, y, width, height) in px in an image of (width, height) px.");
  o.def_static(
      "from_circle",
      [](std::array<double, 2> centre, double radius, std::array<int, 2> image_size) {
        return Observation::from_circle({centre[0], centre[1]}, radius,
                                        {image_size[0], image_size[1]});
      },
      py::arg("centre"), py::arg("radius"), py::arg("image_size"),
      "A circle, centre (x, y) and radius in px, in an image of (width, height) px.");
  o.def_static(
      "from_iconic",
      [](const py::array& image) {
        std::vector<std::uint8_t> storage;
        return Observation::from_iconic(mat_from_numpy(image, "iconic image", storage));
      },
      py::arg("image"),
      "An image that is already iconic (the model's input size, (S, S) or (S, S, 3) with equal "
      "channels); copied.");
  o.def_static("none", &Observation::none, "No detection this frame.");
  o.def_property_readonly("kind", [](const Observation& ob) { return kind_name(ob.kind()); });
  o.def_property_readonly("has_detection", &Observation::has_detection);
  o.def_property_readonly("reason", [](const Observation& ob) { return std::string(ob.reason()); });
  o.def_property_readonly(
      "circle",
      [](const Observation& ob) -> py::object {
        if (ob.kind() != Observation::Kind::Circle) return py::none();
        const vision::Circle& c = ob.circle();
        return py::make_tuple(py::make_tuple(c.centre.x, c.centre.y), c.radius);
      },
      "((x, y), radius) in px for a circle; None otherwise.");
  o.def_property_readonly("source_size", [](const Observation& ob) {
    return py::make_tuple(ob.source_size().width, ob.source_size().height);
  });
  o.def("__repr__", [](const Observation& ob) {
    return "seegrasp.Observation(" + kind_name(ob.kind()) + ", \"" + ob.reason() + "\")";
  });
}

void bind_commands(py::module_& m) {
  py::enum_<control::Status>(m, "Status", "Why a command is what it is (command.hpp).")
      .value("Approaching", control::Status::Approaching)
      .value("Converged", control::Status::Converged)
      .value("NoTarget", control::Status::NoTarget)
      .value("Fault", control::Status::Fault);
  py::class_<Command> c(m, "Command", "What the controller returns every tick.");
  c.def_property_readonly(
      "camera_linear_velocity", [](const Command& cmd) { return cmd.camera_linear_velocity; },
      "m/s, camera frame (x right, y down, z the optical axis), shape (3,)");
  c.def_readonly("camera_yaw_rate", &Command::camera_yaw_rate,
                 "rad/s about the optical axis (right-handed); 0 from a model without a yaw "
                 "output");
  c.def_readonly("gripper_width", &Command::gripper_width, "m, in [0, max_width]");
  c.def_readonly("status", &Command::status);
  c.def_property_readonly("reason", [](const Command& cmd) { return std::string(cmd.reason); });
  c.def_readonly("sequence", &Command::sequence, "the tick that made it (1, 2, ...); 0 = none");
  c.def("__repr__", &command_repr);

  py::class_<control::FilteredCommand> f(m, "FilteredCommand",
                                         "The 1 kHz stage's output (CommandFilter.update).");
  f.def_property_readonly(
      "base_linear_velocity",
      [](const control::FilteredCommand& fc) { return fc.base_linear_velocity; },
      "m/s, robot base frame, shape (3,)");
  f.def_property_readonly(
      "base_angular_velocity",
      [](const control::FilteredCommand& fc) { return fc.base_angular_velocity; },
      "rad/s, robot base frame, shape (3,): the yaw rate about the optical axis, limited");
  f.def_readonly("gripper_width", &control::FilteredCommand::gripper_width, "m");
  f.def_readonly("status", &control::FilteredCommand::status);
  f.def_property_readonly(
      "reason", [](const control::FilteredCommand& fc) { return std::string(fc.reason); });
  f.def_readonly("limited", &control::FilteredCommand::limited);
  f.def_readonly("at_rest", &control::FilteredCommand::at_rest);
}

void bind_controller(py::module_& m) {
  py::class_<PyController> c(
      m, "Controller",
      "The controller a robot program calls every camera frame (~25 Hz): observation -> a "
      "velocity (m/s, camera frame) and a gripper width within the configured limits.");
  c.def_static(
      "load",
      [](const std::filesystem::path& path, std::optional<control::ControllerConfig> config) {
        py::gil_scoped_release release;
        return PyController{
            control::Controller::load(path, config.value_or(control::ControllerConfig{}))};
      },
      py::arg("path"), py::arg("config") = py::none());
  c.def_static(
      "from_model",
      [](const PyModel& model, std::optional<control::ControllerConfig> config,
         const std::string& name) {
        const std::shared_ptr<const nn::Model> shared = model.shared();
        py::gil_scoped_release release;
        return PyController{control::Controller::from_model(
            shared, config.value_or(control::ControllerConfig{}), name)};
      },
      py::arg("model"), py::arg("config") = py::none(), py::arg("name") = "model",
      "A controller on a model in memory, shared (not copied); later edits of the Model do not "
      "reach it.");
  c.def(
      "tick",
      [](PyController& self, const py::handle& observation, double dt) {
        const Observation o = observation_from(observation);
        control::Controller& controller = self.get();
        py::gil_scoped_release release;
        return controller.tick(o, dt);
      },
      py::arg("observation"), py::arg("dt"),
      "One control tick (dt: s since the previous one). Never raises on data: bad data is a "
      "Fault command.");
  c.def("reset", [](PyController& self) { self.get().reset(); });
  c.def(
      "set_target",
      [](PyController& self, const py::handle& observation) {
        self.get().set_target(observation_from(observation));
      },
      py::arg("observation"));
  c.def_property_readonly("config", [](PyController& self) { return self.get().config(); });
  c.def_property_readonly("setup",
                          [](PyController& self) { return setup_dict(self.get().setup()); });
  c.def_property_readonly("setup_recorded",
                          [](PyController& self) { return self.get().setup_recorded(); });
  c.def_property_readonly(
      "iconic_shape",
      [](PyController& self) {
        const vision::IconicConfig i = self.get().iconic_config();
        return i.channels == 1 ? py::make_tuple(i.size, i.size)
                               : py::make_tuple(i.size, i.size, i.channels);
      },
      "The shape of the iconic image the policy takes, for Observation.from_iconic.");
  c.def_property_readonly(
      "last_input", [](PyController& self) { return numpy_from_mat(self.get().last_input()); });
  c.def_property_readonly(
      "target_image", [](PyController& self) { return numpy_from_mat(self.get().target_image()); });
  c.def_property_readonly("converged", [](PyController& self) { return self.get().converged(); });
}

void bind_filter(py::module_& m) {
  py::class_<control::CommandFilter> f(
      m, "CommandFilter",
      "The 1 kHz stage: interpolates the latest 25 Hz command, rotates it into the base frame and "
      "limits speed, acceleration and jerk. Build it from Controller.config.");
  f.def(py::init<const control::ControllerConfig&>(), py::arg("config"));
  f.def("update", &control::CommandFilter::update, py::arg("latest"), py::arg("base_R_camera"),
        py::arg("dt"),
        "One step: base_R_camera is the (3, 3) rotation of the camera frame in the base frame, dt "
        "in s. Never raises.");
  f.def("reset", &control::CommandFilter::reset);
  f.def_property_readonly("last", &control::CommandFilter::last);
  f.def_property_readonly("config", &control::CommandFilter::config);
}

void bind_async(py::module_& m) {
  py::class_<PyAsyncController> a(
      m, "AsyncController",
      "Runs a Controller on its own thread as frames arrive; latest() never waits for the "
      "network. Takes the Controller over (it cannot be used directly afterwards).");
  a.def(py::init([](PyController& controller) {
          control::Controller taken = std::move(controller.get());
          controller.controller.reset();
          return PyAsyncController{std::make_unique<control::AsyncController>(std::move(taken))};
        }),
        py::arg("controller"));
  a.def(
      "submit",
      [](PyAsyncController& self, const py::handle& observation, double capture_time_s) {
        self.async->submit(observation_from(observation), capture_time_s);
      },
      py::arg("observation"), py::arg("capture_time_s"),
      "The newest observation and its frame's capture time (s, a monotonic clock).");
  a.def(
      "latest", [](PyAsyncController& self) { return self.async->latest(); },
      "The newest command (sequence 0 before the first tick).");
  a.def("reset", [](PyAsyncController& self) { self.async->reset(); });
  a.def("stop", [](PyAsyncController& self) {
    py::gil_scoped_release release;
    self.async->stop();
  });
  a.def_property_readonly("config",
                          [](const PyAsyncController& self) { return self.async->config(); });
  a.def_property_readonly("ticks", [](const PyAsyncController& s) { return s.async->ticks(); });
  a.def_property_readonly("frame_ticks",
                          [](const PyAsyncController& s) { return s.async->frame_ticks(); });
  a.def_property_readonly("stale_ticks",
                          [](const PyAsyncController& s) { return s.async->stale_ticks(); });
  a.def_property_readonly("dropped", [](const PyAsyncController& s) { return s.async->dropped(); });
  a.def_property_readonly("last_tick_s",
                          [](const PyAsyncController& s) { return s.async->last_tick_s(); });
  a.def_property_readonly("max_tick_s",
                          [](const PyAsyncController& s) { return s.async->max_tick_s(); });
  a.def("__enter__", [](py::object self) { return self; });
  a.def("__exit__", [](PyAsyncController& self, py::args) {
    py::gil_scoped_release release;
    self.async->stop();
    return false;
  });
}

// The C++ side of the tick-overhead benchmark (bench/python_benchmark.py): `count` ticks of what
// a Python loop does per frame (a circle observation, the tick, the velocity read), timed here.
double tick_loop(PyController& self, std::array<double, 2> centre, double radius,
                 std::array<int, 2> image_size, double dt, int count) {
  control::Controller& controller = self.get();
  py::gil_scoped_release release;
  double sink = 0.0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < count; ++i) {
    const Observation o =
        Observation::from_circle({centre[0], centre[1]}, radius, {image_size[0], image_size[1]});
    sink += controller.tick(o, dt).camera_linear_velocity.x();
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  volatile double keep = sink;  // the velocities are read, as the Python loop reads them
  (void)keep;
  return seconds;
}

}  // namespace

void bind_control(py::module_& m) {
  m.def(
      "_tick_loop", &tick_loop, py::arg("controller"), py::arg("centre"), py::arg("radius"),
      py::arg("image_size"), py::arg("dt"), py::arg("count"),
      "For bench/python_benchmark.py: seconds for `count` C++ ticks on from_circle observations.");
  bind_observation(m);
  bind_commands(m);
  bind_controller(m);
  bind_filter(m);
  bind_async(m);
}

}  // namespace seegrasp::python
