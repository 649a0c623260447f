// seegrasp.Model: a model file in memory, the network on numpy images, the ONNX export.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>

#include "bindings.hpp"
#include "config_class.hpp"
#include "errors.hpp"
#include "numpy_image.hpp"
#include "py_model.hpp"
#include "seegrasp/nn/architecture.hpp"
#include "seegrasp/nn/inference_session.hpp"
#include "seegrasp/nn/model.hpp"
#if defined(SEEGRASP_HAVE_ONNX_EXPORT)
#include "seegrasp/onnx_export/onnx_export.hpp"
#endif

namespace py = pybind11;

namespace seegrasp::python {
namespace {

py::dict architecture_dict(const nn::Architecture& a) {
  py::dict d;
  d["input_size"] = a.input_size;
  d["pixel_format"] = std::string(nn::pixel_format_name(a.pixel_format));
  d["width_multiplier"] = a.width_multiplier;
  d["head_hidden"] = a.head_hidden;
  d["dropout"] = a.dropout;
  d["branch_channels"] = a.branch_channels();
  d["parameters"] = a.parameter_count();
  return d;
}

// Unknown keys are refused, so that a misspelt field is not silently ignored.
nn::ModelSetup setup_from_dict(const py::dict& d) {
  nn::ModelSetup s;
  for (const auto& [key_object, value] : d) {
    const std::string key = py::cast<std::string>(key_object);
    if (key == "gripper_max_width") {
      s.gripper_max_width = py::cast<double>(value);
    } else if (key == "width_label") {
      s.width_label = nn::parse_width_label(py::cast<std::string>(value), "setup.width_label");
    } else if (key == "object_width") {
      s.object_width = nn::parse_object_width(py::cast<std::string>(value), "setup.object_width");
    } else if (key == "camera_fov_deg_min") {
      s.camera_fov_deg_min = py::cast<double>(value);
    } else if (key == "camera_fov_deg_max") {
      s.camera_fov_deg_max = py::cast<double>(value);
    } else if (key == "target_radius_fraction") {
      s.target_radius_fraction = py::cast<double>(value);
    } else if (key == "target_reference_fov_deg") {
      s.target_reference_fov_deg = py::cast<double>(value);
    } else if (key == "bracket_reach") {
      s.bracket_reach = py::cast<double>(value);
    } else if (key == "size_classes") {
      s.size_classes = py::cast<int>(value);
    } else if (key == "size_min") {
      s.size_min = py::cast<double>(value);
    } else if (key == "size_max") {
      s.size_max = py::cast<double>(value);
    } else {
      throw_config_error("setup: unknown field \"" + key +
                         "\" (fields: gripper_max_width, "
                         "width_label, object_width, camera_fov_deg_min, camera_fov_deg_max, "
                         "target_radius_fraction, target_reference_fov_deg, bracket_reach, "
                         "size_classes, size_min, size_max)");
    }
  }
  s.validate();
  return s;
}

nn::LabelNormalization labels_from_dict(const py::dict& d) {
  nn::LabelNormalization n;
  for (const auto& [key_object, value] : d) {
    const std::string key = py::cast<std::string>(key_object);
    if (key == "action_min") {
      n.action_min = py::cast<std::array<double, 4>>(value);
    } else if (key == "action_max") {
      n.action_max = py::cast<std::array<double, 4>>(value);
    } else {
      throw_config_error("label_normalization: unknown field \"" + key +
                         "\" (fields: action_min, action_max)");
    }
  }
  n.validate();
  return n;
}

// {"mean": [...], "std": [...]}, one value per input channel.
nn::InputNormalization input_normalization_from_dict(const py::dict& d, int channels) {
  nn::InputNormalization n;
  for (const auto& [key_object, value] : d) {
    const std::string key = py::cast<std::string>(key_object);
    if (key != "mean" && key != "std") {
      throw_config_error("input_normalization: unknown field \"" + key + "\" (fields: mean, std)");
    }
    const auto values = py::cast<std::vector<float>>(value);
    if (static_cast<int>(values.size()) != channels) {
      throw_config_error("input_normalization." + key + " has " + std::to_string(values.size()) +
                         " values: expected " + std::to_string(channels) + ", one per channel");
    }
    std::copy(values.begin(), values.end(), (key == "mean" ? n.mean : n.std).begin());
  }
  n.validate();
  return n;
}

nn::Architecture architecture_from(const std::string& preset, std::optional<int> input_size,
                                   std::optional<std::string> pixel_format,
                                   std::optional<double> width_multiplier,
                                   std::optional<std::vector<int>> head_hidden,
                                   std::optional<double> dropout) {
  nn::Architecture a = nn::Architecture::preset(preset);
  if (input_size) a.input_size = *input_size;
  if (pixel_format) a.pixel_format = nn::parse_pixel_format(*pixel_format, "pixel_format");
  if (width_multiplier) a.width_multiplier = *width_multiplier;
  if (head_hidden) a.head_hidden = *head_hidden;
  if (dropout) a.dropout = *dropout;
  a.validate();
  return a;
}

// The tensors as read-only arrays over the model's own memory; each keeps the model alive.
py::dict weight_views(const std::shared_ptr<const nn::Model>& model) {
  py::dict out;
  const auto owner = new std::shared_ptr<const nn::Model>(model);
  const py::capsule keep(owner,
                         [](void* p) { delete static_cast<std::shared_ptr<const nn::Model>*>(p); });
  for (const nn::Tensor& t : model->weights.tensors()) {
    std::vector<py::ssize_t> shape(t.shape.begin(), t.shape.end());
    py::array_t<float> view(shape, t.data(), keep);
    py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    out[py::str(t.name)] = view;
  }
  return out;
}

std::string model_repr(const nn::Model& m) {
  const nn::Architecture& a = m.architecture;
  std::ostringstream out;
  out << "seegrasp.Model(" << a.input_size << "x" << a.input_size << " "
      << nn::pixel_format_name(a.pixel_format) << ", width x" << a.width_multiplier << ", head "
      << a.head_layers() << " layers, " << a.parameter_count() << " parameters"
      << (m.setup ? "" : ", no setup") << (m.label_normalization ? "" : ", no label ranges") << ")";
  return out.str();
}

#if defined(SEEGRASP_HAVE_ONNX_EXPORT)
// `options` (OnnxExportOptions() when None) with the keyword arguments' fields set, validated.
onnx_export::OnnxExportOptions onnx_options(const std::optional<py::object>& options,
                                            const py::kwargs& fields) {
  py::object o = options ? *options : py::cast(onnx_export::OnnxExportOptions{});
  if (fields.size() > 0) o = o.attr("replace")(**fields);
  const auto result = o.cast<onnx_export::OnnxExportOptions>();
  result.validate();
  return result;
}
#endif

}  // namespace

py::dict setup_dict(const nn::ModelSetup& s) {
  py::dict d;
  d["gripper_max_width"] = s.gripper_max_width;
  d["width_label"] = std::string(nn::width_label_name(s.width_label));
  d["object_width"] = std::string(nn::object_width_name(s.object_width));
  d["camera_fov_deg_min"] = s.camera_fov_deg_min;
  d["camera_fov_deg_max"] = s.camera_fov_deg_max;
  d["target_radius_fraction"] = s.target_radius_fraction;
  d["target_reference_fov_deg"] = s.target_reference_fov_deg;
  d["bracket_reach"] = s.bracket_reach;
  d["size_classes"] = s.size_classes;
  d["size_min"] = s.size_min;
  d["size_max"] = s.size_max;
  return d;
}

// ---- PyModel -----------------------------------------------------------------------------------

PyModel::PyModel(nn::Model model) : model_(std::make_shared<nn::Model>(std::move(model))) {}

std::shared_ptr<const nn::Model> PyModel::shared() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return model_;
}

void PyModel::edit(const std::function<void(nn::Model&)>& change) {
  std::lock_guard<std::mutex> lock(mutex_);
  session_.reset();
  // Copy on write: a controller made from this model keeps the one it was given.
  if (model_.use_count() > 1) model_ = std::make_shared<nn::Model>(*model_);
  change(*model_);
}

std::vector<float> PyModel::predict(const nn::ImageView& current, const nn::ImageView& target,
                                    int threads) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!session_ || session_threads_ != threads) {
    session_.reset();
    session_ =
        std::make_unique<nn::InferenceSession>(*model_, nn::InferenceOptions{.threads = threads});
    session_threads_ = threads;
  }
  session_->predict_pair(current, target);
  const std::span<const float> all = session_->last_outputs();
  return {all.begin(), all.end()};
}

// ---- the bindings ------------------------------------------------------------------------------

namespace {

using ModelClass = py::class_<PyModel, std::shared_ptr<PyModel>>;

// Model.load, random, save.
void bind_model_files(ModelClass& model) {
  model.def_static(
      "load",
      [](const std::filesystem::path& path, int input_size) {
        py::gil_scoped_release release;
        return std::make_shared<PyModel>(nn::load_model(path, {.input_size = input_size}));
      },
      py::arg("path"), py::kw_only(), py::arg("input_size") = 0);
  model.def_static(
      "random",
      [](const std::string& preset, std::uint64_t seed, std::optional<int> input_size,
         std::optional<std::string> pixel_format, std::optional<double> width_multiplier,
         std::optional<std::vector<int>> head_hidden, std::optional<double> dropout) {
        const nn::Architecture a = architecture_from(preset, input_size, pixel_format,
                                                     width_multiplier, head_hidden, dropout);
        py::gil_scoped_release release;
        return std::make_shared<PyModel>(nn::Model::random(a, seed));
      },
      py::arg("preset") = "quick", py::kw_only(), py::arg("seed") = 0,
      py::arg("input_size") = py::none(), py::arg("pixel_format") = py::none(),
      py::arg("width_multiplier") = py::none(), py::arg("head_hidden") = py::none(),
      py::arg("dropout") = py::none());
  model.def(
      "save",
      [](const PyModel& self, const std::filesystem::path& path) {
        const auto shared = self.shared();
        py::gil_scoped_release release;
        nn::save_model(*shared, path);
      },
      py::arg("path"));
}

// The architecture, normalisations, setup, metadata and weights.
void bind_model_fields(ModelClass& model) {
  model.def_property_readonly("architecture", [](const PyModel& self) {
    return architecture_dict(self.get().architecture);
  });
  model.def_property(
      "input_normalization",
      [](const PyModel& self) {
        const nn::Model& mo = self.get();
        const auto c = static_cast<std::size_t>(mo.architecture.input_channels());
        py::dict d;
        d["mean"] = std::vector<float>(mo.input_normalization.mean.begin(),
                                       mo.input_normalization.mean.begin() + c);
        d["std"] = std::vector<float>(mo.input_normalization.std.begin(),
                                      mo.input_normalization.std.begin() + c);
        return d;
      },
      [](PyModel& self, const py::dict& d) {
        const nn::InputNormalization n =
            input_normalization_from_dict(d, self.get().architecture.input_channels());
        self.edit([&](nn::Model& mo) { mo.input_normalization = n; });
      });
  model.def_property(
      "label_normalization",
      [](const PyModel& self) -> py::object {
        const auto& n = self.get().label_normalization;
        if (!n) return py::none();
        py::dict d;
        d["action_min"] = n->action_min;
        d["action_max"] = n->action_max;
        return d;
      },
      [](PyModel& self, std::optional<py::dict> d) {
        std::optional<nn::LabelNormalization> n;
        if (d) n = labels_from_dict(*d);
        self.edit([&](nn::Model& mo) { mo.label_normalization = n; });
      });
  model.def_property(
      "setup",
      [](const PyModel& self) -> py::object {
        const auto& s = self.get().setup;
        return s ? py::object(setup_dict(*s)) : py::object(py::none());
      },
      [](PyModel& self, std::optional<py::dict> d) {
        std::optional<nn::ModelSetup> s;
        if (d) s = setup_from_dict(*d);
        self.edit([&](nn::Model& mo) { mo.setup = s; });
      });
  model.def_property_readonly("metadata",
                              [](const PyModel& self) { return nn::model_metadata(self.get()); });
  model.def("weights", [](const PyModel& self) { return weight_views(self.shared()); });
}

// The network on images, and the ONNX export.
void bind_model_compute(ModelClass& model) {
  model.def(
      "predict",
      [](PyModel& self, const py::array& current, const py::array& target,
         const std::string& channels, int threads) {
        const ChannelOrder order = parse_channel_order(channels, "channels");
        const NumpyImage c = image_from_numpy(current, "current image", order);
        const NumpyImage t = image_from_numpy(target, "target image", order);
        std::vector<float> raw;
        {
          py::gil_scoped_release release;
          raw = self.predict(c.view, t.view, threads);
        }
        py::array_t<float> out(static_cast<py::ssize_t>(raw.size()));
        std::copy(raw.begin(), raw.end(), out.mutable_data());
        return out;
      },
      py::arg("current"), py::arg("target"), py::kw_only(), py::arg("channels") = "rgb",
      py::arg("threads") = 0);
  model.def(
      "to_physical",
      [](const PyModel& self, const py::array_t<float, py::array::forcecast>& raw) {
        const auto& n = self.get().label_normalization;
        if (!n) throw_config_error("the model records no label normalisation (action_min/max)");
        const py::ssize_t outputs = self.get().architecture.outputs();
        if (raw.ndim() != 1 || raw.shape(0) != outputs) {
          throw_config_error("raw output has " + std::to_string(raw.size()) +
                             " values: expected the network's " + std::to_string(outputs));
        }
        const std::array<float, 4> r = {raw.at(0), raw.at(1), raw.at(2), raw.at(3)};
        const std::array<double, 4> p = n->to_physical(r);
        py::array_t<double> out(outputs);
        std::copy(p.begin(), p.end(), out.mutable_data());
        if (outputs > 4) out.mutable_at(4) = n->yaw_to_physical(raw.at(4));
        return out;
      },
      py::arg("raw"));
#if defined(SEEGRASP_HAVE_ONNX_EXPORT)
  model.def(
      "export_onnx",
      [](const PyModel& self, const std::filesystem::path& path, std::optional<py::object> options,
         const py::kwargs& fields) {
        const auto o = onnx_options(options, fields);
        const auto shared = self.shared();
        py::gil_scoped_release release;
        onnx_export::export_onnx(*shared, path, o);
      },
      py::arg("path"), py::arg("options") = py::none());
  model.def(
      "onnx_bytes",
      [](const PyModel& self, std::optional<py::object> options, const py::kwargs& fields) {
        const auto o = onnx_options(options, fields);
        const auto shared = self.shared();
        std::string bytes;
        {
          py::gil_scoped_release release;
          bytes = onnx_export::onnx_model_bytes(*shared, o);
        }
        return py::bytes(bytes);
      },
      py::arg("options") = py::none());
#endif
}

}  // namespace

void bind_nn(py::module_& m) {
#if defined(SEEGRASP_HAVE_ONNX_EXPORT)
  using onnx_export::OnnxExportOptions;
  ConfigClass<OnnxExportOptions>(m, "OnnxExportOptions",
                                 "How Model.export_onnx writes the graph (onnx_export.hpp).")
      .field("opset", &OnnxExportOptions::opset, "ONNX operator set, in [13, 17]")
      .field("batch", &OnnxExportOptions::batch,
             "the inputs' batch size: 0 = symbolic (any at run time), or in [1, 65536]")
      .finish();
#endif
  ModelClass model(
      m, "Model",
      "A seegrasp model: the Siamese AlexNet's architecture, weights and normalisations, and "
      "what it was trained for (its setup). Load one with Model.load(path).");
  bind_model_files(model);
  bind_model_fields(model);
  bind_model_compute(model);
  model.def("__repr__", [](const PyModel& self) { return model_repr(self.get()); });
}

}  // namespace seegrasp::python
