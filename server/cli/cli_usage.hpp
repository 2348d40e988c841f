#pragma once
// The usage text of a CLI11 command (`quadlab run`, `quadlab serve`), generated from its options.
#include <string>

namespace CLI {
class App;
}

namespace quadlab {
/// "usage: NAME [options]", the description, then one line per option (its metavariable, its
/// description wrapped at 96 columns) under its group's heading, the groups in declaration
/// order, "-h, --help" last, then the footer.
std::string CliUsage(const CLI::App& app);
}  // namespace quadlab
