#pragma once
// One reader for natlab's TOML files (protocols, joint maps), so every one of them reports
// problems the same way: "FILE:LINE: KEY: what is wrong".
//
//   TomlFile file = TomlFile::read(path, "protocol");
//   TomlSection render = file.root().table("render").value_or(...);
//   render.integer("width", style.width);              // type checked; absent: left as it is
//   render.validate([&] { style.validate(); });        // the owner states the range, once
//   render.finish();                                   // an unknown key is an error
//
// A reader asks for every key it knows (absent or not), so finish() can name the nearest known
// key for a typo. Ranges of structs another library owns (the renderer's style, the foot lock)
// are stated once, in that struct's validate(), which throws FieldError naming the field; the
// section gives it the line of that key in the file.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace natlab {

class TomlSection;

// A parsed TOML text and the line of every key in it.
class TomlFile {
 public:
  TomlFile(const std::string& text, const std::string& file);  // throws "FILE:LINE: what"
  static TomlFile read(const std::string& path, const std::string& what);  // read_text_file + parse

  TomlSection root() const;
  const std::string& file() const;
  // Line of a dotted key ("stimuli.gen.count"), 0 when the file does not give it.
  long line(const std::string& dotted_key) const;
  const std::map<std::string, long>& lines() const;  // every key the file gives, dotted
  // "FILE:LINE: KEY: " (or "FILE: KEY: " for a key the file does not give), for messages about
  // a value found impossible later, e.g. more Orig stimuli than the dataset has test clips.
  std::string where(const std::string& dotted_key) const;

  struct Impl;

 private:
  std::shared_ptr<const Impl> impl_;
};

// One table of a TomlFile. Getters leave `out` alone when the key is absent and return whether
// it was given; a value of the wrong type or out of the stated range throws.
class TomlSection {
 public:
  TomlSection(std::shared_ptr<const TomlFile::Impl> file, const void* table, std::string prefix);

  bool integer(const std::string& key, int& out);
  bool integer(const std::string& key, int& out, long lo, long hi);
  bool seed(const std::string& key, std::uint64_t& out);  // 0 .. 2^63 - 1
  bool number(const std::string& key, double& out);       // finite; integers accepted
  bool number(const std::string& key, double& out, double lo, double hi, bool open_lo = false);
  bool boolean(const std::string& key, bool& out);
  bool string(const std::string& key, std::string& out);
  bool choice(const std::string& key, std::string& out, const std::vector<std::string>& allowed);
  bool strings(const std::string& key, std::vector<std::string>& out);  // an array of strings
  // A sub-table; nullopt when absent. Throws when the key holds something else.
  std::optional<TomlSection> table(const std::string& key);
  // What a key holds, for keys that take one of several forms (foot_lock = true or a table).
  enum class Kind { absent, boolean, table, other };
  Kind kind(const std::string& key);
  std::vector<std::string> keys() const;  // in the file's order
  void skip(const std::string& key);      // a key another reader handles

  // Runs `check` (an owner's validate()); a FieldError it throws gets this section's prefix and
  // the line of its field. Other errors pass through unchanged.
  template <typename F>
  void validate(F&& check) const {
    try {
      check();
    } catch (const FieldError& e) {
      throw field_error(e);
    }
  }

  // Throws for the first key nobody asked for, naming the nearest known key.
  void finish() const;

  Error error(const std::string& key,
              const std::string& message) const;   // "FILE:LINE: KEY: message"
  std::string full(const std::string& key) const;  // "render.camera" + "fov"
  const std::string& file() const;

 private:
  Error field_error(const FieldError& e) const;
  const void* node(const std::string& key);  // marks the key as known
  std::shared_ptr<const TomlFile::Impl> file_;
  const void* table_;
  std::string prefix_;
  std::set<std::string> known_;
};

// The known name closest to `name` by edit distance (at most a third of its letters differ), else
// the first known name it begins ("blend" → "blend_frames"), else "".
std::string nearest_name(const std::string& name, const std::set<std::string>& known);

}  // namespace natlab
