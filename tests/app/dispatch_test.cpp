// natlab, natlab-model and natlab-study (app/dispatch.hpp): the commands that run no model
// start without libtorch, natlab's own without the study app's and the video libraries, the
// help lists every subcommand, and the helpers' commands are handed over intact.
#include <filesystem>

#include "test_support.hpp"

namespace natlab {
namespace {

// Runs natlab with LD_DEBUG=libs, so the output also lists every shared library the loader opens.
test::CommandResult run_natlab_listing_libraries(const std::string& args) {
  return test::run_shell("env LD_DEBUG=libs " + std::string(NATLAB_BINARY) + " " + args);
}

bool loads(const test::CommandResult& r, const std::string& library) {
  return r.output.find("find library=" + library) != std::string::npos;
}

TEST(Dispatch, CommandsWithoutAModelDoNotLoadLibtorch) {
  for (const char* args :
       {"stats ptukey 3 4 10", "--help", "analyze --help", "power --help", "dataset --help",
        "run --help", "render --help", "figure --help", "stimuli check --help"}) {
    auto r = run_natlab_listing_libraries(args);
    EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.output;
    EXPECT_TRUE(loads(r, "libstdc++")) << "LD_DEBUG had no effect:\n" << r.output;
    EXPECT_FALSE(loads(r, "libtorch")) << args << " loads libtorch";
    const std::string a = args;
    if (a != "run --help" && a != "render --help" &&
        a !=
            "figure --help") {  // natlab-study's commands  // natlab's own commands: not even the study app's libraries
      EXPECT_FALSE(loads(r, "libavcodec")) << args << " loads FFmpeg";
      EXPECT_FALSE(loads(r, "libSDL2")) << args << " loads SDL2";
    }
  }
  EXPECT_NE(test::run_natlab("stats ptukey 3 4 10").output.find("0.78888"), std::string::npos);
}

TEST(Dispatch, StimuliCheckRunsInNatlabAndIsListedBesideBuild) {
  auto r = test::run_natlab("stimuli check /nonexistent/set");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/set: not a stimulus set"), std::string::npos) << r.output;
  r = test::run_natlab("stimuli --help");  // natlab-model's stimuli, which lists both
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("build"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("check"), std::string::npos) << r.output;
}

TEST(Dispatch, ModelCommandsRunInNatlabModel) {
  auto r = run_natlab_listing_libraries("train --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--epochs"), std::string::npos) << r.output;
  EXPECT_TRUE(loads(r, "libtorch"));
  r = test::run_natlab("run --help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("--participant"), std::string::npos) << r.output;
}

TEST(Dispatch, HelpListsEverySubcommand) {
  auto r = test::run_natlab("--help");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* name : {"dataset", "train", "sample", "encode", "interpolate", "evaluate", "run",
                           "analyze", "power", "stats", "stimuli", "render", "figure", "demo"})
    EXPECT_NE(r.output.find(std::string("\n  ") + name + " "), std::string::npos)
        << name << " missing:\n"
        << r.output;
  // Descriptions come from natlab-model itself.
  EXPECT_NE(r.output.find("Train the DGHMM"), std::string::npos) << r.output;
}

TEST(Dispatch, ExitStatusAndErrorsComeBack) {
  auto r = test::run_natlab("sample --model /nonexistent/m.pt --out /nonexistent/x");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("natlab: error: "), std::string::npos) << r.output;
  EXPECT_EQ(test::run_natlab("train").exit_code, 106);  // CLI11's "required option missing"
}

TEST(Dispatch, MissingHelperIsAClearError) {
  test::TempDir dir;
  std::filesystem::copy_file(NATLAB_BINARY, dir / "natlab");
  std::filesystem::permissions(dir / "natlab", std::filesystem::perms::owner_exec,
                               std::filesystem::perm_options::add);
  auto r = test::run_shell(dir / "natlab" + " evaluate");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot run " + (dir / "natlab-model")), std::string::npos) << r.output;
  // natlab's own commands still work there.
  EXPECT_EQ(test::run_shell(dir / "natlab" + " stats ptukey 3 4 10").exit_code, 0);
}

}  // namespace
}  // namespace natlab
