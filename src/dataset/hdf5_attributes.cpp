#include "hdf5_attributes.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

namespace seegrasp::dataset::detail {

Hid open_attribute(hid_t object, const char* name, const Where& where) {
  const htri_t exists = H5Aexists(object, name);
  if (exists < 0) throw_hdf5(Fault::Format, where.file, where.object, "cannot list attributes");
  if (exists == 0) throw_format(where, std::string("has no attribute ") + name);
  return Hid(check_id(H5Aopen(object, name, H5P_DEFAULT), Fault::Format, where,
                      std::string("cannot open attribute ") + name));
}

// Element count of an attribute, requiring a scalar or a 1-D array.
std::uint64_t attribute_count(hid_t attr, const char* name, const Where& where) {
  Hid space(check_id(H5Aget_space(attr), Fault::Format, where, "cannot read an attribute"));
  const std::vector<hsize_t> dims = detail::dataspace_dims(space.get(), where);
  if (dims.size() > 1) {
    throw_format(where, std::string("attribute ") + name + " has shape " + describe_dims(dims) +
                            ", expected a scalar or a 1-D array");
  }
  return dims.empty() ? 1 : dims[0];
}

H5T_class_t attribute_class(hid_t attr, const Where& where, std::string* description) {
  Hid type(check_id(H5Aget_type(attr), Fault::Format, where, "cannot read an attribute type"));
  if (description != nullptr) *description = describe_type(type.get());
  return H5Tget_class(type.get());
}

std::int64_t read_int_attribute(hid_t object, const char* name, const Where& where) {
  Hid attr = open_attribute(object, name, where);
  std::string found;
  if (attribute_class(attr.get(), where, &found) != H5T_INTEGER) {
    throw_format(where,
                 std::string("attribute ") + name + " is " + found + ", expected an integer");
  }
  const std::uint64_t count = attribute_count(attr.get(), name, where);
  if (count != 1) {
    throw_format(where, std::string("attribute ") + name + " has " + std::to_string(count) +
                            " values, expected 1");
  }
  std::int64_t value = 0;
  check_rc(H5Aread(attr.get(), H5T_NATIVE_INT64, &value), Fault::Format, where,
           std::string("cannot read attribute ") + name);
  return value;
}

std::vector<double> read_float_attribute(hid_t object, const char* name, std::size_t count,
                                         const Where& where) {
  Hid attr = open_attribute(object, name, where);
  std::string found;
  const H5T_class_t cls = attribute_class(attr.get(), where, &found);
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) {
    throw_format(where, std::string("attribute ") + name + " is " + found + ", expected numbers");
  }
  const std::uint64_t n = attribute_count(attr.get(), name, where);
  if (n != count) {
    throw_format(where, std::string("attribute ") + name + " has " + std::to_string(n) +
                            " values, expected " + std::to_string(count));
  }
  std::vector<double> values(count);
  check_rc(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, values.data()), Fault::Format, where,
           std::string("cannot read attribute ") + name);
  for (std::size_t i = 0; i < count; ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream out;
      out << "attribute " << name << "[" << i << "] = " << values[i]
          << ", expected a finite number";
      throw_format(where, out.str());
    }
  }
  return values;
}

std::vector<std::string> read_strings_impl(hid_t file_type, hid_t space, std::uint64_t count,
                                           std::size_t max_bytes, const Where& where,
                                           std::string_view what,
                                           const std::function<herr_t(hid_t, void*)>& read) {
  const htri_t variable = H5Tis_variable_str(file_type);
  check_rc(variable, Fault::Format, where, "cannot read a string type");
  Hid mem(check_id(H5Tcopy(H5T_C_S1), Fault::Format, where, "cannot make a string type"));
  check_rc(H5Tset_cset(mem.get(), H5Tget_cset(file_type)), Fault::Format, where, "string type");
  std::vector<std::string> out;
  if (variable > 0) {
    // One pointer per string, filled by libhdf5 and given back to it below.
    std::uint64_t pointer_bytes = 0;
    if (mul_overflows(count, sizeof(char*), pointer_bytes) || pointer_bytes > max_bytes) {
      throw_format(where, std::string(what) + ": " + std::to_string(count) +
                              " strings exceed the limit of " + std::to_string(max_bytes) +
                              " bytes");
    }
    check_rc(H5Tset_size(mem.get(), H5T_VARIABLE), Fault::Format, where, "string type");
    std::vector<char*> pointers(static_cast<std::size_t>(count), nullptr);
    check_rc(read(mem.get(), pointers.data()), Fault::Format, where,
             std::string("cannot read ") + std::string(what));
    std::size_t total = 0;
    bool too_long = false;
    for (const char* p : pointers) {
      total += p != nullptr ? std::strlen(p) : 0;
      too_long = too_long || total > max_bytes;
      if (!too_long) out.emplace_back(p != nullptr ? p : "");
    }
    H5Dvlen_reclaim(mem.get(), space, H5P_DEFAULT, pointers.data());
    if (too_long) {
      throw_format(where, std::string(what) + ": " + std::to_string(count) +
                              " strings exceed the limit of " + std::to_string(max_bytes) +
                              " bytes");
    }
    return out;
  }
  const std::size_t width = H5Tget_size(file_type);
  std::uint64_t bytes = 0;
  if (width == 0 || mul_overflows(count, width, bytes) || bytes > max_bytes) {
    throw_format(where, std::string(what) + ": " + std::to_string(count) + " strings of " +
                            std::to_string(width) + " bytes exceed the limit of " +
                            std::to_string(max_bytes) + " bytes");
  }
  check_rc(H5Tset_size(mem.get(), width), Fault::Format, where, "string type");
  const H5T_str_t pad = H5Tget_strpad(file_type);
  check_rc(H5Tset_strpad(mem.get(), pad), Fault::Format, where, "string type");
  std::vector<char> buffer(static_cast<std::size_t>(bytes));
  check_rc(read(mem.get(), buffer.data()), Fault::Format, where,
           std::string("cannot read ") + std::string(what));
  for (std::uint64_t i = 0; i < count; ++i) {
    const char* begin = buffer.data() + i * width;
    std::size_t length = 0;
    while (length < width && begin[length] != '\0') ++length;
    if (pad == H5T_STR_SPACEPAD) {
      while (length > 0 && begin[length - 1] == ' ') --length;
    }
    out.emplace_back(begin, length);
  }
  return out;
}

std::vector<std::string> read_string_attribute(hid_t object, const char* name,
                                               std::size_t max_bytes, const Where& where) {
  Hid attr = open_attribute(object, name, where);
  Hid type(check_id(H5Aget_type(attr.get()), Fault::Format, where, "cannot read an attribute"));
  if (H5Tget_class(type.get()) != H5T_STRING) {
    throw_format(where, std::string("attribute ") + name + " is " + describe_type(type.get()) +
                            ", expected a string");
  }
  const std::uint64_t count = attribute_count(attr.get(), name, where);
  Hid space(check_id(H5Aget_space(attr.get()), Fault::Format, where, "cannot read an attribute"));
  return read_strings(type.get(), space.get(), count, max_bytes, where,
                      std::string("attribute ") + name,
                      [&](hid_t mem, void* buffer) { return H5Aread(attr.get(), mem, buffer); });
}

std::string read_one_string_attribute(hid_t object, const char* name, std::size_t max_bytes,
                                      const Where& where) {
  std::vector<std::string> values = read_string_attribute(object, name, max_bytes, where);
  if (values.size() != 1) {
    throw_format(where, std::string("attribute ") + name + " holds " +
                            std::to_string(values.size()) + " strings, expected 1");
  }
  return std::move(values[0]);
}

void write_attribute(hid_t object, const char* name, hid_t file_type, hid_t mem_type,
                     const std::vector<hsize_t>& dims, const void* data, const Where& where) {
  const std::string what = std::string("cannot write attribute ") + name;
  Hid space = dims.empty() ? Hid(check_id(H5Screate(H5S_SCALAR), Fault::File, where, what))
                           : simple_space(dims, where);
  Hid attr(check_id(H5Acreate2(object, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT),
                    Fault::File, where, what));
  check_rc(H5Awrite(attr.get(), mem_type, data), Fault::File, where, what);
}

void write_attribute_i64(hid_t object, const char* name, std::int64_t value, const Where& where) {
  write_attribute(object, name, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, &value, where);
}

void write_attribute_f64(hid_t object, const char* name, const std::vector<double>& values,
                         bool scalar, const Where& where) {
  write_attribute(object, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                  scalar ? std::vector<hsize_t>{} : std::vector<hsize_t>{values.size()},
                  values.data(), where);
}

// Fixed-length, NUL-padded UTF-8 strings. Not variable-length ones (what h5py writes for a str),
// although the reader takes both: those live in HDF5's global heap, whose parser in libhdf5 1.10
// crashes and hangs on corrupt files (found by fuzzing), so our own files never need it. h5py
// reads these as bytes (numpy.bytes_); .decode() gives the str.
void write_attribute_strings(hid_t object, const char* name, const std::vector<std::string>& values,
                             bool scalar, const Where& where) {
  const std::string what = std::string("cannot write attribute ") + name;
  std::size_t width = 1;
  for (const auto& v : values) width = std::max(width, v.size());
  std::vector<char> buffer(values.size() * width, '\0');
  for (std::size_t i = 0; i < values.size(); ++i) {
    std::copy(values[i].begin(), values[i].end(), buffer.begin() + static_cast<long>(i * width));
  }
  Hid type(check_id(H5Tcopy(H5T_C_S1), Fault::File, where, what));
  check_rc(H5Tset_size(type.get(), width), Fault::File, where, what);
  check_rc(H5Tset_strpad(type.get(), H5T_STR_NULLPAD), Fault::File, where, what);
  check_rc(H5Tset_cset(type.get(), H5T_CSET_UTF8), Fault::File, where, what);
  write_attribute(object, name, type.get(), type.get(),
                  scalar ? std::vector<hsize_t>{} : std::vector<hsize_t>{values.size()},
                  buffer.data(), where);
}

}  // namespace seegrasp::dataset::detail
