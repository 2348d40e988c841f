#pragma once
#include <string>
#include <vector>

#include "http_server.hpp"

namespace quadlab {
/// `quadlab serve`'s arguments, parsed without side effects (CLI11;
/// tests/server/serve_args_test.cpp).
struct ServeArgs {
  ServerOptions options;   // defaults where an option is absent; web root resolved
  bool help{false};        // --help / -h: print usage, exit 0
  std::string error;       // non-empty: a bad argument (exit 2), says which and why
  bool show_usage{false};  // print the usage after the error (unknown option, missing value)
  // Token sources (issue 20); resolved by ResolveTokens once the data folder is known.
  std::string token;         // --token (already checked: 16-256 token characters)
  std::string token_file;    // --token-file
  std::string viewer_token;  // --viewer-token
  bool new_token{false};     // --new-token: replace the tokens kept in the data folder
};
ServeArgs ParseServeArgs(const std::vector<std::string>& args);

/// `quadlab serve --help`: generated from the flags ParseServeArgs accepts (one declaration each).
std::string ServeUsage();

/// Fills opt.token and opt.viewer_token (issue 20). Operator: --token > --token-file >
/// QUADLAB_TOKEN (`env_token`, null if unset) > the token kept in data_dir/token (made, mode
/// 0600, when absent or --new-token). Viewer: --viewer-token > QUADLAB_VIEWER_TOKEN > kept in
/// data_dir/viewer-token. On a loopback bind with no source given (and no --new-token) no token
/// is used. False and *error (exit 2) on an unusable token or token file.
bool ResolveTokens(const ServeArgs& args, const char* env_token, const char* env_viewer,
                   ServerOptions* opt, std::string* error);

/// The addresses to print in the start-up links: an allowed host name, else the bound address,
/// else (bound to every interface) this machine's first non-loopback address.
std::string LinkHost(const ServerOptions& opt);

/// `quadlab serve`: runs the dashboard server until SIGINT/SIGTERM. Exit 0, or 2 on bad arguments.
int ServeMain(const std::vector<std::string>& args);
}  // namespace quadlab
