// The batch request's one description (server/simulate_fields.hpp): every field the decoder
// knows is declared, every declared field is one the decoder knows, and the OpenAPI schema
// takes its docs and ranges from the declaration (issue 11).
#include "simulate_fields.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include "api.hpp"

// quadlab::simulate_fields_test: a unity build puts several test files in one translation unit.
namespace quadlab::simulate_fields_test {
namespace {

/// The names the decoder allows in an object, read from its answer to an unknown field:
/// "unknown field 'x' (allowed: a, b, c)".
std::set<std::string> Allowed(const std::string& body) {
  const auto r = DecodeSimulateSpec(body);
  EXPECT_FALSE(r.ok()) << body;
  if (r.ok()) return {};
  const std::string& m = r.error().message;
  const auto a = m.find("(allowed: ");
  EXPECT_NE(a, std::string::npos) << m;
  std::set<std::string> out;
  std::istringstream in(m.substr(a + 10, m.rfind(')') - a - 10));
  for (std::string name; std::getline(in, name, ',');) out.insert(name.substr(name[0] == ' '));
  return out;
}

TEST(SimulateFields, DeclareExactlyTheFieldsTheDecoderKnows) {
  std::set<std::string> declared;
  for (const SimulateField& f : SimulateFields()) declared.insert(std::string(f.json));
  std::set<std::string> known;
  for (const std::string& k : Allowed(R"({"zz_unknown": 1})")) known.insert(k);
  known.erase("sweep");  // an object whose fields are declared one by one
  for (const std::string& k : Allowed(R"({"sweep": {"zz_unknown": 1}})"))
    known.insert("sweep." + k);
  EXPECT_EQ(declared, known);
}

TEST(SimulateFields, TheDecoderKeepsTheDeclaredRanges) {
  for (const char* name : {"dt", "sample_period"}) {
    const SimulateField& f = SimulateFieldAt(name);
    ASSERT_TRUE(std::isfinite(f.lo) && std::isfinite(f.hi)) << name;
    const std::string key = std::string("\"") + name + "\":";
    // The bounds themselves pass (sample_period at the largest dt it is a multiple of) ...
    const std::string dt = name == std::string("dt") ? "" : R"("dt":0.01,)";
    for (double v : {f.lo, f.hi}) {
      if (name == std::string("sample_period") && v < 0.01) continue;
      std::ostringstream b;
      b.precision(17);
      b << "{" << dt << key << v << ",\"duration\":1}";
      EXPECT_TRUE(DecodeSimulateSpec(b.str()).ok()) << b.str();
    }
    // ... and just outside them fails with the declared range in the message.
    for (double v : {f.lo * 0.999, f.hi * 1.001}) {
      std::ostringstream b;
      b.precision(17);
      b << "{" << key << v << "}";
      const auto r = DecodeSimulateSpec(b.str());
      ASSERT_FALSE(r.ok()) << b.str();
      EXPECT_EQ(r.error().code, "out_of_range") << b.str();
      EXPECT_EQ(r.error().field, name);
    }
  }
  const SimulateField& u = SimulateFieldAt("sweep.uncertainty");
  for (const UncertaintyField& w : kUncertaintyFields) {
    std::ostringstream b;
    b << R"({"sweep":{"seeds":2,"uncertainty":{")" << w.name << "\":" << u.hi * 1.01 << "}}}";
    const auto r = DecodeSimulateSpec(b.str());
    ASSERT_FALSE(r.ok()) << b.str();
    EXPECT_EQ(r.error().field, std::string("sweep.uncertainty.") + w.name);
  }
}

TEST(SimulateFields, OpenApiDescribesEachFieldFromItsDeclaration) {
  SessionManager sessions(SessionOptions{}, 1);
  Api api(sessions, ApiOptions{});
  const Json doc = Json::parse(api.OpenApiJson());
  const Json& sc = doc["components"]["schemas"];
  const DecodeLimits lim{};
  for (const SimulateField& f : SimulateFields()) {
    const bool in_sweep = f.json.rfind("sweep.", 0) == 0;
    const std::string name(in_sweep ? f.json.substr(6) : f.json);
    const Json& p = sc[in_sweep ? "Sweep" : "SimulateSpec"]["properties"][name];
    ASSERT_FALSE(p.is_null()) << f.json;
    if (p.contains("$ref")) continue;
    EXPECT_EQ(p.value("description", "").rfind(f.doc, 0), 0u) << f.json << ": " << p.dump();
    if (f.form == SimulateField::Form::kNumber && std::isfinite(f.lo) && std::isfinite(f.hi)) {
      EXPECT_EQ(p.value("minimum", -1.0), f.lo) << f.json;
      EXPECT_EQ(p.value("maximum", -1.0), f.hi) << f.json;
    }
  }
  EXPECT_EQ(sc["SimulateSpec"]["properties"]["duration"]["maximum"], lim.max_batch_duration);
  for (const UncertaintyField& w : kUncertaintyFields)
    EXPECT_EQ(sc["Sweep"]["properties"]["uncertainty"]["properties"][w.name]["maximum"],
              kMaxUncertainty);
}

}  // namespace
}  // namespace quadlab::simulate_fields_test
