#include "seegrasp/dataset/reader.hpp"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <limits>

#include "chunk_filters.hpp"
#include "isolation.hpp"
#include "reader_impl.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/warning.hpp"

namespace seegrasp::dataset {
namespace fs = std::filesystem;
using detail::check_id;
using detail::check_rc;
using detail::DemoEntry;
using detail::Fault;
using detail::Hid;
using detail::in_quotes;
using detail::throw_format;
using detail::Where;

namespace {

constexpr std::uint64_t kTargetKey = std::numeric_limits<std::uint64_t>::max();

}  // namespace

void ReaderOptions::validate() const {
  constexpr std::string_view where = "ReaderOptions";
  check::in_range(where, "open_datasets", open_datasets, 1, 1 << 20);
  check::in_range(where, "max_image_side", max_image_side, 1, 1 << 16);
  if (max_samples_per_demo == 0) check::fail(where, "max_samples_per_demo", 0, ">= 1");
  if (max_demos == 0) check::fail(where, "max_demos", 0, ">= 1");
  if (max_chunk_bytes == 0) check::fail(where, "max_chunk_bytes", 0, ">= 1");
  if (max_attribute_bytes == 0) check::fail(where, "max_attribute_bytes", 0, ">= 1");
  check::positive(where, "isolation_timeout_s", isolation_timeout_s);
}

std::size_t Reader::Impl::position(std::uint32_t demo) const {
  const auto it =
      std::lower_bound(demos.begin(), demos.end(), demo,
                       [](const DemoEntry& d, std::uint32_t v) { return d.info.demo < v; });
  if (it == demos.end() || it->info.demo != demo) {
    throw ConfigError(name + ": there is no " + demo_name(demo));
  }
  return static_cast<std::size_t>(it - demos.begin());
}

hid_t Reader::Impl::image_dataset(std::size_t pos) const {
  ++clock;
  for (auto& o : open_images) {
    if (o.pos == pos) {
      o.used = clock;
      return o.dataset.get();
    }
  }
  const DemoEntry& d = demos[pos];
  const std::string object = d.group_path + "/" + std::string(kCurrentImage);
  Hid dapl(check_id(H5Pcreate(H5P_DATASET_ACCESS), Fault::Format, where(object), "property list"));
  if (d.direct) {
    // Raw chunk reads bypass HDF5's chunk cache; don't let it hold memory for nothing.
    H5Pset_chunk_cache(dapl.get(), 0, 0, 1.0);
  }
  Hid ds(check_id(H5Dopen2(file.get(), object.c_str(), dapl.get()), Fault::Format, where(object),
                  "cannot open the images"));
  if (static_cast<int>(open_images.size()) >= options.open_datasets) {
    auto oldest =
        std::min_element(open_images.begin(), open_images.end(),
                         [](const OpenImages& a, const OpenImages& b) { return a.used < b.used; });
    open_images.erase(oldest);
  }
  open_images.push_back(OpenImages{pos, std::move(ds), clock});
  return open_images.back().dataset.get();
}

void Reader::Impl::load_chunk(std::size_t pos, std::uint64_t chunk, std::uint64_t sample,
                              std::vector<std::uint8_t>& out) const {
  const DemoEntry& d = demos[pos];
  const std::size_t image_bytes = image.bytes();
  const std::size_t chunk_bytes = static_cast<std::size_t>(d.chunk_images) * image_bytes;
  out.resize(chunk_bytes);
  const std::string object = d.group_path + "/" + std::string(kCurrentImage);
  const Where w = where(object);
  const std::string what = "sample " + std::to_string(sample);
  const hsize_t first = chunk * d.chunk_images;
  if (d.direct) {
    thread_local std::vector<std::uint8_t> raw;
    std::uint32_t filters = 0;
    {
      auto lock = detail::lock_hdf5();
      const hid_t ds = image_dataset(pos);
      const hsize_t offset[4] = {first, 0, 0, 0};
      // Deflate expands incompressible data by a few bytes per 16 KB block at most (plus 4 for
      // the checksum); anything larger is a damaged index, refused before allocating for it.
      const std::uint64_t limit = chunk_bytes + chunk_bytes / 8 + 1024;
      detail::read_raw_chunk(ds, offset, limit, raw, filters, w, what);
    }
    const std::string why = detail::decode_chunk(d.storage, filters, raw, out.data(), chunk_bytes);
    if (!why.empty()) {
      throw_format(w, what + ": chunk " + std::to_string(chunk) + " at " +
                          detail::describe_dims({first, 0, 0, 0}) + ": " + why);
    }
    return;
  }
  // Any other storage: HDF5 reads (and decompresses) the slab of images this chunk covers.
  const hsize_t count_images = std::min<hsize_t>(d.chunk_images, d.info.num_samples - first);
  auto lock = detail::lock_hdf5();
  const hid_t ds = image_dataset(pos);
  Hid file_space(check_id(H5Dget_space(ds), Fault::Format, w, what + ": cannot read"));
  const hsize_t start[4] = {first, 0, 0, 0};
  const hsize_t count[4] = {count_images, hsize_t(image.height), hsize_t(image.width),
                            hsize_t(image.channels)};
  check_rc(H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
           Fault::Format, w, what + ": cannot select");
  Hid mem_space(check_id(H5Screate_simple(4, count, nullptr), Fault::Format, w, what));
  check_rc(
      H5Dread(ds, H5T_NATIVE_UINT8, mem_space.get(), file_space.get(), H5P_DEFAULT, out.data()),
      Fault::Format, w, what + ": cannot read (corrupt chunk?)");
}

void Reader::Impl::read_image(std::size_t pos, std::uint64_t index, std::uint8_t* dst) const {
  const DemoEntry& d = demos[pos];
  const std::size_t image_bytes = image.bytes();
  const std::uint64_t chunk = index / d.chunk_images;
  const std::size_t within = static_cast<std::size_t>(index % d.chunk_images) * image_bytes;
  const auto key = std::make_pair(pos, chunk);
  if (cache.get(key, within, image_bytes, dst)) return;
  thread_local std::vector<std::uint8_t> buffer;
  load_chunk(pos, chunk, index, buffer);
  std::memcpy(dst, buffer.data() + within, image_bytes);
  cache.put(key, buffer);
}

// ---- Reader --------------------------------------------------------------------------------

Reader::Reader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

std::unique_ptr<Reader::Impl> Reader::Impl::open(std::string name, ReaderOptions options,
                                                 const fs::path* path, std::string_view bytes) {
  options.validate();
  auto impl = std::make_unique<Impl>(std::move(name), std::move(options));
  if (path != nullptr) {
    // A FIFO or a device would block the open below (and libhdf5's) forever.
    const auto size = regular_file_size(*path);
    impl->path = *path;
    std::ifstream probe(*path, std::ios::binary);
    if (!probe) throw FileError(impl->name + ": cannot open for reading");
    impl->file_bytes = size;
  } else {
    impl->file_bytes = bytes.size();
  }

  if (impl->options.isolate) {
    // Everything below, and the reads libhdf5 does for states and targets, first in the checker
    // program (ReaderOptions::isolate, isolation.hpp).
    detail::check_in_helper(impl->name, impl->options, path, bytes);
  }
  auto lock = detail::lock_hdf5();
  Hid fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), Fault::File, impl->where(), "property list"));
  H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
  if (path != nullptr) {
    const htri_t is_hdf5 = H5Fis_hdf5(path->c_str());
    if (is_hdf5 == 0) throw FormatError(impl->name + ": not an HDF5 file");
    if (is_hdf5 < 0) detail::throw_hdf5(Fault::Format, impl->name, {}, "not an HDF5 file");
  } else {
    check_rc(H5Pset_fapl_core(fapl.get(), 1 << 16, false), Fault::File, impl->where(),
             "core driver");
    // HDF5 copies the image; it needs a non-const pointer but does not write through it.
    check_rc(H5Pset_file_image(fapl.get(), const_cast<char*>(bytes.data()), bytes.size()),
             Fault::File, impl->where(), "file image");
  }
  impl->file = Hid(
      H5Fopen(path != nullptr ? path->c_str() : impl->name.c_str(), H5F_ACC_RDONLY, fapl.get()));
  if (!impl->file) {
    detail::throw_hdf5(Fault::Format, impl->name, {},
                       "cannot open as HDF5 (truncated, damaged or not an HDF5 file)");
  }
  impl->validate_file();
  // Every demo's states, read and checked here for every caller (trainer, DAgger, evaluation,
  // inspect alike): they are small, and a NaN or a time running backwards is a file to refuse.
  for (std::size_t pos = 0; pos < impl->demos.size(); ++pos) impl->read_states(pos);
  if (!impl->without_checksum.empty() || !impl->metadata_checksummed) {
    std::string list;
    for (const std::string& d : impl->without_checksum) list += (list.empty() ? "" : ", ") + d;
    if (!impl->metadata_checksummed) {
      list += (list.empty() ? "" : ", ") + std::string(detail::kMetadataWithoutChecksum);
    }
    warn(impl->name + ": no Fletcher-32 checksums on " + list +
         " (written by an older seegrasp or another tool): read as it is, but a damaged bit in "
         "these datasets cannot be detected");
  }
  return impl;
}

Reader::Reader(const fs::path& path, ReaderOptions options)
    : impl_(Impl::open(path.string(), std::move(options), &path, {})) {}

Reader Reader::from_memory(std::string_view bytes, std::string name, ReaderOptions options) {
  return Reader(Impl::open(std::move(name), std::move(options), nullptr, bytes));
}

Reader::~Reader() = default;
Reader::Reader(Reader&&) noexcept = default;
Reader& Reader::operator=(Reader&&) noexcept = default;

const std::string& Reader::name() const { return impl_->name; }
ImageFormat Reader::image_format() const { return impl_->image; }
std::uint64_t Reader::total_samples() const { return impl_->total; }
const std::vector<DemoInfo>& Reader::demos() const { return impl_->infos; }
const DemoInfo& Reader::demo(std::uint32_t demo) const {
  return impl_->infos[impl_->position(demo)];
}
const std::vector<std::string>& Reader::action_names() const { return impl_->action_names; }
const std::array<double, kActionDim>& Reader::action_min() const { return impl_->action_min; }
const std::array<double, kActionDim>& Reader::action_max() const { return impl_->action_max; }
double Reader::yaw_rate_limit() const { return impl_->yaw_rate_limit; }
const std::string& Reader::env_args() const { return impl_->env_args; }
std::string Reader::storage_summary() const { return impl_->storage; }
std::vector<std::string> Reader::datasets_without_checksum() const {
  std::vector<std::string> out(impl_->without_checksum.begin(), impl_->without_checksum.end());
  if (!impl_->metadata_checksummed) out.emplace_back(detail::kMetadataWithoutChecksum);
  return out;
}

const std::vector<std::uint32_t>& Reader::split(std::string_view split) const {
  for (const auto& [name, demos] : impl_->splits) {
    if (name == split) return demos;
  }
  throw ConfigError(impl_->name + ": there is no split " + in_quotes(split) + " under /mask");
}

std::vector<std::string> Reader::split_names() const {
  std::vector<std::string> names;
  for (const auto& s : impl_->splits) names.push_back(s.first);
  return names;
}

std::span<const float> Reader::actions(std::uint32_t demo) const {
  return impl_->demos[impl_->position(demo)].actions;
}

std::span<const float> Reader::yaw_actions(std::uint32_t demo) const {
  return impl_->demos[impl_->position(demo)].yaw_actions;
}

void Reader::read_samples(std::span<const SampleRef> refs, std::span<std::uint8_t> images,
                          std::span<float> actions) const {
  const Impl& m = *impl_;
  const std::size_t image_bytes = m.image.bytes();
  if (!images.empty() && images.size() != refs.size() * image_bytes) {
    throw ConfigError("Reader.read_samples: images has " + std::to_string(images.size()) +
                      " bytes, expected " + std::to_string(refs.size() * image_bytes) + " (" +
                      std::to_string(refs.size()) + " samples x H x W x C) or 0");
  }
  if (!actions.empty() && actions.size() != refs.size() * kActionDim) {
    throw ConfigError("Reader.read_samples: actions has " + std::to_string(actions.size()) +
                      " values, expected " + std::to_string(refs.size() * kActionDim) + " or 0");
  }
  for (std::size_t k = 0; k < refs.size(); ++k) {
    const std::size_t pos = m.position(refs[k].demo);
    const DemoEntry& d = m.demos[pos];
    if (refs[k].index >= d.info.num_samples) {
      throw ConfigError(m.name + ": " + d.info.name + " has " + std::to_string(d.info.num_samples) +
                        " samples, asked for sample " + std::to_string(refs[k].index));
    }
    if (!actions.empty()) {
      std::memcpy(actions.data() + k * kActionDim, d.actions.data() + refs[k].index * kActionDim,
                  kActionDim * sizeof(float));
    }
    if (!images.empty()) m.read_image(pos, refs[k].index, images.data() + k * image_bytes);
  }
}

void Reader::read_target_image(std::uint32_t demo, std::span<std::uint8_t> out) const {
  const Impl& m = *impl_;
  const std::size_t pos = m.position(demo);
  const std::size_t bytes = m.image.bytes();
  if (out.size() != bytes) {
    throw ConfigError("Reader.read_target_image: out has " + std::to_string(out.size()) +
                      " bytes, expected " + std::to_string(bytes) + " (H x W x C)");
  }
  const auto key = std::make_pair(pos, kTargetKey);
  if (m.cache.get(key, 0, bytes, out.data())) return;
  const std::string object = m.demos[pos].group_path + "/" + std::string(kTargetImage);
  {
    auto lock = detail::lock_hdf5();
    const Where w = m.where(object);
    Hid ds(check_id(H5Dopen2(m.file.get(), object.c_str(), H5P_DEFAULT), Fault::Format, w,
                    "cannot open"));
    detail::read_whole(ds.get(), H5T_NATIVE_UINT8, out.data(), w, "cannot read the target image");
  }
  m.cache.put(key, std::vector<std::uint8_t>(out.begin(), out.end()));
}

DemoStates Reader::read_states(std::uint32_t demo) const {
  const std::size_t pos = impl_->position(demo);
  auto lock = detail::lock_hdf5();
  return impl_->read_states(pos);
}

DemoStates Reader::Impl::read_states(std::size_t pos) const {
  const DemoEntry& d = demos[pos];
  const std::size_t n = static_cast<std::size_t>(d.info.num_samples);
  DemoStates s;
  const auto read = [&](std::string_view relative, std::size_t width, std::vector<double>& out) {
    const std::string object = d.group_path + "/" + std::string(relative);
    const Where w = where(object);
    out.resize(n * width);
    Hid ds(check_id(H5Dopen2(file.get(), object.c_str(), H5P_DEFAULT), Fault::Format, w,
                    "cannot open"));
    detail::read_whole(ds.get(), H5T_NATIVE_DOUBLE, out.data(), w, "cannot read");
  };
  read(kJointPositions, kJointDim, s.joint_positions);
  read(kTcpPose, kPoseDim, s.tcp_pose);
  read(kCameraPose, kPoseDim, s.camera_pose);
  read(kBallPosition, kBallPositionDim, s.ball_position);
  read(kCommand, kCommandDim, s.command);
  read(kTime, 1, s.time);
  validate_states(d, s);
  return s;
}

}  // namespace seegrasp::dataset
