#pragma once
// Helpers shared by the test executables: fixture paths, the shared data, running natlab.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace natlab::test {

inline std::string fixture(const std::string& name) {
  return std::string(NATLAB_TEST_DATA) + "/" + name;
}

// ../shared/data beside the repository, or "" when this machine does not have it.
inline std::string shared_data() {
  auto p = std::filesystem::path(NATLAB_TEST_DATA).parent_path().parent_path().parent_path() /
           "shared" / "data";
  return std::filesystem::is_directory(p) ? p.string() : std::string();
}

#define NATLAB_REQUIRE_SHARED_DATA()                                                       \
  do {                                                                                     \
    if (::natlab::test::shared_data().empty()) GTEST_SKIP() << "../shared/data is absent"; \
  } while (0)

// The message of the natlab::Error (or other std::exception) that `f` throws, or "(no error)".
template <class F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no error)";
}

// Expects `statement` to throw an exception whose what() is exactly `expected_message` (as fmt's
// EXPECT_THROW_MSG); on failure gtest prints the statement and the message it got, or "(no error)".
#define EXPECT_THROW_MSG(statement, expected_message)                             \
  EXPECT_EQ(::natlab::test::thrown_message([&] { statement; }), expected_message) \
      << "from: " #statement

// A fresh empty directory under the system temp dir, removed by the destructor.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "natlab-test-XXXXXX").string();
    path = mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string operator/(const std::string& name) const { return (path / name).string(); }
};

struct CommandResult {
  int exit_code;
  std::string output;  // stdout and stderr together
};

// Runs a shell command line, its stderr with its stdout.
inline CommandResult run_shell(const std::string& command) {
  std::string cmd = command + " 2>&1";
  CommandResult r{-1, {}};
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  while (std::fgets(buf.data(), buf.size(), pipe)) r.output += buf.data();
  int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Runs the natlab executable with `args` (shell-quoted by the caller).
inline CommandResult run_natlab(const std::string& args) {
  return run_shell(std::string(NATLAB_BINARY) + " " + args);
}

}  // namespace natlab::test
