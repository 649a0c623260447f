#pragma once
// A C++ configuration struct as a Python class: keyword construction (unknown keywords are a
// TypeError), one read-write attribute per field, repr, ==, to_dict(), replace(**changes), and
// the struct's own validate() (raising seegrasp.ConfigError, a ValueError, with its message).
//
//   ConfigClass<control::ControllerConfig>(m, "ControllerConfig", "...")
//       .field("max_speed", &control::ControllerConfig::max_speed, "m/s, > 0: ...")
//       .finish();
//
// Enumerations are given as their names ("f32"), with the struct's own parse function, so that a
// misspelt name is refused with the C++ message.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace seegrasp::python {

template <typename T>
class ConfigClass {
 public:
  ConfigClass(pybind11::module_& m, const char* name, const char* doc)
      : name_(name), cls_(m, name, doc), fields_(std::make_shared<std::vector<Field>>()) {}

  // A plain field (a number, a bool, a path). A path is a str in Python (an empty path stays "",
  // where pathlib would make it "."), set from a str or any os.PathLike.
  template <typename V>
  ConfigClass& field(const char* name, V T::*member, const char* doc) {
    if constexpr (std::is_same_v<V, std::filesystem::path>) {
      auto get = [member](const T& t) { return (t.*member).string(); };
      auto set = [member](T& t, pybind11::handle v) {
        t.*member = pybind11::module_::import("os").attr("fspath")(v).template cast<std::string>();
      };
      fields_->push_back({name, [get](const T& t) { return pybind11::cast(get(t)); }, set});
      cls_.def_property(
          name, get, [set](T& t, const pybind11::object& v) { set(t, v); }, doc);
    } else {
      fields_->push_back({name, [member](const T& t) { return pybind11::cast(t.*member); },
                          [member](T& t, pybind11::handle v) { t.*member = v.cast<V>(); }});
      cls_.def_readwrite(name, member, doc);
    }
    return *this;
  }

  // An enumeration as its name: `name_of(value)` and `parse(text, where)`.
  template <typename E, typename Name, typename Parse>
  ConfigClass& enum_field(const char* name, E T::*member, Name name_of, Parse parse,
                          const char* doc) {
    const std::string where = name_ + "." + name;
    auto get = [member, name_of](const T& t) { return std::string(name_of(t.*member)); };
    auto set = [member, parse, where](T& t, const std::string& text) {
      t.*member = parse(text, where);
    };
    fields_->push_back({name, [get](const T& t) { return pybind11::cast(get(t)); },
                        [set](T& t, pybind11::handle v) { set(t, v.cast<std::string>()); }});
    cls_.def_property(name, get, set, doc);
    return *this;
  }

  pybind11::class_<T>& finish() {
    auto fields = fields_;
    const std::string cls_name = name_;
    auto apply = [fields, cls_name](T& t, const pybind11::kwargs& kwargs) {
      for (const auto& [key, value] : kwargs) {
        const std::string k = pybind11::str(key);
        const Field* f = find(*fields, k);
        if (f == nullptr) {
          throw pybind11::type_error(cls_name + "() got an unexpected keyword argument '" + k +
                                     "'");
        }
        f->set(t, value);
      }
    };
    cls_.def(pybind11::init([apply](const pybind11::kwargs& kwargs) {
      T t;
      apply(t, kwargs);
      return t;
    }));
    cls_.def(
        "replace",
        [apply](const T& self, const pybind11::kwargs& kwargs) {
          T t = self;
          apply(t, kwargs);
          return t;
        },
        "A copy with the given fields changed.");
    cls_.def("validate", &T::validate,
             "Raises seegrasp.ConfigError (a ValueError) naming the field, its value and the "
             "allowed range.");
    cls_.def("to_dict", [fields](const T& t) {
      pybind11::dict d;
      for (const Field& f : *fields) d[pybind11::str(f.name)] = f.get(t);
      return d;
    });
    cls_.def("__eq__", [fields](const T& a, const T& b) {
      for (const Field& f : *fields) {
        if (!f.get(a).equal(f.get(b))) return false;
      }
      return true;
    });
    cls_.def("__repr__", [fields, cls_name](const T& t) {
      std::string out = cls_name + "(";
      for (std::size_t i = 0; i < fields->size(); ++i) {
        const Field& f = (*fields)[i];
        out += (i ? ", " : "") + std::string(f.name) + "=" + std::string(pybind11::repr(f.get(t)));
      }
      return out + ")";
    });
    cls_.def(pybind11::pickle(
        [fields](const T& t) {
          pybind11::dict d;
          for (const Field& f : *fields) d[pybind11::str(f.name)] = f.get(t);
          return d;
        },
        [apply](const pybind11::dict& d) {
          T t;
          apply(t, pybind11::kwargs(d));
          return t;
        }));
    return cls_;
  }

 private:
  struct Field {
    const char* name;
    std::function<pybind11::object(const T&)> get;
    std::function<void(T&, pybind11::handle)> set;
  };
  static const Field* find(const std::vector<Field>& fields, std::string_view name) {
    for (const Field& f : fields) {
      if (name == f.name) return &f;
    }
    return nullptr;
  }

  std::string name_;
  pybind11::class_<T> cls_;
  std::shared_ptr<std::vector<Field>> fields_;
};

}  // namespace seegrasp::python
