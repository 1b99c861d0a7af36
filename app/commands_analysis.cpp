// Placeholder until the analysis commands land (issue 6).
#include "app/commands.hpp"

namespace natlab::cli {
void add_analysis_commands(CLI::App&) {}
}  // namespace natlab::cli
