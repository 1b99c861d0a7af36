#pragma once
// The one error type of natlab. Libraries throw it; only the natlab tool prints and exits.
// Messages are short and lowercase and carry their context: "file.bvh:12: expected 6 values".
#include <stdexcept>
#include <string>

namespace natlab {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "path:line: message" — the form every parser uses so editors can jump to the spot.
inline Error error_at(const std::string& file, long line, const std::string& message) {
  return Error(file + ":" + std::to_string(line) + ": " + message);
}

}  // namespace natlab
