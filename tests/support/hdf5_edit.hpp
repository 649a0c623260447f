#pragma once
// Test helpers that edit a dataset file with the HDF5 C API, to build the malformed files the
// reader must refuse. Called only while no Reader or Writer is working in another thread.
#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace seegrasp::dataset::testing {

inline void edit_file(const std::filesystem::path& path, const std::function<void(hid_t)>& edit) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0) << path;
  edit(file);
  ASSERT_GE(H5Fclose(file), 0);
}

// Replaces (or creates) dataset `name` with `type` and `dims`, filled from `data` if non-null.
// `dcpl` defaults to contiguous.
inline void replace_dataset(hid_t file, const std::string& name, hid_t type,
                            const std::vector<hsize_t>& dims, const void* data,
                            hid_t dcpl = H5P_DEFAULT) {
  if (H5Lexists(file, name.c_str(), H5P_DEFAULT) > 0) {
    ASSERT_GE(H5Ldelete(file, name.c_str(), H5P_DEFAULT), 0) << name;
  }
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t ds = H5Dcreate2(file, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  ASSERT_GE(ds, 0) << name;
  if (data != nullptr) {
    ASSERT_GE(H5Dwrite(ds, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), 0) << name;
  }
  H5Dclose(ds);
  H5Sclose(space);
}

inline void set_int_attribute(hid_t file, const std::string& object, const char* name,
                              std::int64_t value) {
  if (H5Aexists_by_name(file, object.c_str(), name, H5P_DEFAULT) > 0) {
    H5Adelete_by_name(file, object.c_str(), name, H5P_DEFAULT);
  }
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate_by_name(file, object.c_str(), name, H5T_STD_I64LE, space,
                                       H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(attr, 0);
  H5Awrite(attr, H5T_NATIVE_INT64, &value);
  H5Aclose(attr);
  H5Sclose(space);
}

inline void set_doubles_attribute(hid_t file, const std::string& object, const char* name,
                                  const std::vector<double>& values) {
  H5Adelete_by_name(file, object.c_str(), name, H5P_DEFAULT);
  const hsize_t n = values.size();
  const hid_t space = H5Screate_simple(1, &n, nullptr);
  const hid_t attr = H5Acreate_by_name(file, object.c_str(), name, H5T_IEEE_F64LE, space,
                                       H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(attr, 0);
  H5Awrite(attr, H5T_NATIVE_DOUBLE, values.data());
  H5Aclose(attr);
  H5Sclose(space);
}

// A fixed-length string attribute, as the writer stores them; `variable` makes it a
// variable-length one (what h5py writes for a str).
inline void set_string_attribute(hid_t file, const std::string& object, const char* name,
                                 const std::string& value, bool variable = false) {
  H5Adelete_by_name(file, object.c_str(), name, H5P_DEFAULT);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, variable ? H5T_VARIABLE : std::max<std::size_t>(1, value.size()));
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate_by_name(file, object.c_str(), name, type, space, H5P_DEFAULT,
                                       H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(attr, 0);
  const char* p = value.c_str();
  if (variable) {
    H5Awrite(attr, type, &p);
  } else {
    std::string padded = value;
    padded.resize(std::max<std::size_t>(1, value.size()), '\0');
    H5Awrite(attr, type, padded.data());
  }
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

// Writes fixed-length strings as dataset `name` (like robomimic's masks); `variable`:
// variable-length ones (what h5py writes for a list of str).
inline void replace_names(hid_t file, const std::string& name,
                          const std::vector<std::string>& names, bool variable = false) {
  if (variable) {
    std::vector<const char*> pointers;
    for (const auto& s : names) pointers.push_back(s.c_str());
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    replace_dataset(file, name, type, {names.size()}, pointers.data());
    H5Tclose(type);
    return;
  }
  std::size_t width = 1;
  for (const auto& s : names) width = std::max(width, s.size());
  std::vector<char> buffer(names.size() * width, '\0');
  for (std::size_t i = 0; i < names.size(); ++i)
    std::copy(names[i].begin(), names[i].end(), buffer.begin() + i * width);
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, width);
  replace_dataset(file, name, type, {names.size()}, names.empty() ? nullptr : buffer.data());
  H5Tclose(type);
}

}  // namespace seegrasp::dataset::testing
