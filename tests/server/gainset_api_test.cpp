// Gain sets over REST (issue 15): PUT/GET/DELETE /api/gainsets/{name}, the list, applying a set
// to a live session, persistence across a restart. Every server here has its own temporary
// data folder.
#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <functional>
#include <map>
#include <sstream>
#include <thread>

#include "gainset.hpp"
#include "http_server.hpp"
#include "in_process_server.hpp"
#include "temp_dir.hpp"

// quadlab::gainset_api_test: a unity build puts several test files in one translation unit.
namespace quadlab::gainset_api_test {
namespace {

using testing_support::TempDir;
using Clock = std::chrono::steady_clock;

using testing_support::StartInProcessServer;

/// The shared httplib helpers (in_process_server.hpp) with a 20 s read timeout.
struct Client : testing_support::HttpClient {
  explicit Client(int port) : HttpClient{port, 20} {}
  /// The current value of one key of a session.
  double Param(const std::string& session, const std::string& key) const {
    for (const auto& row : GetJson("/api/sessions/" + session + "/params"))
      if (row["key"] == key) return row["value"].get<double>();
    ADD_FAILURE() << "no key " << key;
    return 0;
  }
};

Json Body(const httplib::Result& r) {
  if (!r) return {};
  return Json::parse(r->body, nullptr, false);
}

class GainSetApiTest : public testing_support::DataDirServerTest<Client> {
 protected:
  GainSetApiTest() : DataDirServerTest("quadlab_gainset_api") {}
};

TEST_F(GainSetApiTest, CreateReplaceGetListDelete) {
  auto r = cli_.Put("/api/gainsets/stiff%20roll",
                    R"({"note":"beta1 up","params":{"adrc.roll.beta1":60,"pid.x.kp":0.9}})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  EXPECT_EQ(r->get_header_value("Location"), "/api/gainsets/stiff roll");
  Json j = Body(r);
  EXPECT_EQ(j["name"], "stiff roll");
  EXPECT_EQ(j["note"], "beta1 up");
  EXPECT_EQ(j["params"].size(), GainTable().size());  // every controller key
  EXPECT_EQ(j["params"]["adrc.roll.beta1"], 60);
  EXPECT_EQ(j["params"]["adrc.pitch.beta1"], FindParam("adrc.pitch.beta1")->def);  // default
  EXPECT_FALSE(j["params"].contains("plant.m"));  // plant keys are not gains
  EXPECT_EQ(j["non_default"], 2);
  EXPECT_TRUE(j["warnings"].empty());
  const std::string created = j["created"];

  r = cli_.Put("/api/gainsets/stiff%20roll", R"({"note":"again","params":{"adrc.roll.beta1":61}})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200) << r->body;  // replaced
  j = cli_.GetJson("/api/gainsets/stiff%20roll");
  EXPECT_EQ(j["note"], "again");
  EXPECT_EQ(j["params"]["adrc.roll.beta1"], 61);
  EXPECT_EQ(j["params"]["pid.x.kp"], FindParam("pid.x.kp")->def);  // a replace, not a merge
  EXPECT_EQ(j["created"], created);

  ASSERT_EQ(cli_.Put("/api/gainsets/b", R"({"params":{}})")->status, 201);
  Json list = cli_.GetJson("/api/gainsets");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0]["name"], "b");
  EXPECT_EQ(list[0]["non_default"], 0);
  EXPECT_EQ(list[1]["name"], "stiff roll");
  EXPECT_EQ(list[1]["non_default"], 1);
  EXPECT_FALSE(list[1].contains("params"));

  r = cli_.Delete("/api/gainsets/b");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(cli_.Delete("/api/gainsets/b")->status, 404);
  EXPECT_EQ(cli_.Get("/api/gainsets/b")->status, 404);
  EXPECT_EQ(cli_.GetJson("/api/gainsets").size(), 1u);
}

TEST_F(GainSetApiTest, BadNamesAndValuesAreRefusedAndChangeNothing) {
  ASSERT_EQ(cli_.Put("/api/gainsets/keep", R"({"params":{"adrc.roll.beta1":40}})")->status, 201);
  const std::string before = cli_.Get("/api/gainsets/keep")->body;

  for (const std::string& name :
       {std::string("semi%3Bcolon"), std::string(65, 'n'), std::string("autosave:default"),
        std::string("restart:default"), std::string("%C3%A9")}) {
    auto r = cli_.Put("/api/gainsets/" + name, R"({"params":{}})");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << name << " " << r->body;
    EXPECT_EQ(Body(r)["error"]["code"], "bad_name") << name;
  }
  EXPECT_EQ(cli_.Get("/api/gainsets/semi%3Bcolon")->status, 400);

  // The same errors as PATCH params, every bad key listed, plus not_a_gain.
  auto r = cli_.Put("/api/gainsets/keep",
                    R"({"params":{"adrc.roll.beta1":-1,"nope":1,"plant.m":2,"pid.x.kp":"x"}})");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 422) << r->body;
  Json e = Body(r)["error"];
  EXPECT_EQ(e["code"], "invalid_params");
  std::map<std::string, std::string> codes;
  for (const auto& d : e["errors"]) codes[d["field"]] = d["code"];
  EXPECT_EQ(codes["adrc.roll.beta1"], "out_of_range");
  EXPECT_EQ(codes["nope"], "unknown_parameter");
  EXPECT_EQ(codes["plant.m"], "not_a_gain");
  EXPECT_EQ(codes["pid.x.kp"], "bad_type");
  EXPECT_EQ(cli_.Get("/api/gainsets/keep")->body, before);  // nothing changed

  EXPECT_EQ(cli_.Put("/api/gainsets/new", R"({"params":{"adrc.roll.beta1":-1}})")->status, 422);
  EXPECT_EQ(cli_.Get("/api/gainsets/new")->status, 404);  // nothing created
  EXPECT_EQ(cli_.Put("/api/gainsets/new", R"({"bogus":1})")->status, 400);
  EXPECT_EQ(cli_.Put("/api/gainsets/new", R"({"note":5})")->status, 400);
  EXPECT_EQ(cli_.Put("/api/gainsets/new", R"({"params":{},"from_session":"default"})")->status,
            400);
  EXPECT_EQ(cli_.Put("/api/gainsets/new", R"({"from_session":"nope"})")->status, 404);
  EXPECT_EQ(cli_.Put("/api/gainsets/new", "[1]")->status, 400);
  EXPECT_EQ(cli_.Put("/api/gainsets/new", "{broken")->status, 400);
  EXPECT_EQ(cli_.Get("/api/gainsets/new")->status, 404);
}

TEST_F(GainSetApiTest, SnapshotOfASessionAndApplyAllOrNothing) {
  ASSERT_EQ(
      cli_.Patch("/api/sessions/default/params", R"({"adrc.roll.beta1":42,"plant.m":1.2})")->status,
      200);
  auto r = cli_.Put("/api/gainsets/snap", R"({"note":"from live","from_session":"default"})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 201) << r->body;
  Json j = Body(r);
  EXPECT_EQ(j["params"]["adrc.roll.beta1"], 42);
  EXPECT_EQ(j["controllers"], Json::array({"pid-adrc"}));
  EXPECT_EQ(j["scenario"], "paper-4.1");
  EXPECT_EQ(j["non_default"], 1);  // plant.m is not part of it

  // Change the live values, then apply the set: the gains come back, the plant does not move.
  ASSERT_EQ(cli_.Patch("/api/sessions/default/params", R"({"adrc.roll.beta1":77,"pid.x.kp":1.1})")
                ->status,
            200);
  r = cli_.Post("/api/sessions/default/gainset", R"({"name":"snap"})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(Body(r)["gainset"], "snap");
  EXPECT_EQ(cli_.Param("default", "adrc.roll.beta1"), 42);
  EXPECT_EQ(cli_.Param("default", "pid.x.kp"), FindParam("pid.x.kp")->def);
  EXPECT_EQ(cli_.Param("default", "plant.m"), 1.2);

  // A missing set or a bad body changes nothing.
  ASSERT_EQ(cli_.Patch("/api/sessions/default/params", R"({"adrc.roll.beta1":33})")->status, 200);
  EXPECT_EQ(cli_.Post("/api/sessions/default/gainset", R"({"name":"nope"})")->status, 404);
  EXPECT_EQ(cli_.Post("/api/sessions/default/gainset", R"({"name":"a;b"})")->status, 400);
  EXPECT_EQ(cli_.Post("/api/sessions/default/gainset", R"({"nom":"snap"})")->status, 400);
  EXPECT_EQ(cli_.Post("/api/sessions/default/gainset", R"({"name":"snap","x":1})")->status, 400);
  EXPECT_EQ(cli_.Post("/api/sessions/nosuch/gainset", R"({"name":"snap"})")->status, 404);
  EXPECT_EQ(cli_.Param("default", "adrc.roll.beta1"), 33);
}

TEST_F(GainSetApiTest, ApplySendsTheParamsEvent) {
  ASSERT_EQ(cli_.Put("/api/gainsets/ev", R"({"params":{"adrc.roll.k1":9.5}})")->status, 201);
  std::thread poke([this] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    cli_.Post("/api/sessions/default/gainset", R"({"name":"ev"})");
  });
  bool saw = false;
  httplib::Client sse("127.0.0.1", server_->port());
  sse.set_read_timeout(5, 0);
  std::string buf;
  const auto deadline = Clock::now() + std::chrono::seconds(5);
  sse.Get("/api/sessions/default/events", [&](const char* d, std::size_t n) {
    buf.append(d, n);
    std::size_t end;
    while ((end = buf.find("\n\n")) != std::string::npos) {
      const std::string block = buf.substr(0, end);
      buf.erase(0, end + 2);
      if (block.rfind("event: params\n", 0) == 0) {
        Json j = Json::parse(block.substr(block.find("data: ") + 6));
        saw = saw || j["values"]["adrc.roll.k1"] == 9.5;
      }
    }
    return !saw && Clock::now() < deadline;
  });
  poke.join();
  EXPECT_TRUE(saw);
}

TEST_F(GainSetApiTest, SetsSurviveARestart) {
  ASSERT_EQ(cli_.Put("/api/gainsets/kept", R"({"note":"n","params":{"smc.M":12.5}})")->status, 201);
  const std::string body = cli_.Get("/api/gainsets/kept")->body;
  server_->Stop();
  server_ = StartInProcessServer(dir_.path());
  Client again{server_->port()};
  auto r = again.Get("/api/gainsets/kept");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 200);
  EXPECT_EQ(r->body, body);
}

TEST(GainSetServerTest, StartFailsOnAnUnusableDataFolder) {
  TempDir dir;
  testing_support::WriteAll(dir / "file", "x");
  ServerOptions opt;
  opt.port = 0;
  opt.data_dir = dir / "file/sub";
  HttpServer s(opt);
  std::string err;
  EXPECT_FALSE(s.Start(&err));
  EXPECT_NE(err.find(dir / "file/sub"), std::string::npos) << err;
  EXPECT_NE(err.find("Not a directory"), std::string::npos) << err;
}

TEST(GainSetServerTest, WithoutADataFolderTheStoreIsInMemory) {
  ServerOptions opt;
  opt.port = 0;
  HttpServer s(opt);
  ASSERT_TRUE(s.Start());
  EXPECT_EQ(s.api().store()->path(), "");
}

}  // namespace
}  // namespace quadlab::gainset_api_test
