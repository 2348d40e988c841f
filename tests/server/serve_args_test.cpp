// `quadlab serve`'s options (server/serve.cpp): each one reaches its field of ServerOptions, and
// a bad value is refused with a message naming the option, leaving nothing half-set.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "serve.hpp"

// quadlab::serve_args_test: a unity build puts several test files in one translation unit.
namespace quadlab::serve_args_test {
namespace {

TEST(ServeArgs, DefaultsWithoutArguments) {
  const ServeArgs a = ParseServeArgs({});
  ASSERT_TRUE(a.error.empty()) << a.error;
  const ServerOptions def;
  EXPECT_EQ(a.options.port, def.port);
  EXPECT_EQ(a.options.bind, "127.0.0.1");
  EXPECT_EQ(a.options.max_streams, def.max_streams);
  EXPECT_EQ(a.options.threads, def.threads);
  EXPECT_EQ(a.options.max_sessions, def.max_sessions);
  EXPECT_EQ(a.options.max_body, def.max_body);
  EXPECT_FALSE(a.options.access_log);
  EXPECT_TRUE(a.options.allowed_hosts.empty());
  EXPECT_FALSE(a.options.web_root.empty());  // the source tree's web/ (the tests run from it)
}

TEST(ServeArgs, EveryOptionReachesItsField) {
  const ServeArgs a = ParseServeArgs({"--port",
                                      "9091",
                                      "--bind",
                                      "0.0.0.0",
                                      "--web-root",
                                      "/tmp/w",
                                      "--allow-host",
                                      "lab.local",
                                      "--allow-host",
                                      "pi",
                                      "--max-streams",
                                      "7",
                                      "--threads",
                                      "19",
                                      "--max-sessions",
                                      "5",
                                      "--max-disturbances",
                                      "11",
                                      "--max-batch-duration",
                                      "30",
                                      "--history",
                                      "45",
                                      "--max-body",
                                      "4096",
                                      "--log"});
  ASSERT_TRUE(a.error.empty()) << a.error;
  EXPECT_FALSE(a.help);
  const ServerOptions& o = a.options;
  EXPECT_EQ(o.port, 9091);
  EXPECT_EQ(o.bind, "0.0.0.0");
  EXPECT_EQ(o.web_root, "/tmp/w");
  EXPECT_EQ(o.allowed_hosts, (std::vector<std::string>{"lab.local", "pi"}));
  EXPECT_EQ(o.max_streams, 7u);
  EXPECT_EQ(o.threads, 19u);
  EXPECT_EQ(o.max_sessions, 5u);
  EXPECT_EQ(o.session.max_disturbances, 11u);
  EXPECT_EQ(o.session.limits.max_batch_duration, 30.0);
  EXPECT_EQ(o.session.limits.max_batch_samples, 3001u);  // 30 s at 0.01 s, both ends
  EXPECT_EQ(o.session.history_seconds, 45.0);
  EXPECT_EQ(o.max_body, 4096u);
  EXPECT_TRUE(o.access_log);
}

TEST(ServeArgs, HelpStopsParsing) {
  EXPECT_TRUE(ParseServeArgs({"--help"}).help);
  EXPECT_TRUE(ParseServeArgs({"--port", "1", "-h", "--bogus"}).help);
}

TEST(ServeArgs, BadValuesAreRefusedWithTheOptionsName) {
  struct Case {
    std::vector<std::string> args;
    const char* says;
  };
  const Case cases[] = {
      {{"--port", "65536"}, "--port"},
      {{"--port", "80x"}, "--port"},
      {{"--port", "-1"}, "--port"},
      {{"--bind", ""}, "--bind"},
      {{"--allow-host", ""}, "--allow-host"},
      {{"--max-streams", "0"}, "--max-streams"},
      {{"--threads", "1"}, "--threads"},
      {{"--max-sessions", "0"}, "--max-sessions"},
      {{"--max-sessions", "1001"}, "--max-sessions"},
      {{"--max-disturbances", "0"}, "--max-disturbances"},
      {{"--max-batch-duration", "0.5"}, "--max-batch-duration"},
      {{"--max-batch-duration", "nan"}, "--max-batch-duration"},
      {{"--history", "0"}, "--history"},
      {{"--history", "3601"}, "--history"},
      {{"--max-body", "1023"}, "--max-body"},
      {{"--max-body", "1e6"}, "--max-body"},
      {{"--port"}, "--port needs a value"},
      {{"--frobnicate", "1"}, "unknown option '--frobnicate'"},
  };
  for (const Case& c : cases) {
    const ServeArgs a = ParseServeArgs(c.args);
    EXPECT_FALSE(a.help);
    ASSERT_FALSE(a.error.empty()) << c.args[0];
    EXPECT_NE(a.error.find(c.says), std::string::npos) << a.error;
  }
}

TEST(ServeArgs, ServeMainExitsWith2OnABadArgumentAnd0OnHelp) {
  testing::internal::CaptureStderr();
  EXPECT_EQ(ServeMain({"--max-streams", "0"}), 2);
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("--max-streams"), std::string::npos) << err;
  testing::internal::CaptureStdout();
  EXPECT_EQ(ServeMain({"--help"}), 0);
  const std::string out = testing::internal::GetCapturedStdout();
  for (const char* opt : {"--port", "--bind", "--web-root", "--allow-host", "--max-streams",
                          "--threads", "--max-sessions", "--max-disturbances",
                          "--max-batch-duration", "--history", "--max-body", "--log"})
    EXPECT_NE(out.find(opt), std::string::npos) << opt;
}

}  // namespace
}  // namespace quadlab::serve_args_test
