#pragma once
#include <string>
#include <vector>

namespace quadlab {
/// `quadlab serve`: runs the dashboard server until SIGINT/SIGTERM. Exit 0, or 2 on bad arguments.
int ServeMain(const std::vector<std::string>& args);
}  // namespace quadlab
