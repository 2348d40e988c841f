#pragma once
#include <string>
#include <vector>

namespace quadlab {
/// `quadlab gainset list|show|export|import|delete`: the gain sets of a data folder, as JSON
/// files of the API's schema. Exit 0, 1 for a set that does not exist, 2 on bad arguments or an
/// unusable data folder.
int GainSetMain(const std::vector<std::string>& args);
}  // namespace quadlab
