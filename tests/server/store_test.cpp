// The gain-set store (server/store/): the SQLite wrapper, the schema and its migrations, and the
// gain-set rules of src/gainset.hpp (names, values, sets from other versions).
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <map>

#include "gainset.hpp"
#include "gainset_store.hpp"
#include "temp_dir.hpp"

// quadlab::store_test: a unity build puts several test files in one translation unit.
namespace quadlab::store_test {
namespace {

using testing_support::ReadAll;
using testing_support::TempDir;
using testing_support::WriteAll;

const std::string kV1File = std::string(QUADLAB_SOURCE_DIR) + "/tests/server/data/quadlab-v1.db";

GainSetRecord MakeSet(const std::string& name, double beta1) {
  GainSetRecord r;
  r.name = name;
  r.note = "note of " + name;
  r.controllers = "pid-adrc";
  r.scenario = "paper-4.1";
  GainValues full;
  EXPECT_TRUE(CheckGainValues({{"adrc.roll.beta1", beta1}}, &full).empty());
  r.values = full;
  return r;
}

std::map<std::string, double> AsMap(const GainValues& v) { return {v.begin(), v.end()}; }

std::string OpenError(const std::string& dir) {
  try {
    GainSetStore::Open(dir);
  } catch (const StoreOpenError& e) {
    return e.what();
  }
  return "";
}

TEST(StoreTest, CreateReplaceGetDelete) {
  TempDir dir;
  auto store = GainSetStore::Open(dir.path());
  EXPECT_EQ(store->path(), dir / "quadlab.db");
  EXPECT_EQ(store->schema_version(), GainSetStore::kSchemaVersion);
  EXPECT_FALSE(store->Get("a").has_value());

  EXPECT_TRUE(store->Put(MakeSet("a", 40)));  // created
  auto a = store->Get("a");
  ASSERT_TRUE(a);
  EXPECT_EQ(a->note, "note of a");
  EXPECT_EQ(a->controllers, "pid-adrc");
  EXPECT_EQ(a->scenario, "paper-4.1");
  EXPECT_EQ(a->values.size(), GainTable().size());
  EXPECT_EQ(AsMap(a->values).at("adrc.roll.beta1"), 40);
  EXPECT_EQ(a->created_ms, a->updated_ms);

  GainSetRecord b = MakeSet("a", 41);
  b.note = "replaced";
  EXPECT_FALSE(store->Put(b));  // replaced
  auto a2 = store->Get("a");
  ASSERT_TRUE(a2);
  EXPECT_EQ(a2->note, "replaced");
  EXPECT_EQ(AsMap(a2->values).at("adrc.roll.beta1"), 41);
  EXPECT_EQ(a2->values.size(), GainTable().size());  // old values replaced, not added to
  EXPECT_EQ(a2->created_ms, a->created_ms);          // created is kept
  EXPECT_GE(a2->updated_ms, a->updated_ms);

  EXPECT_TRUE(store->Delete("a"));
  EXPECT_FALSE(store->Delete("a"));
  EXPECT_FALSE(store->Get("a").has_value());
  EXPECT_EQ(store->IntegrityCheck(), "ok");
}

TEST(StoreTest, ListIsSortedByNameAndSurvivesReopening) {
  TempDir dir;
  {
    auto store = GainSetStore::Open(dir.path());
    store->Put(MakeSet("zeta", 31));
    store->Put(MakeSet("Alpha 1", 32));
    store->Put(MakeSet("mid.v-2_x", 33));
  }
  auto store = GainSetStore::Open(dir.path());  // a restart
  auto list = store->List();
  ASSERT_EQ(list.size(), 3u);
  EXPECT_EQ(list[0].name, "Alpha 1");
  EXPECT_EQ(list[1].name, "mid.v-2_x");
  EXPECT_EQ(list[2].name, "zeta");
  EXPECT_EQ(AsMap(list[2].values).at("adrc.roll.beta1"), 31);
  EXPECT_EQ(CountNonDefault(list[0].values), 1u);
}

TEST(StoreTest, ValuesRoundTripBitExactly) {
  TempDir dir;
  auto store = GainSetStore::Open(dir.path());
  GainSetRecord r = MakeSet("exact", 30);
  r.values[0].second = 0.1 + 0.2;  // 0.30000000000000004
  r.values[1].second = 1.0 / 3.0;
  store->Put(r);
  auto back = GainSetStore::Open(dir.path())->Get("exact");
  ASSERT_TRUE(back);
  auto m = AsMap(back->values);
  EXPECT_EQ(m.at(r.values[0].first), 0.1 + 0.2);
  EXPECT_EQ(m.at(r.values[1].first), 1.0 / 3.0);
}

TEST(StoreTest, UsesWalFullSyncAndTheApplicationId) {
  TempDir dir;
  GainSetStore::Open(dir.path())->Put(MakeSet("a", 30));
  sql::Db db(dir / "quadlab.db", SQLITE_OPEN_READONLY);
  EXPECT_EQ(db.QueryText("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(db.QueryInt("PRAGMA application_id"), GainSetStore::kApplicationId);
  EXPECT_EQ(db.QueryInt("PRAGMA user_version"), GainSetStore::kSchemaVersion);
}

TEST(StoreTest, AFailedWriteChangesNothing) {
  TempDir dir;
  auto store = GainSetStore::Open(dir.path());
  store->Put(MakeSet("a", 40));
  GainSetRecord bad = MakeSet("a", 50);
  bad.values.push_back(bad.values[0]);  // duplicate key: the PRIMARY KEY refuses the insert
  EXPECT_THROW(store->Put(bad), sql::SqliteError);
  auto a = store->Get("a");
  ASSERT_TRUE(a);
  EXPECT_EQ(AsMap(a->values).at("adrc.roll.beta1"), 40);  // rolled back as a whole
  EXPECT_EQ(a->values.size(), GainTable().size());
  EXPECT_EQ(store->IntegrityCheck(), "ok");
}

TEST(StoreTest, MigratesAVersion1File) {
  TempDir dir;
  std::filesystem::copy_file(kV1File, dir / "quadlab.db");
  {
    sql::Db db(dir / "quadlab.db", SQLITE_OPEN_READONLY);
    ASSERT_EQ(db.QueryInt("PRAGMA user_version"), 1);  // the kept file really is version 1
  }
  auto store = GainSetStore::Open(dir.path());
  EXPECT_EQ(store->schema_version(), 2);
  auto list = store->List();
  ASSERT_EQ(list.size(), 2u);
  auto stiff = store->Get("stiff roll");
  ASSERT_TRUE(stiff);
  EXPECT_EQ(stiff->note, "beta1 doubled");
  EXPECT_EQ(stiff->created_ms, 1762077600000);
  EXPECT_EQ(stiff->controllers, "");  // added by the migration
  auto resolved = ResolveStoredGains(stiff->values);
  auto m = AsMap(resolved.values);
  EXPECT_EQ(m.size(), GainTable().size());
  EXPECT_EQ(m.at("adrc.roll.beta1"), 60);
  EXPECT_EQ(m.at("adrc.roll.k1"), 7.5);
  EXPECT_EQ(m.at("pid.x.kp"), 0.8);
  EXPECT_EQ(m.at("adrc.pitch.beta1"), FindParam("adrc.pitch.beta1")->def);
  ASSERT_EQ(resolved.warnings.size(), 1u);  // the missing keys
  EXPECT_NE(resolved.warnings[0].find("missing"), std::string::npos);

  // The old set: unknown key, out-of-range value, a plant key: warnings, never applied.
  auto old = ResolveStoredGains(store->Get("old.format")->values);
  auto om = AsMap(old.values);
  EXPECT_EQ(om.count("adrc.roll.legacy_gain"), 0u);
  EXPECT_EQ(om.count("plant.m"), 0u);
  EXPECT_EQ(om.at("adrc.pitch.k1"), FindParam("adrc.pitch.k1")->def);
  EXPECT_EQ(om.at("smc.M"), 12);
  std::string all;
  for (const auto& w : old.warnings) all += w + "\n";
  EXPECT_NE(all.find("legacy_gain"), std::string::npos) << all;
  EXPECT_NE(all.find("adrc.pitch.k1"), std::string::npos) << all;
  EXPECT_NE(all.find("plant.m"), std::string::npos) << all;

  // Writes work on the migrated file, and it reopens as version 2.
  store->Put(MakeSet("new one", 35));
  store.reset();
  auto again = GainSetStore::Open(dir.path());
  EXPECT_EQ(again->schema_version(), 2);
  EXPECT_EQ(again->List().size(), 3u);
  EXPECT_EQ(again->IntegrityCheck(), "ok");
}

TEST(StoreTest, MovesAutosavesToRestartPoints) {
  TempDir dir;
  auto store = GainSetStore::Open(dir.path());
  store->Put(MakeSet(AutosaveName("default"), 44));
  store->Put(MakeSet(RestartName("default"), 11));  // an older restart point: replaced
  store->Put(MakeSet("user", 12));
  auto moved = store->MoveAutosavesToRestart();
  ASSERT_EQ(moved.size(), 1u);
  EXPECT_EQ(moved[0], "default");
  EXPECT_FALSE(store->Get(AutosaveName("default")));
  auto r = store->Get(RestartName("default"));
  ASSERT_TRUE(r);
  EXPECT_EQ(AsMap(r->values).at("adrc.roll.beta1"), 44);
  EXPECT_TRUE(store->Get("user"));
  EXPECT_TRUE(store->MoveAutosavesToRestart().empty());
  EXPECT_TRUE(store->Get(RestartName("default")));  // a second start keeps it
}

// --- bad data folders: a clear error naming the path and the reason, never a new empty db --

TEST(StoreTest, RefusesAFolderUnderARegularFile) {
  TempDir dir;
  WriteAll(dir / "file", "x");
  const std::string e = OpenError(dir / "file/sub");
  EXPECT_NE(e.find(dir / "file/sub"), std::string::npos) << e;
  EXPECT_NE(e.find("Not a directory"), std::string::npos) << e;
  const std::string e2 = OpenError(dir / "file");
  EXPECT_NE(e2.find("not a directory"), std::string::npos) << e2;
}

TEST(StoreTest, RefusesACorruptedFile) {
  TempDir dir;
  WriteAll(dir / "quadlab.db", std::string(8192, '\x5a'));
  const std::string e = OpenError(dir.path());
  EXPECT_NE(e.find(dir / "quadlab.db"), std::string::npos) << e;
  EXPECT_NE(e.find("not an SQLite database"), std::string::npos) << e;
  EXPECT_EQ(ReadAll(dir / "quadlab.db"), std::string(8192, '\x5a'));  // left as it was
}

TEST(StoreTest, RefusesADatabaseWithDamagedPages) {
  TempDir dir;
  {
    auto store = GainSetStore::Open(dir.path());
    for (int i = 0; i < 40; ++i) store->Put(MakeSet("set " + std::to_string(i), 30 + i));
    sql::Db db(dir / "quadlab.db", SQLITE_OPEN_READWRITE);
    db.Exec("PRAGMA wal_checkpoint(TRUNCATE)");
  }
  std::string bytes = ReadAll(dir / "quadlab.db");
  ASSERT_GT(bytes.size(), 4 * 4096u);
  for (std::size_t i = 4096 + 200; i < bytes.size(); i += 97) bytes[i] = '\xff';  // trash pages
  WriteAll(dir / "quadlab.db", bytes);
  const std::string e = OpenError(dir.path());
  EXPECT_NE(e.find(dir / "quadlab.db"), std::string::npos) << e;
  EXPECT_NE(e.find("corrupt"), std::string::npos) << e;
}

TEST(StoreTest, RefusesAForeignDatabase) {
  TempDir dir;
  {
    sql::Db db(dir / "quadlab.db", SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    db.Exec("CREATE TABLE photos(id INTEGER PRIMARY KEY, path TEXT)");
  }
  const std::string e = OpenError(dir.path());
  EXPECT_NE(e.find("not a QuadLab database"), std::string::npos) << e;
}

TEST(StoreTest, RefusesANewerSchema) {
  TempDir dir;
  GainSetStore::Open(dir.path());
  {
    sql::Db db(dir / "quadlab.db", SQLITE_OPEN_READWRITE);
    db.Exec("PRAGMA user_version = 99");
  }
  const std::string e = OpenError(dir.path());
  EXPECT_NE(e.find("newer QuadLab (schema 99"), std::string::npos) << e;
}

// --- the rules of src/gainset.hpp ------------------------------------------------------------

TEST(GainSetRulesTest, Names) {
  for (const std::string& ok : {std::string("a"), std::string("My set 1"), std::string("x.y-z_w"),
                                std::string("0"), std::string(64, 'n')})
    EXPECT_EQ(GainSetNameError(ok), "") << ok;
  for (const std::string& bad :
       {std::string(), std::string(65, 'n'), std::string("a/b"), std::string("autosave:default"),
        std::string("tab\there"), std::string("é"), std::string("semi;colon")})
    EXPECT_NE(GainSetNameError(bad), "") << bad;
  EXPECT_TRUE(IsReservedGainSetName("autosave:default"));
  EXPECT_TRUE(IsReservedGainSetName("restart:s-1"));
  EXPECT_FALSE(IsReservedGainSetName("autosave:"));
  EXPECT_FALSE(IsReservedGainSetName("autosave:a b"));
  EXPECT_FALSE(IsReservedGainSetName("default"));
  EXPECT_EQ(AutosaveName("s1"), "autosave:s1");
}

TEST(GainSetRulesTest, GainKeysAreTheControllerGroupsOnly) {
  EXPECT_TRUE(IsGainKey("adrc.roll.beta1"));
  EXPECT_TRUE(IsGainKey("pid.x.kp"));
  EXPECT_TRUE(IsGainKey("smc.M"));
  EXPECT_TRUE(IsGainKey("ladrc.yaw.wo"));
  EXPECT_TRUE(IsGainKey("att_pid.pitch.kd"));
  EXPECT_FALSE(IsGainKey("plant.dI"));
  EXPECT_FALSE(IsGainKey("plant.m"));
  EXPECT_FALSE(IsGainKey("metrics.band"));
  EXPECT_FALSE(IsGainKey("limits.box"));
  EXPECT_FALSE(IsGainKey("adrc.roll.nope"));
  std::size_t n = 0;
  for (const auto& info : ParamTable())
    n += info.key.rfind("plant.", 0) != 0 && info.key.rfind("metrics.", 0) != 0 &&
         info.key.rfind("limits.", 0) != 0;
  EXPECT_EQ(GainTable().size(), n);
}

TEST(GainSetRulesTest, ValuesAreCheckedLikePatch) {
  GainValues full;
  auto errors = CheckGainValues(
      {{"adrc.roll.beta1", -1}, {"nope", 1}, {"plant.m", 2}, {"adrc.printed_law", 0.5}}, &full);
  ASSERT_EQ(errors.size(), 4u);
  std::map<std::string, std::string> by_key;
  for (const auto& e : errors) by_key[e.key] = e.code;
  EXPECT_EQ(by_key["adrc.roll.beta1"], "out_of_range");
  EXPECT_EQ(by_key["nope"], "unknown_parameter");
  EXPECT_EQ(by_key["plant.m"], "not_a_gain");
  EXPECT_EQ(by_key["adrc.printed_law"], "not_integer");
  EXPECT_TRUE(full.empty());  // nothing produced

  ASSERT_TRUE(CheckGainValues({{"adrc.roll.beta1", 45}}, &full).empty());
  auto m = AsMap(full);
  EXPECT_EQ(m.size(), GainTable().size());
  EXPECT_EQ(m.at("adrc.roll.beta1"), 45);
  EXPECT_EQ(m.at("pid.z.kp"), FindParam("pid.z.kp")->def);  // left out: the default
  EXPECT_EQ(CountNonDefault(full), 1u);
}

}  // namespace
}  // namespace quadlab::store_test
