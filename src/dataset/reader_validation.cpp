// The checks a Reader makes once, when it opens a file: the root attributes, every
// demonstration's datasets (dtype, shape, storage) and labels, and the train/valid masks. After
// them the reader trusts the file's structure; what it reads later is bounded by what was checked.
#include <algorithm>
#include <cmath>
#include <iterator>
#include <optional>
#include <sstream>

#include "chunk_filters.hpp"
#include "hdf5_attributes.hpp"
#include "reader_impl.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"
#include "seegrasp/dataset/layout.hpp"

namespace seegrasp::dataset {
using detail::check_id;
using detail::check_rc;
using detail::DatasetChecker;
using detail::DemoEntry;
using detail::describe_dims;
using detail::describe_storage;
using detail::describe_type;
using detail::Fault;
using detail::Hid;
using detail::in_quotes;
using detail::Kind;
using detail::list_links;
using detail::read_float_attribute;
using detail::read_int_attribute;
using detail::read_one_string_attribute;
using detail::read_string_attribute;
using detail::read_strings;
using detail::ShapeRule;
using detail::Storage;
using detail::throw_format;
using detail::Where;

namespace {

constexpr std::size_t kMaxMaskEntries = 1024;  // masks under /mask
constexpr std::size_t kMaxNameBytes = 256;     // one fixed-length demo name in a mask

}  // namespace

void Reader::Impl::validate_file() {
  read_superblock_version();
  DatasetChecker checker(name, file_bytes, options);
  const Hid data = open_data_group(checker);
  const std::int64_t claimed_total = read_root_attributes(data.get());
  validate_demos(data.get(), claimed_total, checker);
  without_checksum.insert(checker.without_checksum().begin(), checker.without_checksum().end());
  infos.reserve(demos.size());
  for (const auto& d : demos) infos.push_back(d.info);
  validate_masks(checker);
}

void Reader::Impl::read_superblock_version() {
  // Superblock version 2 and later (the 1.8 format) come with checksummed metadata: object
  // headers (attributes, links), heaps, the superblock itself.
  const Where root = where("/");
  Hid fcpl(check_id(H5Fget_create_plist(file.get()), Fault::Format, root, "cannot read"));
  unsigned super = 0, freelist = 0, symbols = 0, shared = 0;
  check_rc(H5Pget_version(fcpl.get(), &super, &freelist, &symbols, &shared), Fault::Format, root,
           "cannot read the superblock version");
  metadata_checksummed = super >= 2;
}

detail::Hid Reader::Impl::open_data_group(const DatasetChecker& checker) const {
  if (H5Lexists(file.get(), "data", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    std::string found;
    try {
      const std::vector<std::string> top = list_links(file.get(), 1u << 20, where("/"));
      for (std::size_t i = 0; i < top.size() && i < 8; ++i) found += (i ? ", " : "") + top[i];
      if (top.size() > 8) found += ", ...";
    } catch (const Error&) {
      found = "?";
    }
    throw FormatError(name + ": not a seegrasp dataset: no group /data (top level holds: " +
                      (found.empty() ? std::string("nothing") : found) + ")");
  }
  const Where wdata = where("/data");
  detail::require_hard_link(file.get(), "data", wdata);
  Hid data(H5Gopen2(file.get(), "data", H5P_DEFAULT));
  if (!data) detail::throw_hdf5(Fault::Format, name, "/data", "expected a group");
  checker.add_object(data.get(), wdata);
  return data;
}

std::int64_t Reader::Impl::read_root_attributes(hid_t data) {
  const Where wdata = where("/data");
  if (H5Aexists(data, "format") <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw FormatError(name + ": not a seegrasp dataset: /data has no attribute format (expected " +
                      in_quotes(kFormat) + ")");
  }
  const std::string format = read_one_string_attribute(data, "format", kMaxNameBytes, wdata);
  if (format != kFormat) {
    throw FormatError(name + ": not a seegrasp dataset: /data attribute format = " +
                      in_quotes(format) + ", expected " + in_quotes(kFormat));
  }
  const std::int64_t version = read_int_attribute(data, "version", wdata);
  if (version != kVersion) {
    throw_format(wdata, "version = " + std::to_string(version) + ", this reader reads version " +
                            std::to_string(kVersion) +
                            (version > kVersion ? " (written by a newer seegrasp?)" : ""));
  }
  const std::int64_t claimed_total = read_int_attribute(data, "total", wdata);
  if (claimed_total < 0)
    throw_format(wdata, "total = " + std::to_string(claimed_total) + ", expected >= 0");
  env_args = read_one_string_attribute(data, "env_args", options.max_attribute_bytes, wdata);
  // Every reader of env_args copies, prints or walks it: a value nested 10^5 deep would
  // overflow the stack there, so the depth is bounded here, once, for all of them.
  check_json_nesting(env_args, name + ": /data attribute env_args");
  read_action_attributes(data);
  return claimed_total;
}

void Reader::Impl::read_action_attributes(hid_t data) {
  const Where wdata = where("/data");
  action_names = read_string_attribute(data, "action_names", kMaxNameBytes * kActionDim, wdata);
  if (action_names.size() != kActionDim) {
    throw_format(wdata, "attribute action_names holds " + std::to_string(action_names.size()) +
                            " names, expected 4");
  }
  const std::vector<double> lo = read_float_attribute(data, "action_min", kActionDim, wdata);
  const std::vector<double> hi = read_float_attribute(data, "action_max", kActionDim, wdata);
  for (std::size_t i = 0; i < kActionDim; ++i) {
    action_min[i] = lo[i];
    action_max[i] = hi[i];
    if (!(lo[i] < hi[i])) {
      std::ostringstream out;
      out << "action_min[" << i << "] = " << lo[i] << " is not below action_max[" << i
          << "] = " << hi[i] << " (" << action_names[i] << ")";
      throw_format(wdata, out.str());
    }
  }
  if (H5Aexists(data, "yaw_rate_limit") > 0) {
    yaw_rate_limit = read_float_attribute(data, "yaw_rate_limit", 1, wdata)[0];
    if (!(yaw_rate_limit > 0.0 && yaw_rate_limit <= 10.0)) {
      std::ostringstream out;
      out << "yaw_rate_limit = " << yaw_rate_limit << ", expected rad/s in (0, 10]";
      throw_format(wdata, out.str());
    }
  } else {
    H5Eclear2(H5E_DEFAULT);
  }
}

void Reader::Impl::validate_demos(hid_t data, std::int64_t claimed_total,
                                  const DatasetChecker& checker) {
  const Where wdata = where("/data");
  std::vector<std::pair<std::uint32_t, std::string>> found;
  for (std::string& link : list_links(data, options.max_demos, wdata)) {
    const std::optional<std::uint32_t> index = parse_demo_name(link);
    if (!index) {
      throw_format(wdata, "holds " + in_quotes(link) + ", expected only groups named demo_<i>");
    }
    found.emplace_back(*index, std::move(link));
  }
  if (found.empty()) throw_format(wdata, "holds no demonstrations");
  std::sort(found.begin(), found.end());
  demos.resize(found.size());
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < found.size(); ++i) {
    validate_demo(data, found[i].first, checker, demos[i]);
    sum += demos[i].info.num_samples;
  }
  if (sum != static_cast<std::uint64_t>(claimed_total)) {
    throw_format(wdata, "total = " + std::to_string(claimed_total) + ", but the demos hold " +
                            std::to_string(sum) + " samples");
  }
  total = sum;
}

void Reader::Impl::validate_demo(hid_t data, std::uint32_t index, const DatasetChecker& checker,
                                 DemoEntry& entry) {
  entry.info.demo = index;
  entry.info.name = demo_name(index);
  entry.group_path = "/data/" + entry.info.name;
  const Where wg = where(entry.group_path);
  detail::require_hard_link(data, entry.info.name, wg);
  Hid group(H5Gopen2(data, entry.info.name.c_str(), H5P_DEFAULT));
  if (!group) detail::throw_hdf5(Fault::Format, name, entry.group_path, "expected a group");
  checker.add_object(group.get(), wg);

  const std::int64_t n = read_int_attribute(group.get(), "num_samples", wg);
  if (n < 1 || static_cast<std::uint64_t>(n) > options.max_samples_per_demo) {
    throw_format(wg, "num_samples = " + std::to_string(n) + ", expected 1 .. " +
                         std::to_string(options.max_samples_per_demo));
  }
  entry.info.num_samples = static_cast<std::uint64_t>(n);
  entry.info.ball_radius = read_float_attribute(group.get(), "ball_radius", 1, wg)[0];
  if (!(entry.info.ball_radius > 0)) {
    std::ostringstream out;
    out << "ball_radius = " << entry.info.ball_radius << " m, expected > 0";
    throw_format(wg, out.str());
  }
  validate_images(group.get(), checker, entry);
  const Hid actions = open_sample_datasets(group.get(), checker, entry);
  validate_labels(actions.get(), entry);
  if (yaw_rate_limit > 0.0) validate_yaw_labels(group.get(), checker, entry);
}

void Reader::Impl::validate_images(hid_t group, const DatasetChecker& checker, DemoEntry& entry) {
  const auto n = static_cast<std::int64_t>(entry.info.num_samples);
  const std::string ns = std::to_string(n);
  std::vector<hsize_t> dims;
  {
    Storage s;
    Hid ds =
        checker.open(group, entry.group_path, kCurrentImage, Kind::Uint8,
                     {{n, -1, -1, -1}, "(" + ns + ", H, W, C) with N = num_samples"}, dims, &s);
    const std::string object = entry.group_path + "/" + std::string(kCurrentImage);
    const Where w = where(object);
    check_image_shape(dims, w);
    s = checker.check_storage(ds.get(), dims, w);
    const bool whole_images = s.layout == H5D_CHUNKED && s.chunk[1] == dims[1] &&
                              s.chunk[2] == dims[2] && s.chunk[3] == dims[3];
    entry.chunk_images = whole_images ? s.chunk[0] : 1;
    entry.direct = whole_images && s.own_filters;
    if (storage.empty()) storage = describe_storage(s, entry.direct);  // as the first demo has it
    entry.storage = s;
  }
  const std::vector<std::int64_t> hwc = {image.height, image.width, image.channels};
  const std::string hwc_text =
      describe_dims({hsize_t(image.height), hsize_t(image.width), hsize_t(image.channels)});
  checker.open(group, entry.group_path, kTargetImage, Kind::Uint8, {hwc, hwc_text}, dims);
}

void Reader::Impl::check_image_shape(const std::vector<hsize_t>& dims, const Where& w) {
  // The first demo fixes H, W, C; every other demo must agree.
  const ImageFormat found{static_cast<int>(std::min<hsize_t>(dims[1], 1u << 30)),
                          static_cast<int>(std::min<hsize_t>(dims[2], 1u << 30)),
                          static_cast<int>(std::min<hsize_t>(dims[3], 1u << 30))};
  if (image.bytes() == 0) {
    if (found.height < 1 || found.height > options.max_image_side || found.width < 1 ||
        found.width > options.max_image_side) {
      throw_format(w, "has images of " + std::to_string(dims[1]) + " x " + std::to_string(dims[2]) +
                          " pixels, expected 1 .. " + std::to_string(options.max_image_side) +
                          " a side");
    }
    if (found.channels != 1 && found.channels != 3) {
      throw_format(w, "has " + std::to_string(dims[3]) + " channels, expected 1 or 3");
    }
    image = found;
  } else if (!(found == image)) {
    throw_format(
        w,
        "has images of shape " + describe_dims({dims[1], dims[2], dims[3]}) + ", expected " +
            describe_dims({hsize_t(image.height), hsize_t(image.width), hsize_t(image.channels)}) +
            " as in " + demos.front().info.name);
  }
}

detail::Hid Reader::Impl::open_sample_datasets(hid_t group, const DatasetChecker& checker,
                                               const DemoEntry& entry) const {
  const auto n = static_cast<std::int64_t>(entry.info.num_samples);
  const std::string ns = std::to_string(n);
  const auto rows = [&](std::size_t width) {
    return ShapeRule{{n, static_cast<std::int64_t>(width)},
                     "(" + ns + ", " + std::to_string(width) + ")"};
  };
  const std::string& g = entry.group_path;
  std::vector<hsize_t> dims;
  Hid actions = checker.open(group, g, kActions, Kind::Float32, rows(kActionDim), dims);
  checker.open(group, g, kJointPositions, Kind::Float64, rows(kJointDim), dims);
  checker.open(group, g, kTcpPose, Kind::Float64, rows(kPoseDim), dims);
  checker.open(group, g, kCameraPose, Kind::Float64, rows(kPoseDim), dims);
  checker.open(group, g, kBallPosition, Kind::Float64, rows(kBallPositionDim), dims);
  checker.open(group, g, kCommand, Kind::Float64, rows(kCommandDim), dims);
  checker.open(group, g, kTime, Kind::Float64, {{n}, "(" + ns + ",)"}, dims);
  return actions;
}

void Reader::Impl::validate_yaw_labels(hid_t group, const DatasetChecker& checker,
                                       DemoEntry& entry) const {
  // Small like the labels: read and checked here, with them.
  const auto n = static_cast<std::int64_t>(entry.info.num_samples);
  const std::string ns = std::to_string(n);
  const Where wy = where(entry.group_path + "/" + std::string(kYawActions));
  std::vector<hsize_t> dims;
  Hid yaw = checker.open(group, entry.group_path, kYawActions, Kind::Float32,
                         {{n}, "(" + ns + ",)"}, dims);
  entry.yaw_actions.resize(static_cast<std::size_t>(n));
  detail::read_whole(yaw.get(), H5T_NATIVE_FLOAT, entry.yaw_actions.data(), wy,
                     "cannot read the labels");
  for (std::size_t i = 0; i < entry.yaw_actions.size(); ++i) {
    const float v = entry.yaw_actions[i];
    if (!(v >= 0.0f && v <= 1.0f)) {
      std::ostringstream out;
      out << "sample " << i << ": yaw label = " << v << ", expected a normalised value in [0, 1]";
      throw_format(wy, out.str());
    }
  }
}

void Reader::Impl::validate_labels(hid_t actions, DemoEntry& entry) const {
  // The labels: small, needed for every batch, and worth checking before any training starts.
  const std::string object = entry.group_path + "/" + std::string(kActions);
  const Where wa = where(object);
  entry.actions.resize(static_cast<std::size_t>(entry.info.num_samples) * kActionDim);
  detail::read_whole(actions, H5T_NATIVE_FLOAT, entry.actions.data(), wa, "cannot read the labels");
  for (std::size_t i = 0; i < entry.actions.size(); ++i) {
    const float v = entry.actions[i];
    if (!(v >= 0.0f && v <= 1.0f)) {
      std::ostringstream out;
      out << "sample " << i / kActionDim << ": label " << action_names[i % kActionDim] << " = " << v
          << ", expected a normalised value in [0, 1]";
      throw_format(wa, out.str());
    }
  }
}

void Reader::Impl::validate_states(const DemoEntry& entry, const DemoStates& states) const {
  const std::string problem = states.first_problem("states/");
  if (!problem.empty()) throw_format(where(entry.group_path), problem);
}

void Reader::Impl::validate_masks(const DatasetChecker& checker) {
  const Where wmask = where("/mask");
  if (H5Lexists(file.get(), "mask", H5P_DEFAULT) <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw_format(wmask, "missing (expected mask/train and mask/valid)");
  }
  detail::require_hard_link(file.get(), "mask", wmask);
  Hid mask(H5Gopen2(file.get(), "mask", H5P_DEFAULT));
  if (!mask) detail::throw_hdf5(Fault::Format, name, "/mask", "expected a group");
  checker.add_object(mask.get(), wmask);
  std::vector<std::string> names = list_links(mask.get(), kMaxMaskEntries, wmask);
  for (const std::string_view required : {kTrainSplit, kValidSplit}) {
    if (std::find(names.begin(), names.end(), required) == names.end()) {
      throw_format(where("/mask/" + std::string(required)),
                   "missing (expected a list of demo names)");
    }
  }
  // train, valid first, then the others in name order (robomimic files may carry more masks).
  std::stable_partition(names.begin(), names.end(),
                        [](const std::string& s) { return s == kTrainSplit; });
  std::stable_partition(names.begin() + 1, names.end(),
                        [](const std::string& s) { return s == kValidSplit; });
  for (const std::string& split : names) {
    splits.emplace_back(split, read_split(mask.get(), split, checker));
  }
  // A demo in both splits would leak validation data into training.
  std::vector<std::uint32_t> train = splits[0].second;
  std::vector<std::uint32_t> valid = splits[1].second;
  std::sort(train.begin(), train.end());
  std::sort(valid.begin(), valid.end());
  std::vector<std::uint32_t> both;
  std::set_intersection(train.begin(), train.end(), valid.begin(), valid.end(),
                        std::back_inserter(both));
  if (!both.empty()) {
    throw_format(wmask, demo_name(both.front()) + " is in both mask/train and mask/valid");
  }
}

std::vector<std::uint32_t> Reader::Impl::read_split(hid_t mask, const std::string& split,
                                                    const DatasetChecker& checker) {
  const std::string object = "/mask/" + split;
  const Where w = where(object);
  detail::require_hard_link(mask, split, w);
  Hid ds(H5Dopen2(mask, split.c_str(), H5P_DEFAULT));
  if (!ds) detail::throw_hdf5(Fault::Format, name, object, "expected a dataset of demo names");
  checker.add_object(ds.get(), w);
  Hid type(check_id(H5Dget_type(ds.get()), Fault::Format, w, "cannot read the dtype"));
  if (H5Tget_class(type.get()) != H5T_STRING) {
    throw_format(w, "has dtype " + describe_type(type.get()) + ", expected strings (demo names)");
  }
  Hid space(check_id(H5Dget_space(ds.get()), Fault::Format, w, "cannot read the shape"));
  const std::vector<hsize_t> dims = detail::dataspace_dims(space.get(), w);
  if (dims.size() != 1) throw_format(w, "has shape " + describe_dims(dims) + ", expected (n,)");
  if (dims[0] > demos.size()) {
    throw_format(w, "lists " + std::to_string(dims[0]) + " demos, the file has " +
                        std::to_string(demos.size()));
  }
  std::vector<std::string> listed;
  if (dims[0] > 0) {
    listed =
        read_strings(type.get(), space.get(), dims[0], kMaxNameBytes * (dims[0] + 1), w,
                     "the demo names", [&](hid_t mem, void* buffer) {
                       detail::read_whole(ds.get(), mem, buffer, w, "cannot read the demo names");
                       return herr_t{0};
                     });
    Hid dcpl(check_id(H5Dget_create_plist(ds.get()), Fault::Format, w, "cannot read the layout"));
    if (!detail::last_filter_is_fletcher32(dcpl.get())) without_checksum.insert(object);
  }
  return split_indices(listed, w);
}

std::vector<std::uint32_t> Reader::Impl::split_indices(const std::vector<std::string>& listed,
                                                       const Where& w) const {
  std::vector<std::uint32_t> indices;
  std::vector<bool> seen(demos.size(), false);
  for (const std::string& entry : listed) {
    const std::optional<std::uint32_t> index = parse_demo_name(entry);
    std::size_t pos = demos.size();
    if (index) {
      const auto it =
          std::lower_bound(demos.begin(), demos.end(), *index,
                           [](const DemoEntry& d, std::uint32_t v) { return d.info.demo < v; });
      if (it != demos.end() && it->info.demo == *index)
        pos = static_cast<std::size_t>(it - demos.begin());
    }
    if (pos == demos.size())
      throw_format(w, "names " + in_quotes(entry) + ", which is not a demo in /data");
    if (seen[pos]) throw_format(w, "names " + in_quotes(entry) + " twice");
    seen[pos] = true;
    indices.push_back(*index);
  }
  return indices;
}

}  // namespace seegrasp::dataset
