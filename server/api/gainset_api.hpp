// Gain sets over REST (issue 15): the JSON of a set, the PUT body, and the routes
// (Api::BuildGainSetRoutes, in gainset_api.cpp). Storage: server/store/gainset_store.hpp.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "codec.hpp"
#include "gainset.hpp"
#include "gainset_store.hpp"
#include "sqlite.hpp"

namespace quadlab {

/// {"name","note","created","updated","controllers":[...],"scenario","non_default","reserved",
///  "params":{key: value} (every gain key, resolved), "warnings":[...]}; without params and
/// warnings for the list.
Json GainSetToJson(const GainSetRecord& r, bool with_params);

/// PUT /api/gainsets/{name}: {"note"?, "params"?: {...}} or {"note"?, "from_session": id};
/// optional informational "controllers" (ids) and "scenario".
struct GainSetPut {
  std::string note;
  std::optional<std::string> from_session;
  ParamPatchRequest params;
  std::optional<std::vector<ControllerKind>> controllers;
  std::optional<std::string> scenario;
};
Result<GainSetPut> DecodeGainSetPut(std::string_view body, const DecodeLimits& lim = {});
Result<GainSetPut> DecodeGainSetPutJson(const Json& j, const DecodeLimits& lim = {});

/// A record from a decoded body with "params" (from_session is the caller's business): 422
/// listing every bad key (the PATCH errors plus not_a_gain), nothing stored.
Result<GainSetRecord> GainSetFromPut(const std::string& name, const GainSetPut& put);

/// A storage failure as an API error: 507 storage_full for a full disk or a failed write, 503
/// busy when another writer held the lock past the busy timeout, else 500 storage_error.
ApiError StoreError(const sql::SqliteError& e);

/// 400 for a name that is neither a valid user name nor a reserved one.
std::optional<ApiError> CheckReadableName(const std::string& name);

}  // namespace quadlab
