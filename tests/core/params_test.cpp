// The parameter table (DESIGN.md §6) and ApplyParamPatch's all-or-nothing validation.
#include "params.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

// quadlab::params_test: a unity build puts several test files in one translation unit.
namespace quadlab::params_test {
namespace {

TEST(ParamTableTest, DefaultsEqualStructDefaults) {
  // The table's "def" column is what the page and the API advertise; the structs' brace
  // defaults are what the simulation flies. They must be the same number, exactly.
  const Params defaults;
  for (const ParamInfo& row : ParamTable()) EXPECT_EQ(GetParam(defaults, row), row.def) << row.key;
}

TEST(ParamTableTest, DefaultsWithinRange) {
  for (const ParamInfo& row : ParamTable()) {
    EXPECT_LE(row.min, row.def) << row.key;
    EXPECT_LE(row.def, row.max) << row.key;
    EXPECT_LT(row.min, row.max) << row.key;
    EXPECT_GT(row.step, 0) << row.key;
    EXPECT_LE(row.step, row.max - row.min) << row.key;
    EXPECT_TRUE(std::isfinite(row.min) && std::isfinite(row.max)) << row.key;
    if (row.kind == ParamKind::kBool) {
      EXPECT_EQ(row.min, 0) << row.key;
      EXPECT_EQ(row.max, 1) << row.key;
      EXPECT_EQ(row.step, 1) << row.key;
    }
  }
}

TEST(ParamTableTest, KeysUniqueAndDocumented) {
  std::set<std::string> keys;
  for (const ParamInfo& row : ParamTable()) {
    EXPECT_TRUE(keys.insert(row.key).second) << "duplicate key " << row.key;
    EXPECT_FALSE(row.group.empty()) << row.key;
    EXPECT_FALSE(row.label.empty()) << row.key;
    EXPECT_FALSE(row.doc.empty()) << row.key;
    EXPECT_EQ(FindParam(row.key), &row);
  }
  EXPECT_EQ(FindParam("no.such.key"), nullptr);
}

TEST(ParamTableTest, HasTheDesignKeys) {
  // DESIGN.md §6 names these keys; the page and scripted clients use them.
  for (const char* axis : {"roll", "pitch", "yaw"}) {
    for (const char* f : {"r", "h0", "beta1", "beta2", "beta3", "alpha1", "alpha2", "delta", "b0",
                          "k1", "k2", "alpha3", "alpha4"})
      EXPECT_NE(FindParam(std::string("adrc.") + axis + "." + f), nullptr) << axis << " " << f;
    for (const char* f : {"wo", "wc", "b0"})
      EXPECT_NE(FindParam(std::string("ladrc.") + axis + "." + f), nullptr) << axis << " " << f;
    EXPECT_NE(FindParam(std::string("att_pid.") + axis + ".kp"), nullptr);
  }
  for (const char* k :
       {"plant.m",    "plant.g",  "plant.l",  "plant.K1",   "plant.K6", "plant.I1",
        "plant.I3",   "plant.dI", "pid.x.kp", "pid.y.ki",   "pid.z.kd", "pid.tilt_max",
        "smc.alpha1", "smc.eps1", "smc.k1",   "smc.alpha4", "smc.eps4", "smc.k4",
        "smc.c1",     "smc.c2",   "smc.c3",   "smc.M"})
    EXPECT_NE(FindParam(k), nullptr) << k;
}

TEST(ParamTableTest, EveryRowWritesItsOwnField) {
  // Each row's accessor must point at a distinct field: writing one row changes that row's
  // value and no other row's (catches copy-paste slips such as two rows sharing pid.x.kp).
  const auto& table = ParamTable();
  const Params defaults;
  for (std::size_t i = 0; i < table.size(); ++i) {
    Params p;
    const double v = GetParam(defaults, table[i]) == table[i].max ? table[i].min : table[i].max;
    table[i].ref(p) = v;
    EXPECT_EQ(GetParam(p, table[i]), v) << table[i].key;
    for (std::size_t j = 0; j < table.size(); ++j) {
      if (j == i) continue;
      EXPECT_EQ(GetParam(p, table[j]), GetParam(defaults, table[j]))
          << table[i].key << " moved " << table[j].key;
    }
  }
}

TEST(ParamTableTest, SliderScaleColumn) {
  // Log where a linear slider would put the default in the bottom 5 % (max >= 20 x default);
  // the default then sits in the middle of the travel (20..90 %), so it can be tuned both ways.
  int logs = 0;
  for (const auto& p : ParamTable()) {
    const bool wide = p.kind == ParamKind::kReal && p.min >= 0 && p.def > 0 && p.max >= 20 * p.def;
    EXPECT_EQ(p.slider == ParamSlider::kLog, wide) << p.key;
    if (p.slider == ParamSlider::kLog) {
      ++logs;
      EXPECT_GT(p.slider_min, 0) << p.key;
      EXPECT_GE(p.slider_min, p.min) << p.key;
      const double f = std::log(p.def / p.slider_min) / std::log(p.max / p.slider_min);
      EXPECT_GT(f, 0.2) << p.key;
      EXPECT_LT(f, 0.9) << p.key;
    } else {
      EXPECT_EQ(p.slider_min, p.min) << p.key;
    }
  }
  EXPECT_GE(logs, 10);
  EXPECT_EQ(FindParam("adrc.roll.beta3")->slider, ParamSlider::kLog);
  EXPECT_EQ(FindParam("adrc.roll.beta3")->slider_min, 10);  // 1000^2 / 100000
  EXPECT_EQ(FindParam("adrc.roll.beta2")->slider, ParamSlider::kLog);
  EXPECT_EQ(FindParam("adrc.roll.alpha1")->slider, ParamSlider::kLinear);
  EXPECT_EQ(FindParam("plant.g")->slider, ParamSlider::kLinear);
}

TEST(ApplyParamPatchTest, ValidPatchAppliesAll) {
  Params p;
  const auto errors = ApplyParamPatch(
      p, {{"adrc.roll.beta1", 40}, {"plant.dI", 0.05}, {"plant.literal_z", 1}, {"pid.z.kp", 20}});
  EXPECT_TRUE(errors.empty());
  EXPECT_EQ(p.adrc[0].eso.beta1, 40);
  EXPECT_EQ(p.plant.dI, 0.05);
  EXPECT_EQ(p.plant.literal_z, 1);
  EXPECT_EQ(p.pid.z.kp, 20);  // the range's upper end is accepted
  EXPECT_TRUE(ApplyParamPatch(p, {}).empty());
}

TEST(ApplyParamPatchTest, OneGoodTwoBadChangesNothing) {
  Params p;
  const auto errors =
      ApplyParamPatch(p, {{"adrc.roll.beta1", 40}, {"adrc.roll.beta9", 1}, {"plant.m", -3}});
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0].key, "adrc.roll.beta9");
  EXPECT_EQ(errors[0].code, "unknown_parameter");
  EXPECT_EQ(errors[1].key, "plant.m");
  EXPECT_EQ(errors[1].code, "out_of_range");
  EXPECT_NE(errors[1].message.find("plant.m"), std::string::npos) << errors[1].message;
  EXPECT_FALSE(errors[0].message.empty());
  // Nothing applied, not even the good key.
  const Params defaults;
  for (const ParamInfo& row : ParamTable())
    EXPECT_EQ(GetParam(p, row), GetParam(defaults, row)) << row.key;
}

TEST(ApplyParamPatchTest, ErrorCodesPerKindOfMistake) {
  struct Case {
    const char* key;
    double value;
    const char* code;
  };
  const Case cases[] = {
      {"nope", 1, "unknown_parameter"},
      {"adrc.roll.beta1", std::numeric_limits<double>::quiet_NaN(), "not_finite"},
      {"adrc.roll.beta1", std::numeric_limits<double>::infinity(), "not_finite"},
      {"adrc.roll.beta1", 1e9, "out_of_range"},
      {"adrc.roll.b0", 0.0, "out_of_range"},  // b0 = 0 would divide by zero
      {"plant.literal_z", 0.5, "not_integer"},
      {"plant.rotor_limits", 2, "out_of_range"},
  };
  for (const Case& c : cases) {
    Params p;
    const auto errors = ApplyParamPatch(p, {{c.key, c.value}});
    ASSERT_EQ(errors.size(), 1u) << c.key << " = " << c.value;
    EXPECT_EQ(errors[0].key, c.key);
    EXPECT_EQ(errors[0].code, c.code) << c.key << " = " << c.value;
  }
}

TEST(ApplyParamPatchTest, RangeEndsAccepted) {
  for (const ParamInfo& row : ParamTable()) {
    Params p;
    EXPECT_TRUE(ApplyParamPatch(p, {{row.key, row.min}}).empty()) << row.key;
    EXPECT_EQ(GetParam(p, row), row.min);
    EXPECT_TRUE(ApplyParamPatch(p, {{row.key, row.max}}).empty()) << row.key;
    EXPECT_EQ(GetParam(p, row), row.max);
  }
}

}  // namespace
}  // namespace quadlab::params_test
