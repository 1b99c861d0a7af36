#include "app/dispatch.hpp"

#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

namespace natlab::cli {

bool runs_in_natlab(int argc, char** argv) {
  return argc >= 3 && std::strcmp(argv[1], "stimuli") == 0 && std::strcmp(argv[2], "check") == 0;
}

const HelperCommand* find_helper_command(int argc, char** argv) {
  if (argc < 2 || runs_in_natlab(argc, argv)) return nullptr;
  for (const auto& c : helper_commands)
    if (std::strcmp(argv[1], c.name) == 0) return &c;
  return nullptr;
}

void add_helper_commands(CLI::App& app, std::string_view group, char** argv) {
  for (const auto& c : helper_commands) {
    if (group != c.group) continue;
    // main() hands these commands over before parsing; should CLI11 reach one anyway (an option
    // before the subcommand), it hands over too.
    auto* sub = app.add_subcommand(c.name, c.description);
    sub->prefix_command();
    sub->callback([program = c.program, argv] { std::exit(exec_helper(program, argv)); });
  }
}

}  // namespace natlab::cli
