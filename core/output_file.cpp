#include "core/output_file.hpp"

#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace natlab::output {
namespace {

namespace fs = std::filesystem;

const char* kind_of(fs::file_type t) {
  switch (t) {
    case fs::file_type::regular: return "a file";
    case fs::file_type::directory: return "a folder";
    case fs::file_type::character:
    case fs::file_type::block: return "a device";
    case fs::file_type::fifo: return "a fifo";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

bool process_alive(long pid) {
  if (pid <= 0) return false;
  if (::kill(static_cast<pid_t>(pid), 0) == 0) return true;
  return errno == EPERM;  // it runs, under another user
}

// The PID of a temporary name PREFIX.tmp-PID (PREFIX the output's file name), or -1.
long temp_pid(const std::string& name, const std::string& prefix) {
  const std::string head = prefix + ".tmp-";
  if (name.size() <= head.size() || name.compare(0, head.size(), head) != 0) return -1;
  const std::string digits = name.substr(head.size());
  if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  return std::stol(digits);
}

}  // namespace

void check_input_file(const std::string& path, const std::string& label, const std::string& kind) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) throw Error("cannot open " + label + ": no such file");
  if (fs::is_directory(st)) throw Error("cannot open " + label + ": it is a folder, not " + kind);
  if (!fs::is_regular_file(st)) throw Error("cannot open " + label + ": not a regular file");
}

std::string read_text_file(const std::string& path, const std::string& label) {
  check_input_file(path, label, "a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open " + label + ": " + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error("cannot read " + label + ": " + std::strerror(errno));
  return text.str();
}

bool same_file(const std::string& a, const std::string& b) {
  std::error_code ec;
  if (!fs::exists(a, ec) || !fs::exists(b, ec)) return false;
  bool same = fs::equivalent(a, b, ec);
  return !ec && same;
}

void check_output_file(const std::string& out, const std::vector<Input>& inputs,
                       const std::string& what) {
  if (out.empty()) throw Error(what + ": no file name given");
  for (const auto& in : inputs)
    if (!in.path.empty() && same_file(out, in.path))
      throw Error(what + " " + out + " is the " + in.what + " input (" + in.path +
                  "): writing it would destroy it; choose another file");
  std::error_code ec;
  fs::file_status st = fs::status(out, ec);
  if (fs::exists(st) && !fs::is_regular_file(st))
    throw Error(what + " " + out + " exists and is " + kind_of(st.type()) +
                ", not a regular file; natlab will not replace it");
}

std::string temp_path(const std::string& out, bool keep_extension) {
  const std::string pid = std::to_string(::getpid());
  fs::path p(out);
  if (keep_extension && p.has_extension())
    return (p.parent_path() / (p.stem().string() + ".tmp-" + pid + p.extension().string()))
        .string();
  return out + ".tmp-" + pid;
}

void write_atomically(const std::string& out, const std::function<void(const std::string&)>& write,
                      bool keep_extension) {
  const std::string tmp = temp_path(out, keep_extension);
  std::error_code ec;
  try {
    write(tmp);
  } catch (const Error& e) {
    fs::remove(tmp, ec);
    // The user named `out`; a message about the temporary name would only puzzle.
    std::string message = e.what();
    for (std::size_t at; (at = message.find(tmp)) != std::string::npos;)
      message.replace(at, tmp.size(), out);
    throw Error(message);
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, out, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw Error("cannot write " + out + ": " + ec.message());
  }
}

void write_text_atomically(const std::string& out, const std::string& text) {
  write_atomically(out, [&](const std::string& tmp) {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw Error("cannot write " + out);
    f << text;
    f.close();
    if (!f) throw Error("cannot write " + out + " (disk full?)");
  });
}

int remove_stale_temps(const std::string& out) {
  fs::path p(out);
  fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  const std::string prefix = p.filename().string();
  std::error_code ec;
  int removed = 0;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const long pid = temp_pid(name, prefix);
    if (pid < 0 || process_alive(pid) || !it->is_regular_file(ec)) continue;
    std::error_code rm;
    if (fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

std::string manifest_format(const std::string& dir) {
  std::ifstream in(fs::path(dir) / "manifest.json");
  if (!in) return "";
  nlohmann::json j = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object() || !j.contains("format") || !j["format"].is_string()) return "";
  return j["format"].get<std::string>();
}

OutputFolder check_output_folder(const std::string& dir, bool force, const std::string& command,
                                 StimulusSetFolder stimulus_sets, const std::vector<Input>& inputs,
                                 const std::string& what) {
  if (dir.empty()) throw Error(what + ": no folder given");
  OutputFolder f;
  std::error_code ec;
  fs::file_status st = fs::status(dir, ec);
  if (!fs::exists(st)) return f;
  if (!fs::is_directory(st))
    throw Error(what + " " + dir + " exists and is " + kind_of(st.type()) + ", not a folder");
  for (const auto& in : inputs)
    if (!in.path.empty() && same_file(dir, in.path))
      throw Error(what + " " + dir + " is the " + in.what + " input: " + command +
                  " will not write into it");
  f.existed = true;
  f.was_empty = fs::directory_iterator(dir, ec) == fs::directory_iterator();
  if (ec) throw Error("cannot read " + dir + ": " + ec.message());
  f.format = manifest_format(dir);
  if (f.format == kStimulusSetFormat) {
    if (stimulus_sets == StimulusSetFolder::never)
      throw Error(
          what + " " + dir +
          " holds a stimulus set: its manifest.json is the only record of which stimulus is "
          "Gen, Orig or Bln, and " +
          command + " would replace it; choose another folder");
    if (!force)
      throw Error(what + " " + dir +
                  " holds a stimulus set; pass --force to replace it (only the files its manifest "
                  "names are removed)");
  } else if (!f.was_empty && !force) {
    throw Error(what + " " + dir +
                " is not empty; choose an empty or new folder, or pass --force to write into it");
  }
  return f;
}

OutputFolder prepare_output_folder(const std::string& dir, bool force, const std::string& command,
                                   StimulusSetFolder stimulus_sets,
                                   const std::vector<Input>& inputs, const std::string& what) {
  OutputFolder f = check_output_folder(dir, force, command, stimulus_sets, inputs, what);
  if (f.existed) return f;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir))
    throw Error("cannot create output folder " + dir + (ec ? ": " + ec.message() : ""));
  return f;
}

bool is_inside(const std::string& dir, const std::string& name) {
  if (name.empty()) return false;
  fs::path rel(name);
  if (rel.is_absolute() || rel.has_root_name() || rel.has_root_directory()) return false;
  for (const auto& part : rel)
    if (part == "..") return false;
  std::error_code ec;
  fs::path base = fs::weakly_canonical(fs::absolute(dir, ec), ec);
  if (ec) return false;
  if (base.filename().empty()) base = base.parent_path();  // "dir/" → "dir"
  // The folder holding the file, resolved (links included); the file itself may be a link.
  fs::path parent = fs::weakly_canonical(fs::absolute(fs::path(dir) / rel, ec).parent_path(), ec);
  if (ec) return false;
  auto b = base.begin(), p = parent.begin();
  for (; b != base.end(); ++b, ++p)
    if (p == parent.end() || *b != *p) return false;
  return true;
}

bool remove_inside(const std::string& dir, const std::string& name) {
  if (!is_inside(dir, name)) return false;
  fs::path p = fs::path(dir) / name;
  std::error_code ec;
  fs::file_status st = fs::symlink_status(p, ec);
  if (ec || !fs::is_regular_file(st)) return false;  // symlink_status: a link is never followed
  return fs::remove(p, ec);
}

}  // namespace natlab::output
