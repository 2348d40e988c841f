// The decoders' shared pieces (server/wire/decode.cpp, decode_simulate.cpp): reading typed,
// ranged fields of a JSON object with the field's path in every error, and the checks of the
// ids every request shares (scenario, controllers). Internal to the wire layer.
#pragma once

#include <cmath>
#include <initializer_list>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "codec.hpp"
#include "request_messages.hpp"

namespace quadlab::decode {

inline constexpr double kMaxExactInteger = 9007199254740992.0;  // 2^53

inline std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) out += ", ";
    out += v[i];
  }
  return out;
}

/// "a, b, c" of a list of ids (the enum <-> string tables).
template <class List>
inline std::string JoinIds(const List& ids) {
  std::string out;
  for (const auto& id : ids) {
    if (!out.empty()) out += ", ";
    out += std::string(id);
  }
  return out;
}

inline std::string FieldPath(std::string_view path, std::string_view key) {
  if (path.empty()) return std::string(key);
  std::string out(path);
  out += '.';
  out += key;
  return out;
}

inline std::string FormatRange(double lo, double hi) {
  std::string s = "[";
  AppendJsonNumber(s, lo);
  s += ", ";
  AppendJsonNumber(s, hi);
  s += "]";
  return s;
}

inline ApiError BadType(const std::string& field, std::string_view what) {
  return MakeError(400, "bad_type", field + " must be " + std::string(what), field);
}

inline ApiError OutOfRange(const std::string& field, double lo, double hi) {
  return MakeError(422, "out_of_range", field + " must be in " + FormatRange(lo, hi), field);
}

/// 400 unless every key of the object `j` is in `allowed`.
inline std::optional<ApiError> CheckKeys(const Json& j, std::string_view path,
                                         std::initializer_list<std::string_view> allowed) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (auto a : allowed) known = known || it.key() == a;
    if (!known) {
      std::vector<std::string> names(allowed.begin(), allowed.end());
      const std::string f = FieldPath(path, it.key());
      return MakeError(400, "bad_request",
                       "unknown field '" + f + "' (allowed: " + Join(names) + ")", f);
    }
  }
  return std::nullopt;
}

/// Reads an optional number in [lo, hi]. Absent (or null when null_is_absent) leaves `out`.
inline std::optional<ApiError> ReadNumber(const Json& j, std::string_view path, const char* key,
                                          double lo, double hi, std::optional<double>& out,
                                          bool null_is_absent = false) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (it->is_null() && null_is_absent) return std::nullopt;
  if (!it->is_number()) return BadType(f, "a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) return MakeError(422, "not_finite", f + " must be finite", f);
  if (v < lo || v > hi) return OutOfRange(f, lo, hi);
  out = v;
  return std::nullopt;
}

/// Reads an optional non-negative integer <= hi (an integral float up to 2^53 is accepted).
inline std::optional<ApiError> ReadUnsigned(const Json& j, std::string_view path, const char* key,
                                            std::uint64_t lo, std::uint64_t hi,
                                            std::optional<std::uint64_t>& out) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (!it->is_number()) return BadType(f, "an integer");
  std::uint64_t v = 0;
  if (it->is_number_unsigned()) {
    v = it->get<std::uint64_t>();
  } else if (it->is_number_integer()) {
    const auto s = it->get<std::int64_t>();
    if (s < 0) return OutOfRange(f, static_cast<double>(lo), static_cast<double>(hi));
    v = static_cast<std::uint64_t>(s);
  } else {
    const double d = it->get<double>();
    if (!std::isfinite(d) || d != std::floor(d) || std::fabs(d) > kMaxExactInteger)
      return MakeError(422, "not_integer", f + " must be an integer", f);
    if (d < 0) return OutOfRange(f, static_cast<double>(lo), static_cast<double>(hi));
    v = static_cast<std::uint64_t>(d);
  }
  if (v < lo || v > hi) return OutOfRange(f, static_cast<double>(lo), static_cast<double>(hi));
  out = v;
  return std::nullopt;
}

inline std::optional<ApiError> ReadString(const Json& j, std::string_view path, const char* key,
                                          std::optional<std::string>& out) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (!it->is_string()) return BadType(f, "a string");
  out = it->get<std::string>();
  return std::nullopt;
}

inline std::optional<ApiError> ReadBool(const Json& j, std::string_view path, const char* key,
                                        std::optional<bool>& out) {
  auto it = j.find(key);
  if (it == j.end()) return std::nullopt;
  const std::string f = FieldPath(path, key);
  if (!it->is_boolean()) return BadType(f, "true or false");
  out = it->get<bool>();
  return std::nullopt;
}

inline std::vector<std::string> ScenarioIds() {
  std::vector<std::string> ids;
  for (const auto& s : Scenarios()) ids.push_back(s.id);
  return ids;
}

inline std::vector<std::string> ControllerIds() {
  std::vector<std::string> ids;
  for (auto k : kAllControllers) ids.emplace_back(ControllerId(k));
  return ids;
}

inline std::optional<ApiError> CheckScenario(const std::string& id, const std::string& field) {
  if (id.size() > 64 || FindScenario(id) == nullptr) {
    return MakeError(
        422, "invalid",
        "unknown scenario '" + id.substr(0, 64) + "' (one of " + Join(ScenarioIds()) + ")", field);
  }
  return std::nullopt;
}

inline Result<std::vector<ControllerKind>> DecodeControllers(const Json& j,
                                                             const std::string& field,
                                                             const DecodeLimits& lim) {
  if (!j.is_array()) return BadType(field, "an array of controller ids");
  if (j.empty()) return MakeError(422, "invalid", field + " must not be empty", field);
  if (j.size() > lim.max_controllers) {
    return MakeError(422, "out_of_range",
                     field + " has more than " + std::to_string(lim.max_controllers) + " entries",
                     field);
  }
  std::vector<ControllerKind> out;
  std::set<ControllerKind> seen;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string f = field + "[" + std::to_string(i) + "]";
    if (!j[i].is_string()) return BadType(f, "a controller id string");
    const auto& s = j[i].get_ref<const std::string&>();
    auto k = ParseControllerId(s);
    if (!k) {
      return MakeError(
          422, "invalid",
          "unknown controller '" + s.substr(0, 64) + "' (one of " + Join(ControllerIds()) + ")", f);
    }
    if (!seen.insert(*k).second)
      return MakeError(422, "invalid", "controller '" + s + "' listed twice", f);
    out.push_back(*k);
  }
  return out;
}

// --- Reading the fields of a declared message (messages.hpp) --------------------------------

/// 400 unless every key of the object `j` is a field of `m`.
inline std::optional<ApiError> CheckKeys(const Json& j, std::string_view path, const Message& m) {
  for (auto it = j.begin(); it != j.end(); ++it) {
    bool known = false;
    for (const MessageField& f : m.fields) known = known || it.key() == f.name;
    if (!known) {
      std::vector<std::string> names;
      for (const MessageField& f : m.fields) names.emplace_back(f.name);
      const std::string f = FieldPath(path, it.key());
      return MakeError(400, "bad_request",
                       "unknown field '" + f + "' (allowed: " + Join(names) + ")", f);
    }
  }
  return std::nullopt;
}

/// An optional number field in its declared range (null is absent when it is nullable). The
/// names of a message are string literals, so `name.data()` ends in a NUL.
inline std::optional<ApiError> ReadNumber(const Json& j, std::string_view path,
                                          const MessageField& f, std::optional<double>& out) {
  return ReadNumber(j, path, f.name.data(), f.lo, f.hi, out, f.nullable);
}

/// An optional integer field in its declared range (an upper bound of 2^64 - 1 or more, which
/// a double rounds up to 2^64, is every uint64).
inline std::optional<ApiError> ReadUnsigned(const Json& j, std::string_view path,
                                            const MessageField& f,
                                            std::optional<std::uint64_t>& out) {
  const std::uint64_t lo = f.lo > 0 ? static_cast<std::uint64_t>(f.lo) : 0;
  const std::uint64_t hi =
      f.hi >= 18446744073709551615.0 ? UINT64_MAX : static_cast<std::uint64_t>(f.hi);
  return ReadUnsigned(j, path, f.name.data(), lo, hi, out);
}

/// Runs `f` and turns any escaping exception into a 400 (decoders must never throw).
/// The optional "params" member of a body into `out` (a ParamPatch; its error names "params"
/// when it names no key).
inline std::optional<ApiError> ReadParams(const Json& j, const DecodeLimits& lim,
                                          ParamPatchRequest& out) {
  auto it = j.find("params");
  if (it == j.end()) return std::nullopt;
  auto p = DecodeParamPatchJson(*it, lim);
  if (!p) {
    ApiError e = p.error();
    if (e.field.empty()) e.field = "params";
    return e;
  }
  out = std::move(p.value());
  return std::nullopt;
}

template <class T, class F>
Result<T> Guard(F&& f) {
  try {
    return f();
  } catch (const std::exception&) {
    return MakeError(400, "bad_request", "the request could not be decoded");
  } catch (...) {
    return MakeError(400, "bad_request", "the request could not be decoded");
  }
}

}  // namespace quadlab::decode
