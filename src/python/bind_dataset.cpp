// seegrasp._dataset: the C++ dataset reader (dataset/reader.hpp) behind numpy arrays.
//
// No copy between the reader and numpy: labels are views of the reader's own memory (it holds
// them since it opened the file), images and samples are decompressed straight into the numpy
// array returned (or into the caller's `out`), states are the reader's vectors handed over.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <memory>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "config_class.hpp"
#include "errors.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "seegrasp/dataset/sample_index.hpp"

namespace py = pybind11;

namespace seegrasp::python {
namespace {

using dataset::Reader;
using ReaderPtr = std::shared_ptr<const Reader>;

// A capsule that keeps `reader` alive as long as an array over its memory lives.
py::capsule keep_alive(const ReaderPtr& reader) {
  return py::capsule(new ReaderPtr(reader), [](void* p) { delete static_cast<ReaderPtr*>(p); });
}

void make_read_only(py::array& a) {
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
}

// A vector handed to numpy without a copy: the capsule owns it.
template <typename T>
py::array_t<T> adopt(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* owned = new std::vector<T>(std::move(values));
  const py::capsule owner(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(shape, owned->data(), owner);
}

// `out` when given (checked: uint8, C-contiguous, this shape), else a new array.
py::array_t<std::uint8_t> image_buffer(std::optional<py::array> out,
                                       const std::vector<py::ssize_t>& shape) {
  if (!out) return py::array_t<std::uint8_t>(shape);
  const py::array& a = *out;
  bool fits = a.dtype().is(py::dtype::of<std::uint8_t>()) &&
              (a.flags() & py::array::c_style) != 0 && a.writeable() &&
              a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (std::size_t i = 0; fits && i < shape.size(); ++i) fits = a.shape(i) == shape[i];
  if (!fits) {
    std::string expected = "(";
    for (std::size_t i = 0; i < shape.size(); ++i) {
      expected += (i ? ", " : "") + std::to_string(shape[i]);
    }
    throw_config_error("out: expected a writeable C-contiguous uint8 array of shape " + expected +
                       ")");
  }
  return py::reinterpret_borrow<py::array_t<std::uint8_t>>(a);
}

class PyDataset {
 public:
  explicit PyDataset(ReaderPtr reader) : reader_(std::move(reader)) {}

  const Reader& reader() const {
    if (!reader_) throw_config_error("dataset is closed");
    return *reader_;
  }
  const ReaderPtr& shared() const {
    reader();
    return reader_;
  }
  void close() { reader_.reset(); }

  std::vector<py::ssize_t> image_shape(py::ssize_t count) const {
    const dataset::ImageFormat f = reader().image_format();
    return {count, f.height, f.width, f.channels};
  }

 private:
  ReaderPtr reader_;
};

py::array_t<float> actions_view(const PyDataset& self, std::uint32_t demo) {
  const std::span<const float> a = self.reader().actions(demo);
  py::array_t<float> view({static_cast<py::ssize_t>(a.size() / 4), py::ssize_t{4}}, a.data(),
                          keep_alive(self.shared()));
  make_read_only(view);
  return view;
}

py::array_t<std::uint8_t> read_images(const PyDataset& self, std::uint32_t demo, std::int64_t start,
                                      std::optional<std::int64_t> stop,
                                      std::optional<py::array> out) {
  const Reader& r = self.reader();
  const auto n = static_cast<std::int64_t>(r.demo(demo).num_samples);
  const std::int64_t end = stop.value_or(n);
  if (start < 0 || end > n || start > end) {
    throw_config_error(r.demo(demo).name + ": samples [" + std::to_string(start) + ", " +
                       std::to_string(end) +
                       "): expected 0 <= start <= stop <= " + std::to_string(n));
  }
  std::vector<dataset::SampleRef> refs;
  for (std::int64_t i = start; i < end; ++i) refs.push_back({demo, static_cast<std::uint32_t>(i)});
  py::array_t<std::uint8_t> images = image_buffer(out, self.image_shape(end - start));
  const std::span<std::uint8_t> bytes(images.mutable_data(),
                                      static_cast<std::size_t>(images.size()));
  {
    py::gil_scoped_release release;
    r.read_samples(refs, bytes, {});
  }
  return images;
}

py::dict read_states(const PyDataset& self, std::uint32_t demo) {
  dataset::DemoStates s;
  {
    py::gil_scoped_release release;
    s = self.reader().read_states(demo);
  }
  const auto n = static_cast<py::ssize_t>(s.time.size());
  py::dict d;
  d["joint_positions"] = adopt(std::move(s.joint_positions), {n, 7});
  d["tcp_pose"] = adopt(std::move(s.tcp_pose), {n, 7});
  d["camera_pose"] = adopt(std::move(s.camera_pose), {n, 7});
  d["ball_position"] = adopt(std::move(s.ball_position), {n, 3});
  d["command"] = adopt(std::move(s.command), {n, 4});
  d["time"] = adopt(std::move(s.time), {n});
  return d;
}

std::vector<dataset::SampleRef> refs_from(
    const py::array_t<std::uint32_t, py::array::forcecast>& a) {
  if (a.ndim() != 2 || a.shape(1) != 2) {
    throw_config_error("samples: expected an array of shape (M, 2) of [demo, index] rows");
  }
  std::vector<dataset::SampleRef> refs(static_cast<std::size_t>(a.shape(0)));
  const auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) refs[std::size_t(i)] = {v(i, 0), v(i, 1)};
  return refs;
}

py::tuple read_samples(const PyDataset& self,
                       const py::array_t<std::uint32_t, py::array::forcecast>& samples, bool images,
                       bool actions) {
  const std::vector<dataset::SampleRef> refs = refs_from(samples);
  const auto m = static_cast<py::ssize_t>(refs.size());
  py::object image_out = py::none(), action_out = py::none();
  std::span<std::uint8_t> image_bytes;
  std::span<float> action_values;
  if (images) {
    py::array_t<std::uint8_t> a(self.image_shape(m));
    image_bytes = {a.mutable_data(), static_cast<std::size_t>(a.size())};
    image_out = a;
  }
  if (actions) {
    py::array_t<float> a({m, py::ssize_t{4}});
    action_values = {a.mutable_data(), static_cast<std::size_t>(a.size())};
    action_out = a;
  }
  {
    py::gil_scoped_release release;
    self.reader().read_samples(refs, image_bytes, action_values);
  }
  return py::make_tuple(image_out, action_out);
}

py::array_t<std::uint32_t> split_samples(const PyDataset& self, const std::string& split) {
  const dataset::SampleIndex index(self.reader(), split);
  const std::vector<dataset::SampleRef> all = index.all();
  py::array_t<std::uint32_t> out({static_cast<py::ssize_t>(all.size()), py::ssize_t{2}});
  auto v = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < all.size(); ++i) {
    v(py::ssize_t(i), 0) = all[i].demo;
    v(py::ssize_t(i), 1) = all[i].index;
  }
  return out;
}

}  // namespace

namespace {

using DatasetClass = py::class_<PyDataset>;

// open() and what the file says about itself.
void bind_dataset_info(py::module_& m, DatasetClass& ds) {
  m.def(
      "open_with",
      [](const std::filesystem::path& path, const dataset::ReaderOptions& options) {
        py::gil_scoped_release release;
        return PyDataset(std::make_shared<const Reader>(path, options));
      },
      py::arg("path"), py::arg("options"));
  ds.def_property_readonly("name", [](const PyDataset& s) { return s.reader().name(); });
  ds.def_property_readonly("image_shape", [](const PyDataset& s) {
    const dataset::ImageFormat f = s.reader().image_format();
    return py::make_tuple(f.height, f.width, f.channels);
  });
  ds.def_property_readonly("total_samples",
                           [](const PyDataset& s) { return s.reader().total_samples(); });
  ds.def_property_readonly("demos", [](const PyDataset& s) {
    std::vector<std::uint32_t> ids;
    for (const dataset::DemoInfo& d : s.reader().demos()) ids.push_back(d.demo);
    return ids;
  });
  ds.def(
      "demo_info",
      [](const PyDataset& s, std::uint32_t demo) {
        const dataset::DemoInfo& d = s.reader().demo(demo);
        py::dict out;
        out["demo"] = d.demo;
        out["name"] = d.name;
        out["num_samples"] = d.num_samples;
        out["ball_radius"] = d.ball_radius;
        return out;
      },
      py::arg("demo"));
  ds.def_property_readonly("action_names",
                           [](const PyDataset& s) { return s.reader().action_names(); });
  ds.def_property_readonly("action_min",
                           [](const PyDataset& s) { return s.reader().action_min(); });
  ds.def_property_readonly("action_max",
                           [](const PyDataset& s) { return s.reader().action_max(); });
  ds.def_property_readonly("env_args_json",
                           [](const PyDataset& s) { return s.reader().env_args(); });
  ds.def_property_readonly("split_names",
                           [](const PyDataset& s) { return s.reader().split_names(); });
  ds.def(
      "split", [](const PyDataset& s, const std::string& name) { return s.reader().split(name); },
      py::arg("name"));
}

// The arrays.
void bind_dataset_reads(DatasetClass& ds) {
  ds.def("actions", &actions_view, py::arg("demo"));
  ds.def("images", &read_images, py::arg("demo"), py::arg("start") = 0,
         py::arg("stop") = py::none(), py::kw_only(), py::arg("out") = py::none());
  ds.def(
      "target_image",
      [](const PyDataset& s, std::uint32_t demo, std::optional<py::array> out) {
        const dataset::ImageFormat f = s.reader().image_format();
        py::array_t<std::uint8_t> image = image_buffer(out, {f.height, f.width, f.channels});
        const std::span<std::uint8_t> bytes(image.mutable_data(),
                                            static_cast<std::size_t>(image.size()));
        {
          py::gil_scoped_release release;
          s.reader().read_target_image(demo, bytes);
        }
        return image;
      },
      py::arg("demo"), py::kw_only(), py::arg("out") = py::none());
  ds.def("states", &read_states, py::arg("demo"));
  ds.def("samples", &split_samples, py::arg("split"));
  ds.def("read_samples", &read_samples, py::arg("samples"), py::kw_only(), py::arg("images") = true,
         py::arg("actions") = true);
  ds.def("storage_summary", [](const PyDataset& s) { return s.reader().storage_summary(); });
  ds.def("close", &PyDataset::close);
}

}  // namespace

void bind_reader_options(py::module_& m) {
  using dataset::ReaderOptions;
  ConfigClass<ReaderOptions>(m, "ReaderOptions",
                             "How the dataset reader opens a file and the limits it checks "
                             "before allocating (dataset/reader.hpp); keyword construction.")
      .field("cache_bytes", &ReaderOptions::cache_bytes,
             "bytes of decompressed image chunks kept for reuse; 0 = no cache")
      .field("open_datasets", &ReaderOptions::open_datasets,
             ">= 1: open image datasets kept between reads")
      .field("max_image_side", &ReaderOptions::max_image_side, "px: larger images are refused")
      .field("max_samples_per_demo", &ReaderOptions::max_samples_per_demo, "N at most")
      .field("max_demos", &ReaderOptions::max_demos, "demonstrations at most")
      .field("max_chunk_bytes", &ReaderOptions::max_chunk_bytes,
             "bytes of one decompressed chunk at most")
      .field("max_attribute_bytes", &ReaderOptions::max_attribute_bytes,
             "bytes of env_args and other strings at most")
      .field("isolate", &ReaderOptions::isolate,
             "open the file in the checker program first, so that a crash of libhdf5 on a "
             "corrupt file cannot end this process (turn off only for files you trust)")
      .field("isolation_timeout_s", &ReaderOptions::isolation_timeout_s,
             "s, > 0: how long the checker may take")
      .field("checker", &ReaderOptions::checker,
             "the checker's path; empty: $SEEGRASP_DATASET_CHECKER or the installed one")
      .finish();
}

void bind_dataset(py::module_& m) {
  bind_reader_options(m);
  DatasetClass ds(m, "Dataset",
                  "An open seegrasp dataset (HDF5, docs/dataset.md), read through the "
                  "C++ reader with all of its checks.");
  bind_dataset_info(m, ds);
  bind_dataset_reads(ds);
}

}  // namespace seegrasp::python
