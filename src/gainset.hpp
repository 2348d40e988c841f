// Gain sets (issue 15): the controller part of the parameter table, saved under a name. Pure
// rules over ParamTable(): which keys are gains, which names are valid, how a stored set (maybe
// from another version) becomes exact values to apply. Storage is server/store/.
#pragma once

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "params.hpp"

namespace quadlab {

using GainValues = std::vector<std::pair<std::string, double>>;

/// A controller key (groups pid.*, adrc.*, smc.*, ladrc.*, att_pid.*). Plant, scenario and
/// metrics keys are not gains: a gain set never changes them.
bool IsGainKey(std::string_view key);
/// The gain rows of the table, in table order.
const std::vector<const ParamInfo*>& GainTable();

/// "" if `name` is a valid user name: 1-64 characters of [A-Za-z0-9 _.-]; else the reason.
std::string GainSetNameError(std::string_view name);
/// Names the server keeps for itself (outside the rule above, so no user set can take them):
/// "autosave:<session>" (the live values, at most 2 s old) and "restart:<session>" (the
/// autosave found at the last start, offered for restore).
bool IsReservedGainSetName(std::string_view name);
std::string AutosaveName(std::string_view session);
std::string RestartName(std::string_view session);
/// True for a name a request may read: a valid user name or a reserved one.
bool IsReadableGainSetName(std::string_view name);

/// Every gain key with its value in `p`, in table order.
GainValues GainValuesOf(const Params& p);

/// A PUT body's values, checked as PATCH checks them (unknown_parameter, out_of_range,
/// not_finite, not_integer) plus `not_a_gain` for a key outside the gain groups. On success
/// `*full` is every gain key: the given values, the table's defaults for keys left out.
std::vector<ParamError> CheckGainValues(const GainValues& given, GainValues* full);

/// A stored set (maybe saved by another version) resolved against today's table: every gain
/// key, in table order; a stored key unknown today, not a gain, or whose value is out of
/// today's range is ignored with a warning; a missing key takes the default (one warning).
struct ResolvedGains {
  GainValues values;
  std::vector<std::string> warnings;
};
ResolvedGains ResolveStoredGains(const GainValues& stored);

/// How many of `values` differ from the table's defaults.
std::size_t CountNonDefault(const GainValues& values);

}  // namespace quadlab
