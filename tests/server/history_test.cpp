// Change history, undo/redo/revert, autosave with the restore point after a restart, and
// POST /api/compare (issue 15). Every server has its own temporary data folder.
#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <thread>

#include "gainset.hpp"
#include "http_server.hpp"
#include "in_process_server.hpp"
#include "net_support.hpp"
#include "session_codec.hpp"
#include "temp_dir.hpp"

// quadlab::history_test: a unity build puts several test files in one translation unit.
namespace quadlab::history_test {
namespace {

using testing_support::TempDir;
using Clock = std::chrono::steady_clock;

using testing_support::StartInProcessServer;

/// The shared httplib helpers (in_process_server.hpp) with a 60 s read timeout.
struct Client : testing_support::HttpClient {
  explicit Client(int port) : HttpClient{port, 60} {}
  /// A client whose requests say where they come from (X-QuadLab-Source), if `source` is set.
  httplib::Client c(const std::string& source = "") const {
    httplib::Client cli = HttpClient::Client();
    if (!source.empty()) cli.set_default_headers({{"X-QuadLab-Source", source}});
    return cli;
  }
  int Patch(const std::string& body, const std::string& source = "") const {
    auto r = c(source).Patch("/api/sessions/default/params", body, "application/json");
    return r ? r->status : -1;
  }
  httplib::Result Control(const std::string& body) const {
    return c().Post("/api/sessions/default/control", body, "application/json");
  }
  Json History() const { return GetJson("/api/sessions/default/params/history"); }
  double Param(const std::string& key) const {
    for (const auto& row : GetJson("/api/sessions/default/params"))
      if (row["key"] == key) return row["value"].get<double>();
    ADD_FAILURE() << key;
    return 0;
  }
};

double Def(const char* key) { return FindParam(key)->def; }

// --- the ring itself, with a controlled clock --------------------------------------------------

TEST(ChangeHistoryTest, MergesOneDragAndSplitsAfterTheWindow) {
  ChangeHistory h;
  Params p0, p1 = p0, p2 = p0, p3 = p0;
  p1.adrc[0].eso.beta1 = 31;
  p2.adrc[0].eso.beta1 = 32;
  p3.adrc[0].eso.beta1 = 40;
  const auto t0 = Clock::now();
  h.Record(p0, p1, 1.0, "page", "", true, t0);
  h.Record(p1, p2, 1.1, "page", "", true, t0 + std::chrono::milliseconds(400));
  ASSERT_EQ(h.size(), 1u);  // one drag
  Json j = ParamHistoryToJson(h.View());
  EXPECT_EQ(j["changes"][0]["changes"]["adrc.roll.beta1"]["old"], 30);
  EXPECT_EQ(j["changes"][0]["changes"]["adrc.roll.beta1"]["new"], 32);
  // Another source, another key set, or past the window: a new record.
  h.Record(p2, p3, 2.0, "script", "", true, t0 + std::chrono::milliseconds(500));
  EXPECT_EQ(h.size(), 2u);
  h.Record(p3, p2, 3.0, "script", "", true, t0 + std::chrono::milliseconds(1600));
  EXPECT_EQ(h.size(), 3u);
  Params q = p2;
  q.pid.x.kp = 0.7;
  h.Record(p2, q, 3.1, "script", "", true, t0 + std::chrono::milliseconds(1700));
  EXPECT_EQ(h.size(), 4u);
  h.Record(q, q, 3.2, "script", "", true, t0 + std::chrono::milliseconds(1800));  // no change
  EXPECT_EQ(h.size(), 4u);
}

TEST(ChangeHistoryTest, IsBoundedAndANewChangeDropsTheUndoneOnes) {
  ChangeHistory h;
  Params a, b = a;
  b.smc.M = 11;
  for (int i = 0; i < 1005; ++i) h.Record(i % 2 ? b : a, i % 2 ? a : b, i, "api", "", false);
  EXPECT_EQ(h.size(), ChangeHistory::kCapacity);
  EXPECT_EQ(ParamHistoryToJson(h.View())["changes"][0]["id"], 6);  // the oldest five fell out
  h.MoveCursor(-2);
  EXPECT_EQ(ParamHistoryToJson(h.View())["can_redo"], true);
  Params c = a;
  c.smc.M = 13;
  h.Record(b, c, 0, "api", "", false);
  EXPECT_EQ(h.size(), ChangeHistory::kCapacity - 1);
  EXPECT_EQ(ParamHistoryToJson(h.View())["can_redo"], false);
}

// --- over HTTP --------------------------------------------------------------------------------

class HistoryTest : public testing_support::DataDirServerTest<Client> {
 protected:
  HistoryTest() : DataDirServerTest("quadlab_history") {}
};

TEST_F(HistoryTest, RecordsSourcesAndMergesADrag) {
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":31})", "page"), 200);
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":32})", "page"), 200);
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":33})", "page"), 200);
  ASSERT_EQ(cli_.Patch(R"({"pid.x.kp":0.9,"plant.m":1.1})", "script"), 200);
  ASSERT_EQ(cli_.Patch(R"({"smc.M":12})"), 200);                 // no header: "api"
  ASSERT_EQ(cli_.Patch(R"({"smc.M":-1})", "page"), 422);         // rejected: not recorded
  ASSERT_EQ(cli_.Patch(R"({"smc.M":12})", "page"), 200);         // no change: not recorded
  ASSERT_EQ(cli_.Patch(R"({"smc.M":13})", "bad source!"), 200);  // invalid header: "api"
  Json h = cli_.History();
  ASSERT_EQ(h["changes"].size(), 3u) << h.dump(1);
  const Json& drag = h["changes"][0];
  EXPECT_EQ(drag["source"], "page");
  EXPECT_EQ(drag["changes"]["adrc.roll.beta1"]["old"], Def("adrc.roll.beta1"));
  EXPECT_EQ(drag["changes"]["adrc.roll.beta1"]["new"], 33);
  EXPECT_TRUE(drag["t"].is_number());
  EXPECT_TRUE(drag["wall"].is_string());
  EXPECT_EQ(h["changes"][1]["source"], "script");
  EXPECT_EQ(h["changes"][1]["changes"].size(), 2u);  // plant keys are recorded too
  // No header and an invalid one are both "api": the two smc.M changes merge into one.
  EXPECT_EQ(h["changes"][2]["source"], "api");
  EXPECT_EQ(h["changes"][2]["changes"]["smc.M"]["old"], Def("smc.M"));
  EXPECT_EQ(h["changes"][2]["changes"]["smc.M"]["new"], 13);
  EXPECT_EQ(h["can_undo"], true);
  EXPECT_EQ(h["can_redo"], false);
}

TEST_F(HistoryTest, UndoRedoAndANewChangeAfterUndo) {
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":40})", "page"), 200);
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.k1":7})", "page"), 200);
  auto r = cli_.Control(R"({"action":"undo"})");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(cli_.Param("adrc.roll.k1"), Def("adrc.roll.k1"));
  EXPECT_EQ(cli_.Param("adrc.roll.beta1"), 40);
  ASSERT_EQ(cli_.Control(R"({"action":"undo"})")->status, 200);
  EXPECT_EQ(cli_.Param("adrc.roll.beta1"), Def("adrc.roll.beta1"));
  r = cli_.Control(R"({"action":"undo"})");
  EXPECT_EQ(r->status, 409) << r->body;  // nothing left
  ASSERT_EQ(cli_.Control(R"({"action":"redo"})")->status, 200);
  EXPECT_EQ(cli_.Param("adrc.roll.beta1"), 40);
  Json h = cli_.History();
  EXPECT_EQ(h["changes"][1]["undone"], true);
  EXPECT_EQ(h["can_redo"], true);
  ASSERT_EQ(cli_.Patch(R"({"smc.M":11})", "page"), 200);  // drops the undone k1 change
  h = cli_.History();
  ASSERT_EQ(h["changes"].size(), 2u);
  EXPECT_EQ(h["can_redo"], false);
  EXPECT_EQ(cli_.Control(R"({"action":"redo"})")->status, 409);
  EXPECT_EQ(cli_.Control(R"({"action":"undo","to":1})")->status, 422);
}

TEST_F(HistoryTest, RevertToAnEntryIsOneChangeThatCanBeUndone) {
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":40})", "page"), 200);
  const std::uint64_t first = cli_.History()["changes"][0]["id"];
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.k1":7,"pid.x.kp":1})", "script"), 200);
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":50})", "script"), 200);
  auto r = cli_.Control(R"({"action":"revert","to":)" + std::to_string(first) + "}");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(cli_.Param("adrc.roll.beta1"), 40);
  EXPECT_EQ(cli_.Param("adrc.roll.k1"), Def("adrc.roll.k1"));
  EXPECT_EQ(cli_.Param("pid.x.kp"), Def("pid.x.kp"));
  Json h = cli_.History();
  ASSERT_EQ(h["changes"].size(), 4u);
  EXPECT_EQ(h["changes"][3]["source"], "revert");
  ASSERT_EQ(cli_.Control(R"({"action":"undo"})")->status, 200);  // undo the revert
  EXPECT_EQ(cli_.Param("adrc.roll.beta1"), 50);
  EXPECT_EQ(cli_.Param("adrc.roll.k1"), 7);
  ASSERT_EQ(cli_.Control(R"({"action":"revert","to":0})")->status, 200);  // the very start
  EXPECT_EQ(cli_.Param("adrc.roll.beta1"), Def("adrc.roll.beta1"));
  EXPECT_EQ(cli_.Control(R"({"action":"revert","to":9999})")->status, 404);
  EXPECT_EQ(cli_.Control(R"({"action":"revert"})")->status, 422);
}

TEST_F(HistoryTest, AGainSetApplyIsRecordedAsOneChange) {
  auto put = cli_.c().Put("/api/gainsets/g1", R"({"params":{"adrc.roll.beta1":44,"smc.M":9}})",
                          "application/json");
  ASSERT_EQ(put->status, 201);
  auto r =
      cli_.c("page").Post("/api/sessions/default/gainset", R"({"name":"g1"})", "application/json");
  ASSERT_EQ(r->status, 200) << r->body;
  Json h = cli_.History();
  ASSERT_EQ(h["changes"].size(), 1u);
  EXPECT_EQ(h["changes"][0]["source"], "gainset");
  EXPECT_EQ(h["changes"][0]["note"], "g1");
  EXPECT_EQ(h["changes"][0]["changes"].size(), 2u);
  ASSERT_EQ(cli_.Control(R"({"action":"undo"})")->status, 200);
  EXPECT_EQ(cli_.Param("smc.M"), Def("smc.M"));
}

// --- autosave and the restore point -----------------------------------------------------------

/// Polls until the autosave of `session` holds `key` = `value`; returns the seconds it took
/// (or a large number).
double WaitForAutosave(const Client& c, const std::string& key, double value, double limit) {
  const auto t0 = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - t0).count() < limit) {
    auto r = c.c().Get("/api/gainsets/autosave:default");
    if (r && r->status == 200 && Json::parse(r->body)["params"][key] == value)
      return std::chrono::duration<double>(Clock::now() - t0).count();
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  return 1e9;
}

TEST_F(HistoryTest, AutosavesWithinTwoSecondsAndOffersTheValuesAfterARestart) {
  EXPECT_EQ(cli_.c().Get("/api/gainsets/autosave:default")->status, 404);  // nothing changed
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":47})", "page"), 200);
  // "At most 2 s after the last change" in every build, sanitized ones too (CI runs the server
  // tests only sanitized): the autosave is a timer (a pass every autosave_ms = 500 ms) plus one
  // store write (one transaction, the session's controller gains), so the wait is at most
  // 0.5 s + one write + one 25 ms poll of GET. The sanitizers slow the CPU part (milliseconds
  // at -O3), not the timer, which leaves well over a second of slack for them. scripts/test.sh
  // runs it alone (TIMED), as every test with a wall-clock bound.
  const double limit = 2.0;
  EXPECT_LT(WaitForAutosave(cli_, "adrc.roll.beta1", 47, limit), limit);
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.beta1":48})", "page"), 200);
  EXPECT_LT(WaitForAutosave(cli_, "adrc.roll.beta1", 48, limit), limit);

  server_->Stop();
  server_ = StartInProcessServer(dir_.path());
  Client again{server_->port()};
  EXPECT_EQ(again.Param("adrc.roll.beta1"), Def("adrc.roll.beta1"));  // a fresh session
  Json point = again.GetJson("/api/gainsets/restart:default");
  EXPECT_EQ(point["params"]["adrc.roll.beta1"], 48);
  EXPECT_EQ(point["reserved"], true);
  EXPECT_EQ(again.c().Get("/api/gainsets/autosave:default")->status, 404);  // moved
  auto r = again.c("page").Post("/api/sessions/default/gainset", R"({"name":"restart:default"})",
                                "application/json");
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_EQ(again.Param("adrc.roll.beta1"), 48);  // restored in one call
}

// --- POST /api/compare ------------------------------------------------------------------------

TEST_F(HistoryTest, CompareAWithItselfGivesZeroDifferences) {
  const std::string body = R"({"scenario":"paper-4.1","duration":3,"seed":7,"controller":"pid-adrc",
     "disturbances":[{"kind":"noise","channel":"roll","magnitude":0.05,"start":0.5}],
     "a":{"params":{"adrc.roll.beta1":40}},"b":{"params":{"adrc.roll.beta1":40}}})";
  auto r = cli_.c().Post("/api/compare", body, "application/json");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200) << r->body;
  Json j = Json::parse(r->body);
  std::size_t cells = 0;
  for (const auto& [axis, metrics] : j["delta"].items())
    for (const auto& [m, cell] : metrics.items()) {
      if (cell["diff"].is_null()) continue;
      ++cells;
      EXPECT_EQ(cell["diff"], 0) << axis << "." << m;
      EXPECT_EQ(cell["percent"], 0) << axis << "." << m;
    }
  EXPECT_GT(cells, 20u);
  EXPECT_EQ(j["a"]["series"], j["b"]["series"]);
  // The same request twice: the same answer, byte for byte.
  EXPECT_EQ(cli_.c().Post("/api/compare", body, "application/json")->body, r->body);
}

TEST_F(HistoryTest, CompareSeesADifferenceAndTakesSetsAndSessions) {
  ASSERT_EQ(cli_.c()
                .Put("/api/gainsets/soft", R"({"params":{"adrc.roll.k1":3}})", "application/json")
                ->status,
            201);
  ASSERT_EQ(cli_.Patch(R"({"adrc.roll.k1":12})", "page"), 200);
  auto r = cli_.c().Post("/api/compare",
                         R"({"scenario":"paper-4.1","duration":4,"a":{"gainset":"soft"},
                             "b":{"session":"default"}})",
                         "application/json");
  ASSERT_EQ(r->status, 200) << r->body;
  Json j = Json::parse(r->body);
  const Json& iae = j["delta"]["roll"]["iae"];
  ASSERT_TRUE(iae["diff"].is_number()) << iae.dump();
  EXPECT_NE(iae["diff"], 0);
  EXPECT_DOUBLE_EQ(iae["diff"].get<double>(), iae["b"].get<double>() - iae["a"].get<double>());
  EXPECT_EQ(j["a"]["series"]["t"].size(), j["b"]["series"]["t"].size());
}

TEST_F(HistoryTest, CompareErrorsAreAnsweredAsForSimulate) {
  auto post = [&](const std::string& b) {
    auto r = cli_.c().Post("/api/compare", b, "application/json");
    return r ? r->status : -1;
  };
  EXPECT_EQ(post(R"({"a":{"params":{}}})"), 400);  // no b
  EXPECT_EQ(post(R"({"a":{"params":{}},"b":{"params":{},"session":"default"}})"), 400);
  EXPECT_EQ(post(R"({"a":{"params":{}},"b":{"gainset":"nope"}})"), 404);
  EXPECT_EQ(post(R"({"a":{"params":{}},"b":{"session":"nope"}})"), 404);
  EXPECT_EQ(post(R"({"a":{"params":{"smc.M":-1}},"b":{"params":{}}})"), 422);
  EXPECT_EQ(post(R"({"a":{"params":{"plant.m":2}},"b":{"params":{}}})"), 422);
  EXPECT_EQ(post(R"({"scenario":"nope","a":{"params":{}},"b":{"params":{}}})"), 422);
  EXPECT_EQ(post(R"({"duration":-1,"a":{"params":{}},"b":{"params":{}}})"), 422);
  EXPECT_EQ(post(R"({"controller":"nope","a":{"params":{}},"b":{"params":{}}})"), 422);
  EXPECT_EQ(post(R"({"bogus":1,"a":{"params":{}},"b":{"params":{}}})"), 400);
  EXPECT_EQ(post("{broken"), 400);
}

}  // namespace
}  // namespace quadlab::history_test
