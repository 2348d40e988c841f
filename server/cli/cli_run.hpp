#pragma once
#include <string>
#include <vector>

namespace quadlab {
/// `quadlab run`: headless batch run; prints a metrics table. Exit 0, or 2 on bad arguments.
int RunMain(const std::vector<std::string>& args);
}  // namespace quadlab
