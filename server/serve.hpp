#pragma once
#include <string>
#include <vector>

#include "http_server.hpp"

namespace quadlab {
/// `quadlab serve`'s arguments, parsed without side effects (tests/server/cli_run_test.cpp).
struct ServeArgs {
  ServerOptions options;   // defaults where an option is absent; web root resolved
  bool help{false};        // --help / -h: print usage, exit 0
  std::string error;       // non-empty: a bad argument (exit 2), says which and why
  bool show_usage{false};  // print the usage after the error (unknown option, missing value)
};
ServeArgs ParseServeArgs(const std::vector<std::string>& args);

/// `quadlab serve`: runs the dashboard server until SIGINT/SIGTERM. Exit 0, or 2 on bad arguments.
int ServeMain(const std::vector<std::string>& args);
}  // namespace quadlab
