// The live session's requests, declared once (server/wire/request_messages.hpp, issue 11): the
// decoder of each knows exactly the declared fields and keeps their declared ranges, and the
// served OpenAPI document shows the same fields, ranges and enums.
#include "request_messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "api.hpp"

// quadlab::request_messages_test: a unity build puts several test files in one translation unit.
namespace quadlab::request_messages_test {
namespace {

using T = MessageField::Type;

/// A message's decoder, and the body that makes a field count (the fields that go with one
/// action only get their action).
struct Door {
  Message m;
  std::function<Result<bool>(const std::string&)> decode;
  std::function<std::string(const std::string& field, const std::string& value)> body;
};

std::vector<Door> Doors() {
  const DecodeLimits lim{};
  auto ok = [](const auto& r) -> Result<bool> {
    if (!r) return r.error();
    return true;
  };
  auto plain = [](const std::string& f, const std::string& v) {
    return "{\"" + f + "\":" + v + "}";
  };
  return {
      {DisturbanceMessage(), [ok](const std::string& b) { return ok(DecodeDisturbance(b, 0)); },
       [](const std::string& f, const std::string& v) {
         if (f == "kind" || f == "channel") {
           const std::string other = f == "kind" ? R"("channel":"roll")" : R"("kind":"step")";
           return "{" + other + ",\"" + f + "\":" + v + "}";
         }
         return R"({"kind":"step","channel":"roll",")" + f + "\":" + v + "}";
       }},
      {ReferenceMessage(lim), [ok](const std::string& b) { return ok(DecodeReference(b)); }, plain},
      {SessionSpecMessage(lim), [ok](const std::string& b) { return ok(DecodeSessionSpec(b)); },
       plain},
      {ControlMessage(lim), [ok](const std::string& b) { return ok(DecodeControl(b)); },
       [](const std::string& f, const std::string& v) {
         const std::string action = f == "steps" ? "step" : f == "to" ? "revert" : "load";
         if (f == "time_scale" || f == "action") return "{\"" + f + "\":" + v + "}";
         return R"({"action":")" + action + "\",\"" + f + "\":" + v + "}";
       }},
  };
}

std::string Text(double v) {
  std::ostringstream s;
  s.precision(17);
  s << v;
  return s.str();
}

TEST(RequestMessages, EachDecoderKnowsExactlyTheDeclaredFields) {
  for (const Door& d : Doors()) {
    SCOPED_TRACE(std::string(d.m.name));
    const auto r = d.decode(R"({"zz_unknown": 1})");
    ASSERT_FALSE(r.ok());
    std::string want;
    for (std::string_view n : d.m.Names()) want += (want.empty() ? "" : ", ") + std::string(n);
    EXPECT_NE(r.error().message.find("(allowed: " + want + ")"), std::string::npos)
        << r.error().message;
  }
}

TEST(RequestMessages, EachDecoderKeepsTheDeclaredRangesAndEnums) {
  int checked = 0;
  for (const Door& d : Doors()) {
    for (const MessageField& f : d.m.fields) {
      const std::string name(f.name);
      SCOPED_TRACE(std::string(d.m.name) + "." + name);
      if (f.type == T::kNumber || f.type == T::kInteger) {
        // Just outside each finite bound: refused, naming the field and the range ...
        std::vector<double> outside;
        if (std::isfinite(f.lo)) outside.push_back(f.lo - std::max(1.0, std::fabs(f.lo)) * 1e-3);
        if (std::isfinite(f.hi) && f.hi < 1.8e19)
          outside.push_back(f.hi + std::max(1.0, std::fabs(f.hi)) * 1e-3);
        if (f.type == T::kInteger) {
          for (double& v : outside) v = v < f.lo ? f.lo - 1 : f.hi + 1;
        }
        for (double v : outside) {
          const auto r = d.decode(d.body(name, Text(v)));
          ASSERT_FALSE(r.ok()) << v;
          EXPECT_EQ(r.error().code, "out_of_range") << v << ": " << r.error().message;
          EXPECT_EQ(r.error().field, name) << r.error().message;
          ++checked;
        }
        // ... and the bounds themselves are not out of range (an excluded lower bound is
        // refused by the validation after decoding, with another code).
        for (double v : {f.lo, f.hi}) {
          if (!std::isfinite(v) || v > 1.8e19) continue;
          const auto r = d.decode(d.body(name, Text(v)));
          if (!r.ok()) {
            EXPECT_NE(r.error().code, "out_of_range") << v << ": " << r.error().message;
          }
        }
      }
      if (f.type == T::kEnum) {
        const auto bad = d.decode(d.body(name, "\"zz-nope\""));
        ASSERT_FALSE(bad.ok());
        EXPECT_EQ(bad.error().field, name);
        for (const std::string& id : f.ids) {
          const auto r = d.decode(d.body(name, "\"" + id + "\""));
          if (!r.ok()) {
            EXPECT_NE(r.error().field, name) << id << ": " << r.error().message;
          }
        }
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 20);
}

TEST(RequestMessages, TheOpenApiSchemasAreTheDeclarations) {
  SessionManager sessions(SessionOptions{}, 1);
  Api api(sessions, ApiOptions{});
  const Json doc = Json::parse(api.OpenApiJson());
  const Json& sc = doc["components"]["schemas"];
  for (const Message& m : RequestMessages(DecodeLimits{})) {
    SCOPED_TRACE(std::string(m.name));
    const Json& s = sc[std::string(m.name)];
    ASSERT_TRUE(s.is_object());
    EXPECT_EQ(s["additionalProperties"], false);
    std::vector<std::string> names, required;
    for (auto it = s["properties"].begin(); it != s["properties"].end(); ++it)
      names.push_back(it.key());
    std::vector<std::string> want, want_required;
    for (const MessageField& f : m.fields) {
      want.emplace_back(f.name);
      if (f.required) want_required.emplace_back(f.name);
      const Json& p = s["properties"][std::string(f.name)];
      if (f.type == T::kNumber || f.type == T::kInteger) {
        EXPECT_EQ(p["type"], f.type == T::kNumber ? "number" : "integer") << f.name;
        if (std::isfinite(f.lo)) {
          EXPECT_EQ(p["minimum"], f.lo) << f.name;
        }
        if (std::isfinite(f.hi) && f.hi < 1.8e19) {
          EXPECT_EQ(p["maximum"], f.hi) << f.name;
        }
      }
      if (f.type == T::kEnum) {
        EXPECT_EQ(p["enum"], Json(f.ids)) << f.name;
      }
    }
    EXPECT_EQ(names, want);
    if (s.contains("required")) required = s["required"].get<std::vector<std::string>>();
    EXPECT_EQ(required, want_required);
  }
}

}  // namespace
}  // namespace quadlab::request_messages_test
