// Files that are well-formed HDF5 and pass as a dataset unless the reader looks at how their data
// are held: links that make one object appear twice or bring in another file's data, virtual
// datasets and external raw storage (read as fill values where their source is missing), states
// that are not finite or run backwards, an env_args nested a million levels deep, and paths that
// are not regular files. Each is refused at open, with a message naming the object, through the
// checker process as in the caller (the same message both ways).
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "hdf5_edit.hpp"
#include "seegrasp/core/error.hpp"
#include "seegrasp/dataset/reader.hpp"
#include "synthetic_dataset.hpp"

namespace seegrasp::dataset {
namespace {
namespace fs = std::filesystem;
using testing::edit_file;
using testing::small_config;
using testing::TempDir;
using testing::write_dataset;

class HostileStructure : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_.path() / "d.h5";
    write_dataset(path_, small_config(8, 1), 3, 4);
  }

  // Refused in this process and through the checker with the same FormatError, whose message
  // names the file and holds every fragment.
  void expect_refused(const std::vector<std::string>& fragments) const {
    std::string direct;
    std::string checked;
    try {
      const Reader reader(path_, {.isolate = false});
      ADD_FAILURE() << "accepted without the checker";
    } catch (const FormatError& e) {
      direct = e.what();
    }
    try {
      const Reader reader(path_);
      ADD_FAILURE() << "accepted with the checker";
    } catch (const FormatError& e) {
      checked = e.what();
    }
    EXPECT_EQ(direct, checked);
    if (std::getenv("SEEGRASP_SHOW_MESSAGES") != nullptr) std::printf("  %s\n", direct.c_str());
    EXPECT_NE(direct.find(path_.string()), std::string::npos) << direct;
    for (const std::string& f : fragments) {
      EXPECT_NE(direct.find(f), std::string::npos) << "[" << f << "] not in: " << direct;
    }
  }

  // Replaces `object` (a path from the root) by a link made by `link`.
  void replace_with_link(const std::string& object,
                         const std::function<herr_t(hid_t, const char*)>& link) const {
    edit_file(path_, [&](hid_t f) {
      ASSERT_GE(H5Ldelete(f, object.c_str(), H5P_DEFAULT), 0) << object;
      ASSERT_GE(link(f, object.c_str()), 0) << object;
    });
  }

  // Replaces dataset `object` by one of the same shape and `type` made with the creation
  // properties `configure` sets.
  void recreate(const std::string& object, hid_t type,
                const std::function<void(hid_t dcpl, hid_t space)>& configure) const {
    edit_file(path_, [&](hid_t f) {
      const hid_t old = H5Dopen2(f, object.c_str(), H5P_DEFAULT);
      const hid_t space = H5Dget_space(old);
      H5Dclose(old);
      ASSERT_GE(H5Ldelete(f, object.c_str(), H5P_DEFAULT), 0);
      const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
      configure(dcpl, space);
      const hid_t ds = H5Dcreate2(f, object.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
      ASSERT_GE(ds, 0) << object;
      H5Dclose(ds);
      H5Pclose(dcpl);
      H5Sclose(space);
    });
  }

  TempDir dir_;
  fs::path path_;
};

TEST_F(HostileStructure, RefusesADemoThatIsASoftLinkToAnother) {
  replace_with_link("/data/demo_2", [](hid_t f, const char* name) {
    return H5Lcreate_soft("/data/demo_0", f, name, H5P_DEFAULT, H5P_DEFAULT);
  });
  expect_refused({"/data/demo_2", "\"demo_2\" is a soft link to \"/data/demo_0\"", "refused"});
}

TEST_F(HostileStructure, RefusesLabelsSoftLinkedFromAnotherDemo) {
  replace_with_link("/data/demo_1/actions", [](hid_t f, const char* name) {
    return H5Lcreate_soft("/data/demo_0/actions", f, name, H5P_DEFAULT, H5P_DEFAULT);
  });
  expect_refused({"/data/demo_1/actions", "is a soft link to \"/data/demo_0/actions\""});
}

TEST_F(HostileStructure, RefusesADemoThatIsAHardLinkToAnother) {
  replace_with_link("/data/demo_2", [](hid_t f, const char* name) {
    return H5Lcreate_hard(f, "/data/demo_0", f, name, H5P_DEFAULT, H5P_DEFAULT);
  });
  expect_refused({"/data/demo_0", "one object under 2 names (hard links)"});
}

TEST_F(HostileStructure, RefusesImagesHardLinkedFromAnotherDemo) {
  replace_with_link("/data/demo_1/obs/current_image", [](hid_t f, const char* name) {
    return H5Lcreate_hard(f, "/data/demo_0/obs/current_image", f, name, H5P_DEFAULT, H5P_DEFAULT);
  });
  expect_refused({"/obs/current_image", "one object under 2 names (hard links)"});
}

TEST_F(HostileStructure, RefusesAnExternalLinkIntoAnotherFile) {
  const fs::path other = dir_.path() / "other.h5";
  write_dataset(other, small_config(8, 1), 3, 4);
  replace_with_link("/data/demo_1/actions", [&](hid_t f, const char* name) {
    return H5Lcreate_external(other.c_str(), "/data/demo_0/actions", f, name, H5P_DEFAULT,
                              H5P_DEFAULT);
  });
  expect_refused({"/data/demo_1/actions", "is an external link to \"" + other.string() +
                                              ":/data/demo_0/actions\""});
  // The same for a whole demo.
  write_dataset(path_, small_config(8, 1), 3, 4);
  replace_with_link("/data/demo_0", [&](hid_t f, const char* name) {
    return H5Lcreate_external(other.c_str(), "/data/demo_0", f, name, H5P_DEFAULT, H5P_DEFAULT);
  });
  expect_refused({"/data/demo_0", "is an external link to"});
}

// A virtual dataset onto a file that is not there reads as its fill value: every label 0.25.
TEST_F(HostileStructure, RefusesVirtualLabelsOntoAMissingFile) {
  recreate("/data/demo_1/actions", H5T_IEEE_F32LE, [](hid_t dcpl, hid_t space) {
    const float fill = 0.25f;
    H5Pset_fill_value(dcpl, H5T_NATIVE_FLOAT, &fill);
    ASSERT_GE(H5Pset_virtual(dcpl, space, "missing.h5", "/labels", space), 0);
  });
  expect_refused({"/data/demo_1/actions", "is a virtual dataset", "fill values"});
}

// Contiguous data kept in a raw file beside the dataset (H5Pset_external), read as zeros where
// that file is missing.
TEST_F(HostileStructure, RefusesExternalRawStorage) {
  recreate("/data/demo_1/states/time", H5T_IEEE_F64LE, [](hid_t dcpl, hid_t) {
    ASSERT_GE(H5Pset_external(dcpl, "times.raw", 0, H5F_UNLIMITED), 0);
  });
  expect_refused({"/data/demo_1/states/time", "external raw file"});
}

TEST_F(HostileStructure, RefusesStatesThatAreNotFinite) {
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(),
                           std::numeric_limits<double>::infinity()}) {
    write_dataset(path_, small_config(8, 1), 3, 4);
    edit_file(path_, [&](hid_t f) {
      const hid_t ds = H5Dopen2(f, "/data/demo_2/states/joint_positions", H5P_DEFAULT);
      const hid_t space = H5Dget_space(ds);
      const hsize_t start[2] = {3, 5};
      const hsize_t count[2] = {1, 1};
      H5Sselect_hyperslab(space, H5S_SELECT_SET, start, nullptr, count, nullptr);
      const hid_t one = H5Screate_simple(2, count, nullptr);
      ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, one, space, H5P_DEFAULT, &bad), 0);
      H5Sclose(one);
      H5Sclose(space);
      H5Dclose(ds);
    });
    expect_refused({"/data/demo_2", "states/joint_positions[3][5] = ", "expected a finite number"});
  }
}

TEST_F(HostileStructure, RefusesATimeThatRunsBackwards) {
  edit_file(path_, [&](hid_t f) {
    const hid_t ds = H5Dopen2(f, "/data/demo_1/states/time", H5P_DEFAULT);
    const hid_t space = H5Dget_space(ds);
    std::vector<double> time(static_cast<std::size_t>(H5Sget_simple_extent_npoints(space)));
    H5Dread(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, time.data());
    std::swap(time[1], time[2]);
    ASSERT_GE(H5Dwrite(ds, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, time.data()), 0);
    H5Sclose(space);
    H5Dclose(ds);
  });
  expect_refused({"/data/demo_1", "states/time decreases at sample 2"});
}

TEST_F(HostileStructure, RefusesAnEnvArgsNestedAMillionLevelsDeep) {
  std::string deep = "{\"seed\": ";
  deep.append(1'000'000, '[');
  deep += "1";
  deep.append(1'000'000, ']');
  deep += "}";
  edit_file(path_, [&](hid_t f) { testing::set_string_attribute(f, "/data", "env_args", deep); });
  expect_refused({"/data attribute env_args", "JSON nested more than 64 levels deep"});
}

TEST_F(HostileStructure, RefusesPathsThatAreNotRegularFiles) {
  const fs::path fifo = dir_.path() / "f.h5";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  for (const fs::path& p : {fifo, dir_.path(), fs::path("/dev/zero")}) {
    try {
      const Reader reader(p);
      ADD_FAILURE() << p << " accepted";
    } catch (const FileError& e) {
      EXPECT_NE(std::string(e.what()).find(p.string() + ": is a"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("not a regular file: refused"), std::string::npos)
          << e.what();
    }
  }
}

}  // namespace
}  // namespace seegrasp::dataset
