// The file is exactly the documented layout: names, dtypes, shapes, attributes and storage, read
// with the HDF5 C API rather than our reader; and Python's h5py sees the same numbers.
#include "seegrasp/dataset/layout.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <zlib.h>

#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>

#include "seegrasp/dataset/writer.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
namespace fs = std::filesystem;
using testing::demo_length;
using testing::make_demo;
using testing::small_config;
using testing::TempDir;
using testing::write_dataset;

constexpr std::size_t kDemos = 5;
constexpr std::size_t kBase = 10;

struct Info {
  H5T_class_t cls;
  std::size_t size;
  bool is_unsigned;
  std::vector<hsize_t> dims;
};

Info dataset_info(hid_t file, const std::string& path) {
  const hid_t ds = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  EXPECT_GE(ds, 0) << path;
  const hid_t type = H5Dget_type(ds);
  const hid_t space = H5Dget_space(ds);
  Info info{H5Tget_class(type), H5Tget_size(type), H5Tget_sign(type) == H5T_SGN_NONE, {}};
  info.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, info.dims.data(), nullptr);
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(ds);
  return info;
}

std::vector<std::string> links(hid_t file, const std::string& group) {
  std::vector<std::string> names;
  const hid_t g = H5Gopen2(file, group.c_str(), H5P_DEFAULT);
  H5G_info_t info{};
  H5Gget_info(g, &info);
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    char name[256];
    H5Lget_name_by_idx(g, ".", H5_INDEX_NAME, H5_ITER_INC, i, name, sizeof name, H5P_DEFAULT);
    names.emplace_back(name);
  }
  H5Gclose(g);
  return names;
}

// Strings are fixed-length and NUL-padded (never in HDF5's global heap), UTF-8.
std::string read_string_attribute(hid_t file, const std::string& object, const char* name) {
  const hid_t attr = H5Aopen_by_name(file, object.c_str(), name, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t type = H5Aget_type(attr);
  EXPECT_EQ(H5Tget_class(type), H5T_STRING);
  EXPECT_EQ(H5Tis_variable_str(type), 0) << name;
  EXPECT_EQ(H5Tget_cset(type), H5T_CSET_UTF8) << name;
  EXPECT_EQ(H5Tget_strpad(type), H5T_STR_NULLPAD) << name;
  std::string value(H5Tget_size(type), '\0');
  H5Aread(attr, type, value.data());
  value.resize(value.find('\0') == std::string::npos ? value.size() : value.find('\0'));
  H5Tclose(type);
  H5Aclose(attr);
  return value;
}

// A chunked dataset's chunk shape, filters in pipeline order and number of chunks written.
struct Storage {
  std::vector<hsize_t> chunk;
  std::vector<H5Z_filter_t> filters;
  hsize_t chunks = 0;
  bool operator==(const Storage&) const = default;
};

std::ostream& operator<<(std::ostream& out, const Storage& s) {
  out << "chunk (";
  for (const hsize_t c : s.chunk) out << c << ",";
  out << ") filters [";
  for (const H5Z_filter_t f : s.filters) out << f << ",";
  return out << "] " << s.chunks << " chunks";
}

Storage storage_of(hid_t file, const std::string& path) {
  Storage s;
  const hid_t ds = H5Dopen2(file, path.c_str(), H5P_DEFAULT);
  const hid_t dcpl = H5Dget_create_plist(ds);
  EXPECT_EQ(H5Pget_layout(dcpl), H5D_CHUNKED) << path;
  if (H5Pget_layout(dcpl) == H5D_CHUNKED) {
    s.chunk.resize(static_cast<std::size_t>(H5Pget_chunk(dcpl, 0, nullptr)));
    H5Pget_chunk(dcpl, static_cast<int>(s.chunk.size()), s.chunk.data());
    for (int i = 0; i < H5Pget_nfilters(dcpl); ++i) {
      unsigned flags = 0;
      std::size_t nelements = 0;
      s.filters.push_back(H5Pget_filter2(dcpl, static_cast<unsigned>(i), &flags, &nelements,
                                         nullptr, 0, nullptr, nullptr));
    }
    const hid_t space = H5Dget_space(ds);
    H5Dget_num_chunks(ds, space, &s.chunks);
    H5Sclose(space);
  }
  H5Pclose(dcpl);
  H5Dclose(ds);
  return s;
}

class DatasetLayout : public ::testing::Test {
 protected:
  void SetUp() override {
    config_ = small_config(32, 3);
    path_ = dir_ / "d.h5";
    write_dataset(path_, config_, kDemos, kBase);
  }
  TempDir dir_;
  WriterConfig config_;
  fs::path path_;
};

TEST_F(DatasetLayout, HasExactlyTheDocumentedGroupsDatasetsAndTypes) {
  const hid_t file = H5Fopen(path_.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  EXPECT_EQ(links(file, "/"), (std::vector<std::string>{"data", "mask"}));
  EXPECT_EQ(links(file, "/data"),
            (std::vector<std::string>{"demo_0", "demo_1", "demo_2", "demo_3", "demo_4"}));
  EXPECT_EQ(links(file, "/mask"), (std::vector<std::string>{"train", "valid"}));

  EXPECT_EQ(read_string_attribute(file, "/data", "format"), "seegrasp-dataset");
  EXPECT_EQ(read_string_attribute(file, "/data", "env_args"), config_.env_args);
  std::int64_t version = 0;
  std::int64_t total = 0;
  {
    const hid_t a = H5Aopen_by_name(file, "/data", "version", H5P_DEFAULT, H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_INT64, &version);
    H5Aclose(a);
    const hid_t b = H5Aopen_by_name(file, "/data", "total", H5P_DEFAULT, H5P_DEFAULT);
    H5Aread(b, H5T_NATIVE_INT64, &total);
    H5Aclose(b);
  }
  EXPECT_EQ(version, 1);
  std::int64_t expected_total = 0;
  for (std::size_t i = 0; i < kDemos; ++i)
    expected_total += static_cast<std::int64_t>(demo_length(i, kBase));
  EXPECT_EQ(total, expected_total);
  for (const char* limits : {"action_min", "action_max"}) {
    const hid_t a = H5Aopen_by_name(file, "/data", limits, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t space = H5Aget_space(a);
    EXPECT_EQ(H5Sget_simple_extent_npoints(space), 4) << limits;
    const hid_t type = H5Aget_type(a);
    EXPECT_EQ(H5Tget_class(type), H5T_FLOAT);
    EXPECT_EQ(H5Tget_size(type), 8u);
    H5Tclose(type);
    H5Sclose(space);
    H5Aclose(a);
  }

  for (std::size_t i = 0; i < kDemos; ++i) {
    const std::string demo = "/data/demo_" + std::to_string(i);
    const hsize_t n = demo_length(i, kBase);
    EXPECT_EQ(links(file, demo),
              (std::vector<std::string>{"actions", "obs", "states", "target_image"}));
    EXPECT_EQ(links(file, demo + "/obs"), (std::vector<std::string>{"current_image"}));
    EXPECT_EQ(links(file, demo + "/states"),
              (std::vector<std::string>{"ball_position", "camera_pose", "command",
                                        "joint_positions", "tcp_pose", "time"}));
    const std::map<std::string, Info> expected = {
        {"obs/current_image", {H5T_INTEGER, 1, true, {n, 32, 32, 3}}},
        {"target_image", {H5T_INTEGER, 1, true, {32, 32, 3}}},
        {"actions", {H5T_FLOAT, 4, false, {n, 4}}},
        {"states/joint_positions", {H5T_FLOAT, 8, false, {n, 7}}},
        {"states/tcp_pose", {H5T_FLOAT, 8, false, {n, 7}}},
        {"states/camera_pose", {H5T_FLOAT, 8, false, {n, 7}}},
        {"states/ball_position", {H5T_FLOAT, 8, false, {n, 3}}},
        {"states/command", {H5T_FLOAT, 8, false, {n, 4}}},
        {"states/time", {H5T_FLOAT, 8, false, {n}}},
    };
    for (const auto& [rel, want] : expected) {
      const Info got = dataset_info(file, demo + "/" + rel);
      EXPECT_EQ(got.cls, want.cls) << demo << "/" << rel;
      EXPECT_EQ(got.size, want.size) << demo << "/" << rel;
      if (want.cls == H5T_INTEGER) {
        EXPECT_TRUE(got.is_unsigned) << demo << "/" << rel;
      }
      EXPECT_EQ(got.dims, want.dims) << demo << "/" << rel;
    }
    // num_samples: integer; ball_radius: float64 scalar.
    const hid_t g = H5Gopen2(file, demo.c_str(), H5P_DEFAULT);
    std::int64_t num_samples = 0;
    double radius = 0;
    const hid_t a = H5Aopen(g, "num_samples", H5P_DEFAULT);
    H5Aread(a, H5T_NATIVE_INT64, &num_samples);
    H5Aclose(a);
    const hid_t r = H5Aopen(g, "ball_radius", H5P_DEFAULT);
    H5Aread(r, H5T_NATIVE_DOUBLE, &radius);
    H5Aclose(r);
    H5Gclose(g);
    EXPECT_EQ(num_samples, static_cast<std::int64_t>(n));
    EXPECT_EQ(radius, make_demo(i, n, config_.image).ball_radius);

    // Images: one chunk per image, deflate then Fletcher-32 (h5py's compression="gzip",
    // fletcher32=True); labels and states: one chunk each, Fletcher-32 only.
    EXPECT_EQ(storage_of(file, demo + "/obs/current_image"),
              (Storage{{1, 32, 32, 3}, {H5Z_FILTER_DEFLATE, H5Z_FILTER_FLETCHER32}, n}));
    EXPECT_EQ(storage_of(file, demo + "/target_image"),
              (Storage{{32, 32, 3}, {H5Z_FILTER_DEFLATE, H5Z_FILTER_FLETCHER32}, 1}));
    for (const auto& [rel, want] : expected) {
      if (rel == "obs/current_image" || rel == "target_image") continue;
      EXPECT_EQ(storage_of(file, demo + "/" + rel),
                (Storage{want.dims, {H5Z_FILTER_FLETCHER32}, 1}))
          << demo << "/" << rel;
    }
  }

  // Masks: fixed-length byte strings, as robomimic writes them.
  for (const char* mask : {"/mask/train", "/mask/valid"}) {
    const hsize_t entries = dataset_info(file, mask).dims.at(0);
    EXPECT_EQ(storage_of(file, mask), (Storage{{entries}, {H5Z_FILTER_FLETCHER32}, 1})) << mask;
  }
  // The HDF5 1.10 format (superblock version 3): checksummed metadata and chunk indexes.
  {
    const hid_t fcpl = H5Fget_create_plist(file);
    unsigned super = 0, freelist = 0, stab = 0, shhdr = 0;
    H5Pget_version(fcpl, &super, &freelist, &stab, &shhdr);
    EXPECT_EQ(super, 3u);
    H5Pclose(fcpl);
  }
  const hid_t train = H5Dopen2(file, "/mask/train", H5P_DEFAULT);
  const hid_t type = H5Dget_type(train);
  EXPECT_EQ(H5Tget_class(type), H5T_STRING);
  EXPECT_EQ(H5Tis_variable_str(type), 0);
  H5Tclose(type);
  H5Dclose(train);
  H5Fclose(file);
}

std::uint32_t crc_of(const void* data, std::size_t bytes) {
  return static_cast<std::uint32_t>(
      crc32(0, static_cast<const Bytef*>(data), static_cast<uInt>(bytes)));
}

TEST_F(DatasetLayout, LooksTheSameFromPythonH5py) {
  if (std::system("/usr/bin/python3 -c 'import h5py, numpy' > /dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 has no h5py (apt install python3-h5py)";
  }
  const std::string script = std::string(SEEGRASP_SOURCE_DIR) + "/tests/dataset/h5py_checksums.py";
  const std::string command = "/usr/bin/python3 " + script + " " + path_.string();
  std::FILE* pipe = ::popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[4096];
  for (std::size_t n; (n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0;)
    output.append(buffer, n);
  ASSERT_EQ(::pclose(pipe), 0) << output;
  const nlohmann::json seen = nlohmann::json::parse(output);

  EXPECT_EQ(seen["attrs"]["format"], "seegrasp-dataset");
  EXPECT_EQ(seen["attrs"]["version"], 1);
  EXPECT_EQ(seen["attrs"]["env_args"], config_.env_args);
  EXPECT_EQ(seen["attrs"]["env_args_seed"], 7);  // json.loads reads the bytes directly
  EXPECT_EQ(seen["attrs"]["action_names"].get<std::vector<std::string>>(), config_.action_names);
  EXPECT_EQ(seen["attrs"]["action_min"].get<std::vector<double>>(), config_.action_min);
  EXPECT_EQ(seen["attrs"]["action_max"].get<std::vector<double>>(), config_.action_max);

  std::int64_t total = 0;
  for (std::size_t i = 0; i < kDemos; ++i) {
    const std::string name = "demo_" + std::to_string(i);
    const Demo d = make_demo(i, demo_length(i, kBase), config_.image);
    total += static_cast<std::int64_t>(d.num_samples);
    EXPECT_EQ(seen["attrs"][name]["num_samples"], d.num_samples);
    EXPECT_EQ(seen["attrs"][name]["ball_radius"], d.ball_radius);
    const auto expect = [&](const std::string& rel, const std::string& dtype, const void* data,
                            std::size_t bytes) {
      const auto& ds = seen["datasets"]["data/" + name + "/" + rel];
      EXPECT_EQ(ds["dtype"], dtype) << name << "/" << rel;
      EXPECT_EQ(ds["crc32"].get<std::uint32_t>(), crc_of(data, bytes)) << name << "/" << rel;
    };
    expect("obs/current_image", "uint8", d.current_images.data(), d.current_images.size());
    expect("target_image", "uint8", d.target_image.data(), d.target_image.size());
    expect("actions", "float32", d.actions.data(), d.actions.size() * 4);
    const auto& s = d.states;
    expect("states/joint_positions", "float64", s.joint_positions.data(),
           s.joint_positions.size() * 8);
    expect("states/tcp_pose", "float64", s.tcp_pose.data(), s.tcp_pose.size() * 8);
    expect("states/camera_pose", "float64", s.camera_pose.data(), s.camera_pose.size() * 8);
    expect("states/ball_position", "float64", s.ball_position.data(), s.ball_position.size() * 8);
    expect("states/command", "float64", s.command.data(), s.command.size() * 8);
    expect("states/time", "float64", s.time.data(), s.time.size() * 8);
    EXPECT_EQ(seen["datasets"]["data/" + name + "/obs/current_image"]["shape"],
              nlohmann::json::array({d.num_samples, 32, 32, 3}));
  }
  EXPECT_EQ(seen["attrs"]["total"], total);
  EXPECT_EQ(seen["datasets"].size(), kDemos * 9);

  const auto valid = choose_valid_demos(kDemos, config_.valid_fraction, config_.split_seed);
  std::vector<std::string> valid_names;
  std::vector<std::string> train_names;
  for (std::size_t i = 0; i < kDemos; ++i) {
    (std::find(valid.begin(), valid.end(), i) != valid.end() ? valid_names : train_names)
        .push_back("demo_" + std::to_string(i));
  }
  EXPECT_EQ(seen["masks"]["train"].get<std::vector<std::string>>(), train_names);
  EXPECT_EQ(seen["masks"]["valid"].get<std::vector<std::string>>(), valid_names);
}

}  // namespace
}  // namespace seegrasp::dataset
