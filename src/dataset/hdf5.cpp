#include "hdf5.hpp"

#include <limits>
#include <sstream>

#include "seegrasp/core/error.hpp"
#include "seegrasp/core/untrusted_text.hpp"

namespace seegrasp::dataset::detail {
namespace {

std::mutex& hdf5_mutex() {
  static std::mutex mutex;
  return mutex;
}

herr_t collect_error(unsigned /*n*/, const H5E_error2_t* err, void* data) {
  auto* messages = static_cast<std::vector<std::string>*>(data);
  try {
    if (err->desc != nullptr && err->desc[0] != '\0') messages->emplace_back(err->desc);
  } catch (...) {
    return -1;  // never let an exception cross HDF5's C frames
  }
  return 0;
}

herr_t collect_link(hid_t /*group*/, const char* name, const H5L_info_t* /*info*/, void* data) {
  auto* names = static_cast<std::vector<std::string>*>(data);
  try {
    names->emplace_back(name);
  } catch (...) {
    return -1;  // no exception may cross HDF5's C frames
  }
  return 0;
}

}  // namespace

std::unique_lock<std::mutex> lock_hdf5() {
  std::unique_lock<std::mutex> lock(hdf5_mutex());
  static bool initialised = false;  // guarded by the lock
  if (!initialised) {
    H5open();
    // HDF5 prints its error stack to stderr by default; our exceptions carry it instead.
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    initialised = true;
  }
  return lock;
}

void Hid::reset() {
  if (id_ >= 0) {
    H5Idec_ref(id_);
    id_ = H5I_INVALID_HID;
  }
}

herr_t Hid::close_file() {
  const herr_t rc = H5Fclose(id_);
  id_ = H5I_INVALID_HID;
  return rc;
}

std::string take_hdf5_errors() {
  std::vector<std::string> messages;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_DOWNWARD, collect_error, &messages);
  H5Eclear2(H5E_DEFAULT);
  // The outer entries repeat the API call ("can't open dataset"); the innermost say why
  // ("truncated file: eof = ...", "inflate() failed"). Keep the last three, deduplicated.
  std::vector<std::string> kept;
  for (auto it = messages.rbegin(); it != messages.rend() && kept.size() < 3; ++it) {
    bool seen = false;
    for (const auto& k : kept) seen = seen || k == *it;
    if (!seen) kept.push_back(*it);
  }
  std::string text;
  for (auto it = kept.rbegin(); it != kept.rend(); ++it) {
    if (!text.empty()) text += "; ";
    text += *it;
  }
  return text;
}

void throw_hdf5(Fault fault, std::string_view file, std::string_view object,
                std::string_view what) {
  std::string message(file);
  if (!object.empty()) message += std::string(": ") + std::string(object);
  message += std::string(": ") + std::string(what);
  const std::string why = take_hdf5_errors();
  if (!why.empty()) message += " (HDF5: " + why + ")";
  if (fault == Fault::File) throw FileError(message);
  throw FormatError(message);
}

void throw_format(const Where& where, std::string_view what) {
  std::string message(where.file);
  if (!where.object.empty()) message += std::string(": ") + std::string(where.object);
  message += std::string(": ") + std::string(what);
  throw FormatError(message);
}

std::string describe_type(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  switch (cls) {
    case H5T_INTEGER:
      return std::string(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") +
             std::to_string(size * 8);
    case H5T_FLOAT:
      return "float" + std::to_string(size * 8);
    case H5T_STRING:
      return H5Tis_variable_str(type) > 0 ? "variable-length string"
                                          : "string of " + std::to_string(size) + " bytes";
    case H5T_COMPOUND:
      return "compound";
    case H5T_ENUM:
      return "enum";
    case H5T_ARRAY:
      return "array";
    case H5T_VLEN:
      return "variable-length sequence";
    case H5T_OPAQUE:
      return "opaque";
    case H5T_REFERENCE:
      return "reference";
    case H5T_BITFIELD:
      return "bitfield";
    case H5T_TIME:
      return "time";
    default:
      return "unknown type";
  }
}

std::string describe_dims(const std::vector<hsize_t>& dims) {
  std::ostringstream out;
  out << "(";
  for (std::size_t i = 0; i < dims.size(); ++i) out << (i ? ", " : "") << dims[i];
  out << ")";
  return out.str();
}

std::vector<hsize_t> dataspace_dims(hid_t space, const Where& where) {
  const H5S_class_t cls = H5Sget_simple_extent_type(space);
  if (cls == H5S_SCALAR) return {};
  if (cls != H5S_SIMPLE) {
    throw_format(where, "expected an array, found an empty (null) dataspace");
  }
  const int rank = check_rc(H5Sget_simple_extent_ndims(space), Fault::Format, where,
                            "cannot read the dataspace");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  check_rc(H5Sget_simple_extent_dims(space, dims.data(), nullptr), Fault::Format, where,
           "cannot read the dataspace");
  return dims;
}

bool mul_overflows(std::uint64_t a, std::uint64_t b, std::uint64_t& out) {
  if (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) return true;
  out = a * b;
  return false;
}

std::uint64_t element_count(const std::vector<hsize_t>& dims, const Where& where) {
  std::uint64_t n = 1;
  for (const hsize_t d : dims) {
    if (mul_overflows(n, d, n)) throw_format(where, "claims " + describe_dims(dims) + " elements");
  }
  return n;
}

Hid simple_space(const std::vector<hsize_t>& dims, const Where& where) {
  return Hid(check_id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                      Fault::File, where, "cannot create a dataspace"));
}

std::vector<std::string> list_links(hid_t group, std::uint64_t max_links, const Where& where) {
  H5G_info_t info{};
  check_rc(H5Gget_info(group, &info), Fault::Format, where, "cannot list the group");
  if (info.nlinks > max_links) {
    throw_format(where, "holds " + std::to_string(info.nlinks) +
                            " objects, more than the limit of " + std::to_string(max_links));
  }
  std::vector<std::string> names;
  names.reserve(static_cast<std::size_t>(info.nlinks));
  hsize_t position = 0;
  check_rc(H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &position, collect_link, &names),
           Fault::Format, where, "cannot list the group");
  return names;
}

bool link_exists(hid_t group, std::string_view relative, const Where& where) {
  // H5Lexists fails (rather than answering no) when an intermediate group is missing, so test
  // the path one component at a time.
  std::size_t slash = 0;
  while (true) {
    slash = relative.find('/', slash);
    const std::string prefix(relative.substr(0, slash));
    const htri_t exists = H5Lexists(group, prefix.c_str(), H5P_DEFAULT);
    if (exists < 0) throw_hdf5(Fault::Format, where.file, where.object, "cannot look up");
    if (exists == 0) return false;
    require_hard_link(group, prefix, where);
    if (slash == std::string_view::npos) return true;
    ++slash;
  }
}

namespace {

// What a soft or external link points at, for the message (bounded: a hostile file may claim a
// long value).
std::string link_target(hid_t loc, const std::string& name, const H5L_info_t& info) {
  constexpr std::size_t kMaxValue = 4096;
  if (info.u.val_size == 0 || info.u.val_size > kMaxValue) return "?";
  std::vector<char> value(info.u.val_size + 1, 0);
  if (H5Lget_val(loc, name.c_str(), value.data(), value.size(), H5P_DEFAULT) < 0) {
    H5Eclear2(H5E_DEFAULT);
    return "?";
  }
  if (info.type == H5L_TYPE_EXTERNAL) {
    unsigned flags = 0;
    const char* file = nullptr;
    const char* object = nullptr;
    if (H5Lunpack_elink_val(value.data(), info.u.val_size, &flags, &file, &object) < 0) {
      H5Eclear2(H5E_DEFAULT);
      return "?";
    }
    return quoted_for_message(std::string(file != nullptr ? file : "") + ":" +
                              (object != nullptr ? object : ""));
  }
  return quoted_for_message(std::string_view(value.data(), info.u.val_size - 1));
}

}  // namespace

void require_hard_link(hid_t loc, const std::string& name, const Where& where) {
  H5L_info_t info{};
  if (H5Lget_info(loc, name.c_str(), &info, H5P_DEFAULT) < 0) {
    throw_hdf5(Fault::Format, where.file, where.object, "cannot read the link " + name);
  }
  if (info.type == H5L_TYPE_HARD) return;
  const std::string kind = info.type == H5L_TYPE_SOFT       ? "a soft link to "
                           : info.type == H5L_TYPE_EXTERNAL ? "an external link to "
                                                            : "a user-defined link";
  const std::string target =
      info.type == H5L_TYPE_SOFT || info.type == H5L_TYPE_EXTERNAL ? link_target(loc, name, info)
                                                                   : "";
  throw_format(where, quoted_for_message(name) + " is " + kind + target +
                          ", not data of this file: refused (a dataset must hold its own data; "
                          "copy the linked objects into the file)");
}

void ObjectRegistry::add(hid_t object, const Where& where) {
  H5O_info_t info{};
  if (H5Oget_info2(object, &info, H5O_INFO_BASIC) < 0) {
    throw_hdf5(Fault::Format, where.file, where.object, "cannot read the object header");
  }
  if (info.rc != 1) {
    throw_format(where, "is one object under " + std::to_string(info.rc) +
                            " names (hard links): refused (every demonstration and dataset must "
                            "hold data of its own)");
  }
  for (const auto& [address, path] : seen_) {
    if (address == info.addr) {
      throw_format(where, "is the same object as " + path +
                              ": refused (every demonstration and dataset must hold data of its "
                              "own)");
    }
  }
  seen_.emplace_back(info.addr, std::string(where.object));
}

}  // namespace seegrasp::dataset::detail
