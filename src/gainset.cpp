#include "gainset.hpp"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "format.hpp"

namespace quadlab {

namespace {

constexpr std::string_view kGainPrefixes[] = {"pid.", "adrc.", "smc.", "ladrc.", "att_pid."};
constexpr std::string_view kAutosave = "autosave:";
constexpr std::string_view kRestart = "restart:";

bool StartsWith(std::string_view s, std::string_view p) {
  return s.size() >= p.size() && s.compare(0, p.size(), p) == 0;
}

bool InRange(const ParamInfo& info, double v) {
  if (!std::isfinite(v) || v < info.min || v > info.max) return false;
  return info.kind == ParamKind::kReal || v == std::floor(v);
}

}  // namespace

bool IsGainKey(std::string_view key) {
  for (auto p : kGainPrefixes)
    if (StartsWith(key, p)) return FindParam(key) != nullptr;
  return false;
}

const std::vector<const ParamInfo*>& GainTable() {
  static const std::vector<const ParamInfo*> table = [] {
    std::vector<const ParamInfo*> t;
    for (const auto& info : ParamTable())
      if (IsGainKey(info.key)) t.push_back(&info);
    return t;
  }();
  return table;
}

std::string GainSetNameError(std::string_view name) {
  if (name.empty()) return "a gain-set name must not be empty";
  if (name.size() > 64) return "a gain-set name has at most 64 characters";
  for (char c : name) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == ' ' || c == '_' || c == '.' || c == '-';
    if (!ok) return "a gain-set name may only contain letters, digits, space, '_', '.' and '-'";
  }
  return {};
}

bool IsReservedGainSetName(std::string_view name) {
  for (auto p : {kAutosave, kRestart}) {
    if (StartsWith(name, p)) {
      const auto id = name.substr(p.size());
      if (id.empty() || id.size() > 64) return false;
      for (char c : id)
        if (!((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
              c == '_' || c == '-'))
          return false;
      return true;
    }
  }
  return false;
}

std::string AutosaveName(std::string_view session) {
  return std::string(kAutosave) + std::string(session);
}
std::string RestartName(std::string_view session) {
  return std::string(kRestart) + std::string(session);
}

bool IsReadableGainSetName(std::string_view name) {
  return GainSetNameError(name).empty() || IsReservedGainSetName(name);
}

GainValues GainValuesOf(const Params& p) {
  GainValues out;
  for (const ParamInfo* info : GainTable()) out.emplace_back(info->key, GetParam(p, *info));
  return out;
}

std::vector<ParamError> CheckGainValues(const GainValues& given, GainValues* full) {
  std::vector<ParamError> errors;
  GainValues gains;
  std::set<std::string> seen;
  for (const auto& [k, v] : given) {
    if (FindParam(k) && !IsGainKey(k)) {
      errors.push_back({k, "not_a_gain",
                        k + " is not a controller gain (a gain set holds only pid.*, adrc.*, "
                            "smc.*, ladrc.*, att_pid.*)"});
    } else {
      gains.emplace_back(k, v);
    }
  }
  Params scratch;  // the same checks as PATCH, on a copy
  auto range = ApplyParamPatch(scratch, gains);
  errors.insert(errors.end(), range.begin(), range.end());
  if (!errors.empty()) return errors;
  if (full) {
    std::map<std::string, double> m(gains.begin(), gains.end());
    full->clear();
    for (const ParamInfo* info : GainTable()) {
      auto it = m.find(info->key);
      full->emplace_back(info->key, it == m.end() ? info->def : it->second);
    }
  }
  return errors;
}

ResolvedGains ResolveStoredGains(const GainValues& stored) {
  ResolvedGains r;
  std::map<std::string, double> m;
  for (const auto& [k, v] : stored) {
    const ParamInfo* info = FindParam(k);
    if (!info) {
      r.warnings.push_back("unknown key '" + k + "' ignored (saved by another version?)");
    } else if (!IsGainKey(k)) {
      r.warnings.push_back("'" + k + "' is not a controller gain; ignored");
    } else if (!InRange(*info, v)) {
      r.warnings.push_back("'" + k + "' = " + FormatG(v) + " is outside today's range [" +
                           FormatG(info->min) + ", " + FormatG(info->max) + "]; the default " +
                           FormatG(info->def) + " is used");
    } else {
      m[k] = v;
    }
  }
  std::size_t missing = 0;
  std::string first;
  for (const ParamInfo* info : GainTable()) {
    auto it = m.find(info->key);
    if (it == m.end()) {
      bool listed = false;  // out of range: already warned
      for (const auto& [k, v] : stored) listed = listed || k == info->key;
      if (!listed && missing++ == 0) first = info->key;
    }
    r.values.emplace_back(info->key, it == m.end() ? info->def : it->second);
  }
  if (missing > 0)
    r.warnings.push_back(std::to_string(missing) + " key(s) missing (e.g. '" + first +
                         "'); their defaults are used");
  return r;
}

std::size_t CountNonDefault(const GainValues& values) {
  std::size_t n = 0;
  for (const auto& [k, v] : values)
    if (const ParamInfo* info = FindParam(k); info && v != info->def) ++n;
  return n;
}

}  // namespace quadlab
