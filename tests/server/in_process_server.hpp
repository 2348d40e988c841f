// An HttpServer in the test's own process, on a free port, with a data folder of the test's own
// (never the user's): the fixture of the gain-set and history tests.
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <string>

#include "http_server.hpp"

namespace quadlab::testing_support {

/// Starts a server with 8 streams and 24 workers (enough for the tests' parallel clients);
/// a failed start is a test failure with the server's message.
inline std::unique_ptr<HttpServer> StartInProcessServer(const std::string& data_dir) {
  ServerOptions opt;
  opt.port = 0;
  opt.max_streams = 8;
  opt.threads = 24;
  opt.data_dir = data_dir;
  auto s = std::make_unique<HttpServer>(opt);
  std::string err;
  EXPECT_TRUE(s->Start(&err)) << err;
  return s;
}

}  // namespace quadlab::testing_support
