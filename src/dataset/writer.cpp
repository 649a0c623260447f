#include "seegrasp/dataset/writer.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "deflate.hpp"
#include "fletcher32.hpp"
#include "hdf5.hpp"
#include "hdf5_attributes.hpp"
#include "seegrasp/core/atomic_file.hpp"
#include "seegrasp/core/config_check.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/core/rng.hpp"

namespace seegrasp::dataset {
namespace fs = std::filesystem;
using detail::check_id;
using detail::check_rc;
using detail::Fault;
using detail::Hid;
using detail::simple_space;
using detail::Where;
using detail::write_attribute_f64;
using detail::write_attribute_i64;
using detail::write_attribute_strings;

namespace {

// Salt for the split's random stream, so that a split seed equal to the generator's seed does
// not reuse the generator's per-demo streams.
constexpr std::uint64_t kSplitStream = 0x73706c6974ULL;  // "split"

// A demo whose images are compressed: ready for its turn to be written.
struct EncodedDemo {
  std::size_t index = 0;
  Demo demo;                       // current_images and target_image released after compression
  std::vector<std::uint8_t> blob;  // zlib streams: image 0, ..., image N-1, then the target
  std::vector<std::size_t> ends;   // ends[k]: end of stream k in blob (N + 1 entries)
};

void remove_stale_temporaries(const fs::path& path) {
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  const std::string prefix = path.filename().string() + ".tmp-";
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string file = it->path().filename().string();
    if (file.size() <= prefix.size() || file.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = file.substr(prefix.size());
    if (digits.size() > 9 ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      continue;
    }
    const auto pid = static_cast<pid_t>(std::stol(digits));
    if (pid <= 0 || pid == ::getpid()) continue;
    // Only a process that no longer exists is known to have abandoned its file; a live one may
    // still be writing it.
    if (::kill(pid, 0) == -1 && errno == ESRCH) {
      std::error_code remove_ec;
      fs::remove(it->path(), remove_ec);
    }
  }
}

Hid create_plist(hid_t cls, const Where& where) {
  return Hid(check_id(H5Pcreate(cls), Fault::File, where, "cannot create a property list"));
}

// Rows of a label or state dataset per chunk: one chunk for any demo of ordinary length, and
// chunks of at most 3.5 MB (a row is at most 7 doubles) for very long ones.
constexpr hsize_t kRowsPerChunk = hsize_t{1} << 16;

}  // namespace

void WriterConfig::validate() const {
  constexpr std::string_view where = "WriterConfig";
  check::in_range(where, "image.height", image.height, 1, 4096);
  check::in_range(where, "image.width", image.width, 1, 4096);
  if (image.channels != 1 && image.channels != 3) {
    check::fail(where, "image.channels", image.channels, "1 (gray) or 3 (RGB)");
  }
  if (action_names.size() != kActionDim) {
    check::fail(where, "action_names.size()", action_names.size(), "4 ([vx, vy, vz, width])");
  }
  for (std::size_t i = 0; i < action_names.size(); ++i) {
    const std::string& name = action_names[i];
    if (name.empty() || name.size() > 64 || name.find('\0') != std::string::npos) {
      check::fail(where, "action_names[" + std::to_string(i) + "]", "\"" + name + "\"",
                  "a name of 1 to 64 bytes without NUL");
    }
  }
  // Attributes sit in the object header, whose messages HDF5 limits to 64 KiB.
  if (env_args.size() > kMaxEnvArgsBytes || env_args.find('\0') != std::string::npos) {
    check::fail(where, "env_args", std::to_string(env_args.size()) + " bytes",
                "at most " + std::to_string(kMaxEnvArgsBytes) + " bytes of text without NUL");
  }
  if (action_min.size() != kActionDim) {
    check::fail(where, "action_min.size()", action_min.size(), "4");
  }
  if (action_max.size() != kActionDim) {
    check::fail(where, "action_max.size()", action_max.size(), "4");
  }
  for (std::size_t i = 0; i < kActionDim; ++i) {
    // (Built with append: GCC 12 warns falsely about "[" + std::to_string(i).)
    std::string index = "[";
    index.append(std::to_string(i)).append("]");
    check::finite(where, "action_min" + index, action_min[i]);
    check::finite(where, "action_max" + index, action_max[i]);
    if (!(action_max[i] > action_min[i])) {
      std::ostringstream rule;
      rule << "a value > action_min" << index << " = " << action_min[i];
      check::fail(where, "action_max" + index, action_max[i], rule.str());
    }
  }
  if (!(yaw_rate_limit == 0.0 || (yaw_rate_limit > 0.0 && yaw_rate_limit <= 10.0))) {
    check::fail(where, "yaw_rate_limit", yaw_rate_limit, "0 (no yaw labels) or rad/s in (0, 10]");
  }
  if (!(valid_fraction >= 0.0 && valid_fraction < 1.0)) {
    check::fail(where, "valid_fraction", valid_fraction, "a fraction in [0, 1)");
  }
  check::in_range(where, "compression_level", compression_level, 0, 9);
  check::in_range(where, "compression_threads", compression_threads, 0, 256);
  check::in_range(where, "max_pending_demos", max_pending_demos, 1, 1 << 20);
}

std::vector<std::size_t> choose_valid_demos(std::size_t num_demos, double valid_fraction,
                                            std::uint64_t seed) {
  std::size_t count = 0;
  if (num_demos >= 2 && valid_fraction > 0) {
    const auto wanted = static_cast<std::size_t>(std::llround(valid_fraction * double(num_demos)));
    count = std::clamp<std::size_t>(wanted, 1, num_demos - 1);
  }
  // A partial Fisher-Yates shuffle with seegrasp::Rng: the same split on every platform.
  std::vector<std::size_t> order(num_demos);
  for (std::size_t i = 0; i < num_demos; ++i) order[i] = i;
  Rng rng = Rng::for_item(seed, kSplitStream);
  for (std::size_t i = 0; i < count; ++i) {
    const std::size_t j = i + static_cast<std::size_t>(rng.below(num_demos - i));
    std::swap(order[i], order[j]);
  }
  std::vector<std::size_t> valid(order.begin(), order.begin() + static_cast<long>(count));
  std::sort(valid.begin(), valid.end());
  return valid;
}

struct Writer::Impl {
  fs::path path;
  fs::path temporary;
  std::string name;  // path as text, for messages
  WriterConfig config;

  // HDF5 objects: used only by the thread whose turn it is to write, under the HDF5 lock.
  Hid file;
  Hid data;
  Hid image_dcpl;
  Hid target_dcpl;
  Hid plain_dcpl;
  Hid gcpl;

  // Ordering and back pressure.
  mutable std::mutex mutex;
  std::condition_variable changed;
  std::size_t next = 0;            // the next index to write
  std::set<std::size_t> accepted;  // indices >= next that were added
  std::map<std::size_t, EncodedDemo> ready;
  std::size_t in_flight = 0;  // accepted and not yet written
  bool writing = false;       // some thread is writing demos
  bool closed = false;        // finish() began, or the writer failed
  std::exception_ptr error;

  // The optional compression pool.
  std::deque<std::pair<std::size_t, Demo>> jobs;
  std::vector<std::thread> pool;
  bool stopping = false;

  // finish(valid_demos)'s split; nullopt: drawn from valid_fraction and split_seed.
  std::optional<std::vector<std::size_t>> explicit_valid;

  std::atomic<std::size_t> demos_written{0};
  std::atomic<std::uint64_t> samples_written{0};

  Where where(std::string_view object = {}) const { return Where{name, object}; }

  void open_file();
  // A creation property list for a small dataset of `dims`: chunked along the first axis with
  // Fletcher-32 when `config.checksums`; an empty Hid (use plain_dcpl: contiguous) otherwise or
  // for an empty dataset, which HDF5 cannot chunk.
  Hid checksummed_dcpl(const std::vector<hsize_t>& dims, const Where& where) const;
  void write_demo(EncodedDemo& demo);
  void write_masks_and_totals();
  EncodedDemo encode(std::size_t index, Demo demo) const;
  void deliver(EncodedDemo demo);
  void fail(std::exception_ptr e);
  void pool_loop();
  void stop_pool();
  void close_handles();
  void abandon();
};

void Writer::Impl::open_file() {
  auto lock = detail::lock_hdf5();
  const Where w = where();
  Hid fapl = create_plist(H5P_FILE_ACCESS, w);
  if (config.checksums) {
    // The 1.10 format (readable by any HDF5 since 1.10, 2016: h5py, robomimic): its metadata
    // carry checksums, the chunk indexes included (a fixed array, or a single chunk, instead of
    // 1.8's unchecked B-tree, in which a flipped address could point at another valid chunk).
    check_rc(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_V110), Fault::File, w,
             "property list");
  }
  // No modification times, on the root group either: two runs with the same inputs write the
  // same bytes.
  Hid fcpl = create_plist(H5P_FILE_CREATE, w);
  check_rc(H5Pset_obj_track_times(fcpl.get(), false), Fault::File, w, "property list");
  file = Hid(H5Fcreate(temporary.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()));
  if (!file) {
    detail::throw_hdf5(Fault::File, name, {},
                       "cannot create the temporary file " + temporary.string());
  }
  gcpl = create_plist(H5P_GROUP_CREATE, w);
  check_rc(H5Pset_obj_track_times(gcpl.get(), false), Fault::File, w, "property list");
  plain_dcpl = create_plist(H5P_DATASET_CREATE, w);
  check_rc(H5Pset_obj_track_times(plain_dcpl.get(), false), Fault::File, w, "property list");

  const auto h = static_cast<hsize_t>(config.image.height);
  const auto wd = static_cast<hsize_t>(config.image.width);
  const auto c = static_cast<hsize_t>(config.image.channels);
  // One image per chunk: a trainer reading shuffled samples decompresses only what it uses.
  image_dcpl = create_plist(H5P_DATASET_CREATE, w);
  const hsize_t image_chunk[4] = {1, h, wd, c};
  check_rc(H5Pset_chunk(image_dcpl.get(), 4, image_chunk), Fault::File, w, "property list");
  check_rc(H5Pset_deflate(image_dcpl.get(), static_cast<unsigned>(config.compression_level)),
           Fault::File, w, "property list");
  if (config.checksums) {
    check_rc(H5Pset_fletcher32(image_dcpl.get()), Fault::File, w, "property list");
  }
  check_rc(H5Pset_obj_track_times(image_dcpl.get(), false), Fault::File, w, "property list");
  target_dcpl = create_plist(H5P_DATASET_CREATE, w);
  const hsize_t target_chunk[3] = {h, wd, c};
  check_rc(H5Pset_chunk(target_dcpl.get(), 3, target_chunk), Fault::File, w, "property list");
  check_rc(H5Pset_deflate(target_dcpl.get(), static_cast<unsigned>(config.compression_level)),
           Fault::File, w, "property list");
  if (config.checksums) {
    check_rc(H5Pset_fletcher32(target_dcpl.get()), Fault::File, w, "property list");
  }
  check_rc(H5Pset_obj_track_times(target_dcpl.get(), false), Fault::File, w, "property list");

  const Where wdata = where("/data");
  data = Hid(check_id(H5Gcreate2(file.get(), "data", H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                      Fault::File, wdata, "cannot create the group"));
  write_attribute_strings(data.get(), "format", {std::string(kFormat)}, true, wdata);
  write_attribute_i64(data.get(), "version", kVersion, wdata);
  write_attribute_strings(data.get(), "env_args", {config.env_args}, true, wdata);
  write_attribute_strings(data.get(), "action_names", config.action_names, false, wdata);
  write_attribute_f64(data.get(), "action_min", config.action_min, false, wdata);
  write_attribute_f64(data.get(), "action_max", config.action_max, false, wdata);
  if (config.yaw_rate_limit > 0.0) {
    write_attribute_f64(data.get(), "yaw_rate_limit", {config.yaw_rate_limit}, false, wdata);
  }
}

Hid Writer::Impl::checksummed_dcpl(const std::vector<hsize_t>& dims, const Where& w) const {
  if (!config.checksums || dims.empty() || dims[0] == 0) return {};
  Hid dcpl = create_plist(H5P_DATASET_CREATE, w);
  std::vector<hsize_t> chunk = dims;
  chunk[0] = std::min(dims[0], kRowsPerChunk);
  check_rc(H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()), Fault::File, w,
           "property list");
  check_rc(H5Pset_fletcher32(dcpl.get()), Fault::File, w, "property list");
  check_rc(H5Pset_obj_track_times(dcpl.get(), false), Fault::File, w, "property list");
  return dcpl;
}

EncodedDemo Writer::Impl::encode(std::size_t index, Demo demo) const {
  EncodedDemo out;
  out.index = index;
  const std::size_t bytes = config.image.bytes();
  const std::size_t n = demo.num_samples;
  out.ends.reserve(n + 1);
  // Iconic images shrink ~100x; start with a guess and let the vector grow.
  out.blob.reserve((n + 1) * (bytes / 64 + 64));
  // Each chunk as HDF5's pipeline would store it: the deflate stream, then (checksums) the
  // Fletcher-32 of the stream's bytes.
  const auto append_chunk = [&](const std::uint8_t* image) {
    const std::size_t begin = out.blob.size();
    detail::deflate_append(image, bytes, config.compression_level, config.run_length_encoding,
                           out.blob);
    if (config.checksums) {
      const std::uint32_t sum =
          detail::fletcher32(out.blob.data() + begin, out.blob.size() - begin);
      for (int k = 0; k < 4; ++k) out.blob.push_back(static_cast<std::uint8_t>(sum >> (8 * k)));
    }
    out.ends.push_back(out.blob.size());
  };
  for (std::size_t i = 0; i < n; ++i) append_chunk(demo.current_images.data() + i * bytes);
  append_chunk(demo.target_image.data());
  demo.current_images = {};  // memory: keep only the compressed copy while waiting
  demo.target_image = {};
  out.demo = std::move(demo);
  return out;
}

void Writer::Impl::write_demo(EncodedDemo& e) {
  auto lock = detail::lock_hdf5();
  const std::string group_name = demo_name(e.index);
  const std::string group_path = "/data/" + group_name;
  const Demo& d = e.demo;
  const auto n = static_cast<hsize_t>(d.num_samples);
  const auto h = static_cast<hsize_t>(config.image.height);
  const auto wd = static_cast<hsize_t>(config.image.width);
  const auto c = static_cast<hsize_t>(config.image.channels);

  const Where wg = where(group_path);
  Hid group(
      check_id(H5Gcreate2(data.get(), group_name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
               Fault::File, wg, "cannot create the group"));
  write_attribute_i64(group.get(), "num_samples", static_cast<std::int64_t>(n), wg);
  write_attribute_f64(group.get(), "ball_radius", {d.ball_radius}, true, wg);
  for (const char* sub : {"obs", "states"}) {
    Hid g(check_id(H5Gcreate2(group.get(), sub, H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), Fault::File,
                   wg, std::string("cannot create the group ") + sub));
  }

  {
    const std::string object = group_path + "/" + std::string(kCurrentImage);
    const Where w = where(object);
    Hid space = simple_space({n, h, wd, c}, w);
    Hid images(check_id(H5Dcreate2(group.get(), std::string(kCurrentImage).c_str(), H5T_STD_U8LE,
                                   space.get(), H5P_DEFAULT, image_dcpl.get(), H5P_DEFAULT),
                        Fault::File, w, "cannot create the dataset"));
    for (hsize_t i = 0; i < n; ++i) {
      const std::size_t begin = i == 0 ? 0 : e.ends[i - 1];
      const hsize_t offset[4] = {i, 0, 0, 0};
      if (H5Dwrite_chunk(images.get(), H5P_DEFAULT, 0, offset, e.ends[i] - begin,
                         e.blob.data() + begin) < 0) {
        detail::throw_hdf5(
            Fault::File, name, object,
            "cannot write the chunk of sample " + std::to_string(i) + " (disk full?)");
      }
    }
  }
  {
    const std::string object = group_path + "/" + std::string(kTargetImage);
    const Where w = where(object);
    Hid space = simple_space({h, wd, c}, w);
    Hid target(check_id(H5Dcreate2(group.get(), std::string(kTargetImage).c_str(), H5T_STD_U8LE,
                                   space.get(), H5P_DEFAULT, target_dcpl.get(), H5P_DEFAULT),
                        Fault::File, w, "cannot create the dataset"));
    const std::size_t begin = e.ends[n - 1];
    const hsize_t offset[3] = {0, 0, 0};
    check_rc(H5Dwrite_chunk(target.get(), H5P_DEFAULT, 0, offset, e.ends[n] - begin,
                            e.blob.data() + begin),
             Fault::File, w, "cannot write the chunk (disk full?)");
  }

  // Labels and states are small (248 bytes a sample): contiguous, uncompressed, any tool reads
  // any slice of them directly.
  const auto write_plain = [&](std::string_view rel, hid_t file_type, hid_t mem_type,
                               std::vector<hsize_t> dims, const void* values) {
    const std::string object = group_path + "/" + std::string(rel);
    const Where w = where(object);
    Hid space = simple_space(dims, w);
    Hid dcpl = checksummed_dcpl(dims, w);
    Hid ds(check_id(H5Dcreate2(group.get(), std::string(rel).c_str(), file_type, space.get(),
                               H5P_DEFAULT, dcpl ? dcpl.get() : plain_dcpl.get(), H5P_DEFAULT),
                    Fault::File, w, "cannot create the dataset"));
    check_rc(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values), Fault::File, w,
             "cannot write (disk full?)");
  };
  write_plain(kActions, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n, kActionDim}, d.actions.data());
  if (!d.yaw_actions.empty()) {
    write_plain(kYawActions, H5T_IEEE_F32LE, H5T_NATIVE_FLOAT, {n}, d.yaw_actions.data());
  }
  const DemoStates& s = d.states;
  write_plain(kJointPositions, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, kJointDim},
              s.joint_positions.data());
  write_plain(kTcpPose, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, kPoseDim}, s.tcp_pose.data());
  write_plain(kCameraPose, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, kPoseDim}, s.camera_pose.data());
  write_plain(kBallPosition, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, kBallPositionDim},
              s.ball_position.data());
  write_plain(kCommand, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, kCommandDim}, s.command.data());
  write_plain(kTime, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, s.time.data());
}

void Writer::Impl::write_masks_and_totals() {
  auto lock = detail::lock_hdf5();
  const std::size_t num_demos = next;
  std::uint64_t total = samples_written.load();
  write_attribute_i64(data.get(), "total", static_cast<std::int64_t>(total), where("/data"));

  const std::vector<std::size_t> valid =
      explicit_valid ? *explicit_valid
                     : choose_valid_demos(num_demos, config.valid_fraction, config.split_seed);
  if (!valid.empty() && valid.back() >= num_demos) {
    throw ConfigError(name + ": Writer.finish: valid_demos names demo " +
                      std::to_string(valid.back()) + ", expected indices below the " +
                      std::to_string(num_demos) + " demos added");
  }
  std::vector<std::string> valid_names;
  std::vector<std::string> train_names;
  std::size_t v = 0;
  for (std::size_t i = 0; i < num_demos; ++i) {
    if (v < valid.size() && valid[v] == i) {
      valid_names.push_back(demo_name(i));
      ++v;
    } else {
      train_names.push_back(demo_name(i));
    }
  }

  const Where wmask = where("/mask");
  Hid mask(check_id(H5Gcreate2(file.get(), "mask", H5P_DEFAULT, gcpl.get(), H5P_DEFAULT),
                    Fault::File, wmask, "cannot create the group"));
  // Fixed-length, NUL-padded byte strings: what robomimic writes (np.array(names, dtype="S"))
  // and decodes with .decode("utf-8").
  const auto write_names = [&](std::string_view split, const std::vector<std::string>& names) {
    const std::string object = "/mask/" + std::string(split);
    const Where w = where(object);
    std::size_t width = 1;
    for (const auto& s : names) width = std::max(width, s.size());
    Hid type(check_id(H5Tcopy(H5T_C_S1), Fault::File, w, "cannot create the string type"));
    check_rc(H5Tset_size(type.get(), width), Fault::File, w, "string type");
    check_rc(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), Fault::File, w, "string type");
    std::vector<char> buffer(names.size() * width, '\0');
    for (std::size_t i = 0; i < names.size(); ++i) {
      std::copy(names[i].begin(), names[i].end(), buffer.begin() + static_cast<long>(i * width));
    }
    Hid space = simple_space({names.size()}, w);
    Hid dcpl = checksummed_dcpl({names.size()}, w);
    Hid ds(check_id(H5Dcreate2(mask.get(), std::string(split).c_str(), type.get(), space.get(),
                               H5P_DEFAULT, dcpl ? dcpl.get() : plain_dcpl.get(), H5P_DEFAULT),
                    Fault::File, w, "cannot create the dataset"));
    if (!names.empty()) {
      check_rc(H5Dwrite(ds.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buffer.data()),
               Fault::File, w, "cannot write (disk full?)");
    }
  };
  write_names(kTrainSplit, train_names);
  write_names(kValidSplit, valid_names);
}

void Writer::Impl::deliver(EncodedDemo demo) {
  std::unique_lock<std::mutex> lock(mutex);
  if (error) return;
  ready.emplace(demo.index, std::move(demo));
  if (writing) return;  // the thread writing now will find it
  writing = true;
  while (!error && !ready.empty() && ready.begin()->first == next) {
    auto node = ready.extract(ready.begin());
    lock.unlock();
    std::exception_ptr failure;
    try {
      write_demo(node.mapped());
    } catch (...) {
      failure = std::current_exception();
    }
    const std::uint64_t n = node.mapped().demo.num_samples;
    node = {};  // free the compressed images before taking the lock again
    lock.lock();
    if (failure) {
      writing = false;
      lock.unlock();
      fail(failure);
      std::rethrow_exception(failure);
    }
    accepted.erase(next);
    ++next;
    --in_flight;
    demos_written.fetch_add(1);
    samples_written.fetch_add(n);
    changed.notify_all();
  }
  writing = false;
  changed.notify_all();
}

void Writer::Impl::fail(std::exception_ptr e) {
  std::lock_guard<std::mutex> lock(mutex);
  if (!error) error = e;
  closed = true;
  ready.clear();
  jobs.clear();
  changed.notify_all();
}

void Writer::Impl::pool_loop() {
  for (;;) {
    std::pair<std::size_t, Demo> job;
    {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return stopping || !jobs.empty(); });
      if (stopping) return;
      job = std::move(jobs.front());
      jobs.pop_front();
    }
    try {
      deliver(encode(job.first, std::move(job.second)));
    } catch (...) {
      fail(std::current_exception());  // add_demo and finish rethrow it in the caller's thread
    }
  }
}

void Writer::Impl::stop_pool() {
  {
    std::lock_guard<std::mutex> lock(mutex);
    stopping = true;
    changed.notify_all();
  }
  for (auto& t : pool) t.join();
  pool.clear();
}

void Writer::Impl::close_handles() {
  auto lock = detail::lock_hdf5();
  data.reset();
  image_dcpl.reset();
  target_dcpl.reset();
  plain_dcpl.reset();
  gcpl.reset();
  if (file) file.close_file();
  H5Eclear2(H5E_DEFAULT);
}

void Writer::Impl::abandon() {
  stop_pool();
  close_handles();
  std::error_code ec;
  fs::remove(temporary, ec);
}

Writer::Writer(fs::path path, WriterConfig config) : impl_(std::make_unique<Impl>()) {
  config.validate();
  check_replaceable(path);  // before any work: a directory or a device is never written over
  impl_->path = std::move(path);
  impl_->temporary = temporary_path_for(impl_->path);
  impl_->name = impl_->path.string();
  impl_->config = std::move(config);
  remove_stale_temporaries(impl_->path);
  try {
    impl_->open_file();
    for (int i = 0; i < impl_->config.compression_threads; ++i) {
      impl_->pool.emplace_back([impl = impl_.get()] { impl->pool_loop(); });
    }
  } catch (...) {
    impl_->abandon();
    throw;
  }
}

Writer::~Writer() {
  if (impl_ && (impl_->file || !impl_->pool.empty())) impl_->abandon();
}

void Writer::add_demo(std::size_t index, Demo demo) {
  Impl& m = *impl_;
  demo.validate(m.config.image, "Writer.add_demo: demo " + std::to_string(index));
  if (demo.yaw_actions.empty() != (m.config.yaw_rate_limit == 0.0)) {
    throw ConfigError("Writer.add_demo: demo " + std::to_string(index) +
                      (demo.yaw_actions.empty() ? " has no yaw_actions, expected " +
                                                      std::to_string(demo.num_samples) +
                                                      " (WriterConfig.yaw_rate_limit > 0)"
                                                : std::string(" has yaw_actions, expected none "
                                                              "(WriterConfig.yaw_rate_limit = 0)")));
  }
  {
    std::unique_lock<std::mutex> lock(m.mutex);
    if (m.error) std::rethrow_exception(m.error);
    if (m.closed) throw Error(m.name + ": add_demo after finish()");
    if (index < m.next || m.accepted.count(index) != 0) {
      throw ConfigError("Writer.add_demo: demo " + std::to_string(index) + " was already added");
    }
    // Back pressure; the next index never waits, so the writer always makes progress.
    m.changed.wait(lock, [&] {
      return m.error || index == m.next ||
             m.in_flight < static_cast<std::size_t>(m.config.max_pending_demos);
    });
    if (m.error) std::rethrow_exception(m.error);
    if (m.accepted.count(index) != 0) {
      throw ConfigError("Writer.add_demo: demo " + std::to_string(index) + " was already added");
    }
    m.accepted.insert(index);
    ++m.in_flight;
    if (!m.pool.empty()) {
      m.jobs.emplace_back(index, std::move(demo));
      m.changed.notify_all();
      return;
    }
  }
  EncodedDemo encoded;
  try {
    encoded = m.encode(index, std::move(demo));
  } catch (...) {
    m.fail(std::current_exception());
    throw;
  }
  m.deliver(std::move(encoded));
  std::lock_guard<std::mutex> lock(m.mutex);
  if (m.error) std::rethrow_exception(m.error);
}

void Writer::finish(const std::vector<std::size_t>& valid_demos) {
  for (std::size_t i = 1; i < valid_demos.size(); ++i) {
    if (valid_demos[i] <= valid_demos[i - 1]) {
      throw ConfigError(impl_->name + ": Writer.finish: valid_demos[" + std::to_string(i) +
                        "] = " + std::to_string(valid_demos[i]) +
                        ": expected strictly ascending demo indices (the one before is " +
                        std::to_string(valid_demos[i - 1]) + ")");
    }
  }
  impl_->explicit_valid = valid_demos;
  finish();
}

void Writer::finish() {
  Impl& m = *impl_;
  try {
    {
      std::unique_lock<std::mutex> lock(m.mutex);
      if (m.closed && !m.error) throw Error(m.name + ": finish() called twice");
      m.closed = true;
      // Everything that can be written has been once the queue is empty and nobody is writing.
      m.changed.wait(lock, [&] {
        return m.error || (m.jobs.empty() && !m.writing && m.in_flight == m.ready.size());
      });
      if (m.error) std::rethrow_exception(m.error);
      if (!m.ready.empty()) {
        throw Error(m.name + ": demo " + std::to_string(m.next) + " was never added (demos up to " +
                    std::to_string(m.ready.rbegin()->first) + " were)");
      }
      if (m.next == 0) throw Error(m.name + ": no demonstrations were added");
    }
    m.stop_pool();
    m.write_masks_and_totals();
    {
      auto lock = detail::lock_hdf5();
      m.data.reset();
      m.image_dcpl.reset();
      m.target_dcpl.reset();
      m.plain_dcpl.reset();
      m.gcpl.reset();
      if (m.file.close_file() < 0) {
        detail::throw_hdf5(Fault::File, m.name, {},
                           "cannot flush and close " + m.temporary.string() + " (disk full?)");
      }
    }
    commit_file(m.temporary, m.path);
  } catch (...) {
    m.fail(std::current_exception());
    m.abandon();
    throw;
  }
}

std::size_t Writer::demos_written() const { return impl_->demos_written.load(); }
std::uint64_t Writer::samples_written() const { return impl_->samples_written.load(); }
const fs::path& Writer::path() const { return impl_->path; }
const WriterConfig& Writer::config() const { return impl_->config; }

}  // namespace seegrasp::dataset
