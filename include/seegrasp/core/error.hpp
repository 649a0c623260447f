#pragma once
// The library's exception tree. Every public function documents what it throws; messages name
// the file, the field and the expected value, so a user can fix the input without a debugger.
//
//   std::runtime_error
//     seegrasp::Error          anything the library refuses at run time
//       seegrasp::FileError    a file cannot be opened, read, written or renamed
//       seegrasp::FormatError  a file's contents are malformed (truncated, wrong shape, NaN, ...)
//   std::invalid_argument
//     seegrasp::ConfigError    a configuration field or argument is out of its allowed range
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

class ConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace seegrasp
