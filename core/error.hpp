#pragma once
// The one error type of natlab. Libraries throw it; only the natlab tool prints and exits.
// Messages are short and lowercase and carry their context: "file.bvh:12: expected 6 values".
#include <stdexcept>
#include <string>
#include <utility>

namespace natlab {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// An impossible value of one field of an options struct, thrown by its validate(): the field is
// named as the protocol file names it ("bone_width"), so a file reader can add file and line
// (core/toml_section.hpp) and a command-line caller can name its option.
class FieldError : public Error {
 public:
  FieldError(std::string field, std::string message)
      : Error(field + ": " + message), field_(std::move(field)), message_(std::move(message)) {}
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  std::string field_, message_;
};

// "path:line: message" — the form every parser uses so editors can jump to the spot.
inline Error error_at(const std::string& file, long line, const std::string& message) {
  return Error(file + ":" + std::to_string(line) + ": " + message);
}

}  // namespace natlab
