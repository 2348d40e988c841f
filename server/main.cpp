// quadlab: one binary, two commands. `quadlab run ...` is the headless runner (cli_run.cpp);
// `quadlab serve ...` starts the real-time dashboard server (serve.cpp); `quadlab gainset ...`
// manages saved gain sets (cli_gainset.cpp).
#include <cstdio>
#include <string>
#include <vector>

#include "cli_gainset.hpp"
#include "cli_run.hpp"
#include "serve.hpp"

namespace {
void Usage(std::FILE* f) {
  std::fprintf(
      f,
      "usage: quadlab run   [--scenario ID] [--controllers a,b] [--duration S] [--seed N]\n"
      "                     [--format csv|json] [--out FILE] [--sample-period S]\n"
      "                     [--gainset NAME] [--data DIR]\n"
      "       quadlab serve [--port 8080] [--bind 127.0.0.1] [--web-root DIR] [--data DIR] ...\n"
      "       quadlab gainset list|show|export|import|delete [--data DIR] ...\n"
      "       quadlab run --help | serve --help | gainset --help for every option\n");
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    Usage(args.empty() ? stderr : stdout);
    return args.empty() ? 2 : 0;
  }
  const std::string cmd = args[0];
  args.erase(args.begin());
  if (cmd == "run") return quadlab::RunMain(args);
  if (cmd == "serve") return quadlab::ServeMain(args);
  if (cmd == "gainset") return quadlab::GainSetMain(args);
  std::fprintf(stderr, "quadlab: unknown command '%s'\n", cmd.c_str());
  Usage(stderr);
  return 2;
}
