// Placeholder until the model commands land (issue 3).
#include "app/commands.hpp"

namespace natlab::cli {
void add_model_commands(CLI::App&) {}
}  // namespace natlab::cli
