#pragma once
// The library's exception tree: one root, so that a caller needs one catch clause for anything
// seegrasp refuses. Every public function documents what it throws; messages name the file, the
// field and the expected value, so a user can fix the input without a debugger.
//
//   std::runtime_error
//     seegrasp::Error          anything the library refuses
//       seegrasp::FileError    a file cannot be opened, read, written or renamed
//       seegrasp::FormatError  a file's contents are malformed (truncated, wrong shape, NaN, ...)
//       seegrasp::ConfigError  a configuration field or argument is out of its allowed range
//
// C++17.
#include <stdexcept>
#include <string>

namespace seegrasp {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class FileError : public Error {
 public:
  using Error::Error;
};

class FormatError : public Error {
 public:
  using Error::Error;
};

class ConfigError : public Error {
 public:
  using Error::Error;
};

}  // namespace seegrasp
