// natlab's table of the subcommands that run in its helper executables (app/dispatch.hpp); each
// helper writes its own part at build time (app/CMakeLists.txt).
#include "app/dispatch.hpp"

namespace natlab::cli {

const std::vector<HelperCommand> helper_commands = {
#include "app/natlab-model_commands.inc"
#include "app/natlab-study_commands.inc"
};

}  // namespace natlab::cli
