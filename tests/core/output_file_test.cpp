// core/output_file: outputs never destroy inputs.
#include "core/output_file.hpp"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

#include "core/error.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

namespace fs = std::filesystem;
using output::Input;
using output::StimulusSetFolder;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A PID that ran and has ended (a child that exited and was reaped).
pid_t dead_pid() {
  pid_t pid = fork();
  if (pid == 0) _exit(0);
  int status = 0;
  waitpid(pid, &status, 0);
  return pid;
}

TEST(OutputFile, RefusesAnInputAlsoThroughALink) {
  test::TempDir dir;
  std::ofstream(dir / "in.npz") << "data";
  fs::create_symlink(dir / "in.npz", dir / "link.npz");
  EXPECT_THROW_MSG(output::check_output_file(dir / "in.npz", {{"--dataset", dir / "in.npz"}}),
                   "--out " + (dir / "in.npz") + " is the --dataset input (" + (dir / "in.npz") +
                       "): writing it would destroy it; choose another file");
  EXPECT_NE(test::thrown_message([&] {
              output::check_output_file(dir / "link.npz", {{"--dataset", dir / "in.npz"}});
            }).find("is the --dataset input"),
            std::string::npos);
  EXPECT_NE(
      test::thrown_message([&] {
        output::check_output_file(dir.path.string() + "/./in.npz", {{"--dataset", dir / "in.npz"}});
      }).find("is the --dataset input"),
      std::string::npos);
  // Another file, a new file, or an existing regular file that is no input: fine.
  output::check_output_file(dir / "new.npz", {{"--dataset", dir / "in.npz"}});
  std::ofstream(dir / "old.npz") << "x";
  output::check_output_file(dir / "old.npz", {{"--dataset", dir / "in.npz"}});
}

TEST(OutputFile, RefusesDevicesFifosAndFolders) {
  test::TempDir dir;
  EXPECT_THROW_MSG(
      output::check_output_file("/dev/full", {}),
      "--out /dev/full exists and is a device, not a regular file; natlab will not replace it");
  ASSERT_EQ(mkfifo((dir / "fifo").c_str(), 0600), 0);
  EXPECT_THROW_MSG(output::check_output_file(dir / "fifo", {}, "--out"),
                   "--out " + (dir / "fifo") +
                       " exists and is a fifo, not a regular file; natlab will not replace it");
  fs::create_directory(dir / "sub");
  EXPECT_THROW_MSG(output::check_output_file(dir / "sub", {}, "the log"),
                   "the log " + (dir / "sub") +
                       " exists and is a folder, not a regular file; natlab will not replace it");
}

TEST(OutputFile, WritesUnderATemporaryNameAndKeepsTheOldFileOnFailure) {
  test::TempDir dir;
  const std::string out = dir / "a.txt";
  output::write_text_atomically(out, "first");
  EXPECT_EQ(slurp(out), "first");
  std::string seen;
  EXPECT_THROW(output::write_atomically(out,
                                        [&](const std::string& tmp) {
                                          seen = tmp;
                                          std::ofstream(tmp) << "half";
                                          throw Error("disk full");
                                        }),
               Error);
  EXPECT_EQ(seen, out + ".tmp-" + std::to_string(getpid()));
  // Messages name the output, not its temporary name.
  EXPECT_THROW_MSG(
      output::write_atomically(
          out, [&](const std::string& tmp) { throw Error("cannot write " + tmp + ": full"); }),
      "cannot write " + out + ": full");
  EXPECT_EQ(slurp(out), "first");
  EXPECT_FALSE(fs::exists(seen));
  EXPECT_EQ(output::temp_path(dir / "f.png", true),
            dir / ("f.tmp-" + std::to_string(getpid()) + ".png"));
}

TEST(OutputFile, RemovesStaleTemporaryFilesOfDeadProcessesOnly) {
  test::TempDir dir;
  const std::string out = dir / "m.last.pt";
  const std::string stale = out + ".tmp-" + std::to_string(dead_pid());
  const std::string live = out + ".tmp-" + std::to_string(getpid());
  for (const auto& f : {stale, live, out + ".tmp-x", dir / "other.pt.tmp-1"})
    std::ofstream(f) << "x";
  EXPECT_EQ(output::remove_stale_temps(out), 1);
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
  EXPECT_TRUE(fs::exists(out + ".tmp-x"));
  EXPECT_TRUE(fs::exists(dir / "other.pt.tmp-1"));  // another output's
}

TEST(OutputFile, OutputFoldersNeedForceWhenNotEmptyAndNeverReplaceAStimulusSet) {
  test::TempDir dir;
  // New and empty folders are fine.
  auto f =
      output::prepare_output_folder(dir / "new/deep", false, "sample", StimulusSetFolder::never);
  EXPECT_FALSE(f.existed);
  EXPECT_TRUE(fs::is_directory(dir / "new/deep"));
  EXPECT_TRUE(
      output::prepare_output_folder(dir / "new/deep", false, "sample", StimulusSetFolder::never)
          .was_empty);
  // Not empty: only with force.
  std::ofstream(dir / "new/deep/notes.txt") << "mine";
  EXPECT_THROW_MSG(
      output::prepare_output_folder(dir / "new/deep", false, "sample", StimulusSetFolder::never),
      "--out " + (dir / "new/deep") +
          " is not empty; choose an empty or new folder, or pass --force to write into it");
  EXPECT_FALSE(
      output::prepare_output_folder(dir / "new/deep", true, "sample", StimulusSetFolder::never)
          .was_empty);
  // A stimulus set: never for sample, with force for stimuli build.
  fs::create_directory(dir / "set");
  std::ofstream(dir / "set/manifest.json") << R"({"format": "natlab-stimulus-set", "stimuli": []})";
  EXPECT_THROW_MSG(
      output::prepare_output_folder(dir / "set", true, "sample", StimulusSetFolder::never),
      "--out " + (dir / "set") +
          " holds a stimulus set: its manifest.json is the only record of which "
          "stimulus is Gen, Orig or Bln, and sample would replace it; choose another folder");
  EXPECT_THROW_MSG(output::prepare_output_folder(dir / "set", false, "stimuli build",
                                                 StimulusSetFolder::replace_with_force),
                   "--out " + (dir / "set") +
                       " holds a stimulus set; pass --force to replace it (only the files its "
                       "manifest names are removed)");
  EXPECT_EQ(output::prepare_output_folder(dir / "set", true, "stimuli build",
                                          StimulusSetFolder::replace_with_force)
                .format,
            "natlab-stimulus-set");
  // A file is no folder.
  std::ofstream(dir / "file") << "x";
  EXPECT_THROW_MSG(
      output::prepare_output_folder(dir / "file", true, "sample", StimulusSetFolder::never),
      "--out " + (dir / "file") + " exists and is a file, not a folder");
}

TEST(OutputFile, RemovesOnlyFilesInsideItsFolder) {
  test::TempDir dir;
  fs::create_directories(dir / "set/sub");
  fs::create_directories(dir / "outside");
  for (const char* f : {"set/a.npy", "set/sub/b.npy", "outside/victim.npy"})
    std::ofstream(dir / f) << "x";
  fs::create_directory_symlink(dir / "outside", dir / "set/escape");
  fs::create_symlink(dir / "outside/victim.npy", dir / "set/link.npy");
  const std::string set = dir / "set";
  EXPECT_TRUE(output::is_inside(set, "a.npy"));
  EXPECT_TRUE(output::is_inside(set + "/", "sub/b.npy"));
  for (const std::string& name :
       std::vector<std::string>{"../outside/victim.npy", dir / "outside/victim.npy",
                                "sub/../../outside/victim.npy", "escape/victim.npy", ""})
    EXPECT_FALSE(output::is_inside(set, name)) << name;
  for (const std::string& name :
       std::vector<std::string>{"../outside/victim.npy", dir / "outside/victim.npy",
                                "escape/victim.npy", "link.npy", "sub"})
    EXPECT_FALSE(output::remove_inside(set, name)) << name;
  EXPECT_TRUE(fs::exists(dir / "outside/victim.npy"));
  EXPECT_TRUE(output::remove_inside(set, "a.npy"));
  EXPECT_FALSE(fs::exists(dir / "set/a.npy"));
}

}  // namespace
}  // namespace natlab
