// `quadlab serve`'s options (server/serve.cpp): each one reaches its field of ServerOptions, and
// a bad value is refused with a message naming the option, leaving nothing half-set.
#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <sstream>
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

TEST(ServeArgs, TheDataAndAccessFlagsReachTheirFields) {
  const ServeArgs a =
      ParseServeArgs({"--data", "/tmp/d", "--token", "operator-token-0123", "--token-file",
                      "/tmp/t", "--viewer-token", "viewer-token-01234", "--new-token",
                      "--cookie-secure", "--port", "0", "--port", "7"});
  ASSERT_EQ(a.error, "");
  EXPECT_EQ(a.options.data_dir, "/tmp/d");
  EXPECT_EQ(a.token, "operator-token-0123");
  EXPECT_EQ(a.token_file, "/tmp/t");
  EXPECT_EQ(a.viewer_token, "viewer-token-01234");
  EXPECT_TRUE(a.new_token);
  EXPECT_TRUE(a.options.cookie_secure);
  EXPECT_EQ(a.options.port, 7);                                        // the last one given
  EXPECT_EQ(ParseServeArgs({"--port", "0"}).options.port, 0);          // any free port
  EXPECT_EQ(ParseServeArgs({"--web-root", ""}).options.web_root, "");  // the placeholder page
  // A bad token is refused without echoing it.
  const ServeArgs bad = ParseServeArgs({"--token", "short-secret"});
  EXPECT_EQ(bad.error.find("short-secret"), std::string::npos) << bad.error;
  EXPECT_EQ(ParseServeArgs({"--data", ""}).error, "bad value '' for --data: must not be empty");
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

// The usage text is generated from the parser's declarations: every flag it names is one the
// parser accepts (with a value exactly when the usage line shows a metavariable), and the
// parser accepts no flag the usage text does not name.
TEST(ServeArgs, TheHelpListsEveryFlagTheParserAccepts) {
  const std::string help = ServeUsage();
  testing::internal::CaptureStdout();
  EXPECT_EQ(ServeMain({"--help"}), 0);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), help);

  // The option lines: "  --name META  description" or "  --name  description".
  std::set<std::string> listed;
  const std::regex line(R"(^  (?:-h, )?(--[a-z][a-z-]*)( [A-Z]+)?( |$))");
  std::istringstream lines(help);
  for (std::string l; std::getline(lines, l);) {
    std::smatch m;
    if (!std::regex_search(l, m, line)) continue;
    const std::string flag = m[1];
    listed.insert(flag);
    const ServeArgs alone = ParseServeArgs({flag});
    if (m[2].matched) {
      EXPECT_EQ(alone.error, flag + " needs a value") << l;
    } else {
      EXPECT_EQ(alone.error, "") << l;
    }
  }
  EXPECT_EQ(listed.size(), 19u) << help;  // 18 flags and --help

  // Every --flag the text mentions anywhere (the prose too) is one of those.
  const std::regex token(R"(--[a-z][a-z-]*)");
  for (auto it = std::sregex_iterator(help.begin(), help.end(), token);
       it != std::sregex_iterator(); ++it)
    EXPECT_EQ(listed.count(it->str()), 1u) << it->str();

  // The flags the other tests use are all listed; a flag the text does not name is refused.
  for (const char* flag :
       {"--port", "--bind", "--web-root", "--allow-host", "--data", "--log", "--max-streams",
        "--threads", "--max-sessions", "--max-disturbances", "--max-batch-duration", "--history",
        "--max-body", "--token", "--token-file", "--viewer-token", "--new-token", "--cookie-secure",
        "--help"})
    EXPECT_EQ(listed.count(flag), 1u) << flag;
  for (const char* flag : {"--xxx", "--ports", "--po", "-p", "--Port", "--max-stream"}) {
    EXPECT_EQ(listed.count(flag), 0u) << flag;
    const ServeArgs a = ParseServeArgs({flag, "1"});
    EXPECT_EQ(a.error, "unknown option '" + std::string(flag) + "'");
    EXPECT_TRUE(a.show_usage);
    testing::internal::CaptureStderr();
    EXPECT_EQ(ServeMain({flag, "1"}), 2) << flag;
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("unknown option"), std::string::npos) << err;
  }
  EXPECT_EQ(ParseServeArgs({"8080"}).error, "unexpected argument '8080'");
}

// CLI11's own errors (exit codes 100 and up) become usage errors: exit 2, and the usage text.
TEST(ServeArgs, ACli11ErrorExits2) {
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"--port"}, {"--log", "--token"}, {"--log=yes"}}) {
    testing::internal::CaptureStderr();
    EXPECT_EQ(ServeMain(args), 2) << args.back();
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_EQ(err.rfind("quadlab serve: ", 0), 0u) << err;
    EXPECT_NE(err.find("usage: quadlab serve"), std::string::npos) << err;
  }
  EXPECT_EQ(ParseServeArgs({"--log", "--token"}).error, "--token needs a value");
  EXPECT_NE(ParseServeArgs({"--log=yes"}).error.find("log"), std::string::npos);
  // CLI11's --name=value form works too; an option takes the next argument whatever it is.
  EXPECT_EQ(ParseServeArgs({"--port=9091"}).options.port, 9091);
  EXPECT_EQ(ParseServeArgs({"--web-root", "--log"}).options.web_root, "--log");
  EXPECT_FALSE(ParseServeArgs({"--web-root", "--log"}).options.access_log);
}

}  // namespace
}  // namespace quadlab::serve_args_test
