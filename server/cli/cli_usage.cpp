// The usage text of a CLI11 command, generated from its options (cli_usage.hpp).
#include "cli_usage.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <sstream>
#include <vector>

namespace quadlab {

namespace {

/// `text` wrapped at `width` columns, every line after the first indented by `indent`.
std::string WrapUsage(const std::string& text, std::size_t indent, std::size_t width) {
  std::string out, line;
  std::istringstream words(text);
  for (std::string w; words >> w;) {
    if (!line.empty() && indent + line.size() + 1 + w.size() > width) {
      out += line + "\n" + std::string(indent, ' ');
      line.clear();
    }
    line += (line.empty() ? "" : " ") + w;
  }
  return out + line;
}

}  // namespace

std::string CliUsage(const CLI::App& app) {
  constexpr std::size_t kCol = 25, kWidth = 96;
  std::string out = "usage: " + app.get_name() + " [options]\n\n" + app.get_description() + "\n";
  std::vector<std::string> groups;
  const auto listed = [&](const CLI::Option* o) { return o != app.get_help_ptr(); };
  for (const CLI::Option* o : app.get_options())
    if (listed(o) && std::find(groups.begin(), groups.end(), o->get_group()) == groups.end())
      groups.push_back(o->get_group());
  for (const std::string& g : groups) {
    out += "\n" + g + ":\n";
    for (const CLI::Option* o : app.get_options()) {
      if (!listed(o) || o->get_group() != g) continue;
      std::string head = "  " + o->get_name();
      if (o->get_type_size() != 0 && !o->get_type_name().empty()) head += " " + o->get_type_name();
      head += std::string(head.size() + 1 < kCol ? kCol - head.size() : 1, ' ');
      if (head.size() > kCol) head += "\n" + std::string(kCol, ' ');
      out += head + WrapUsage(o->get_description(), kCol, kWidth) + "\n";
    }
  }
  out += std::string("  -h, --help") + std::string(kCol - 12, ' ') + "this text\n";
  return out + "\n" + app.get_footer();
}

}  // namespace quadlab
