// The OpenAPI document's schemas (components/schemas), split by topic: openapi_schemas.cpp
// the shared helpers and pieces and the order of the schemas in the document,
// openapi_schemas_session.cpp the live session (parameters, disturbances, control, status,
// frames, the change history), openapi_schemas_batch.cpp /api/simulate (requests, sweeps,
// series), openapi_schemas_analysis.cpp bandwidth tuning and /api/analyze,
// openapi_schemas_gainset.cpp gain sets and comparisons. openapi.cpp builds the document (paths,
// security) around them. Every file that holds a part of the large JSON literal is built at -O0,
// uninstrumented, and kept out of the fuzzer (CMakeLists.txt, tests/CMakeLists.txt).
#pragma once

#include <string>
#include <vector>

#include "api.hpp"
#include "request_messages.hpp"

namespace quadlab::openapi {

Json Ref(const std::string& name);
Json NumberSchema(const std::string& description);
Json StringEnum(const std::vector<std::string>& values, const std::string& description);

template <class List>
std::vector<std::string> Ids(const List& ids) {
  return std::vector<std::string>(ids.begin(), ids.end());
}

std::vector<std::string> ActionIds();
std::vector<std::string> ControllerIdList();
std::vector<std::string> ScenarioIdList();

/// ParamPatch: every key of the parameter table with its range and default.
Json ParamPatchSchema();

/// Schema pieces several topics use (one definition each).
struct SharedParts {
  DecodeLimits lim;
  Json controllers;     // the controllers array of SessionSpec, SimulateSpec, Control
  Json scenario;        // a scenario preset id
  Json axis_metrics;    // axis -> the metrics of a vehicle
  Json vehicle_status;  // ok, diverged, runaway
  Json failure;         // {t, reason} or null
  Json session_status;  // running, paused, partial, diverged
  Json run_status;      // ok, partial, diverged
};
SharedParts MakeSharedParts();

// Each adds its schemas to `sc` in the order the document lists them (Schemas() calls them).
// openapi_schemas.cpp:
void AddServiceSchemas(Json& sc);  // Error, WhoAmI, Health
// openapi_schemas_session.cpp:
void AddParamSchemas(Json& sc);  // Param, ParamList, ParamPatch, DisturbanceSpec, Reference
void AddSessionSpecSchema(Json& sc, const SharedParts& parts);  // SessionSpec
void AddControlSchemas(Json& sc, const SharedParts& parts);     // Control, Status
void AddFrameSchema(Json& sc, const SharedParts& parts);        // Frame
void AddParamHistorySchema(Json& sc);                           // ParamHistory
// openapi_schemas_batch.cpp:
// SimulateSpec, Sweep, SweepResult, SimulateResult
void AddSimulateSchemas(Json& sc, const SharedParts& parts);
void AddSeriesSchema(Json& sc, const SharedParts& parts);  // Series
// openapi_schemas_analysis.cpp:
void AddTuningSchemas(Json& sc);   // Bandwidths, BandwidthRequest, BandwidthResult
void AddAnalyzeSchemas(Json& sc);  // AnalyzeRequest, AnalyzeResult
// openapi_schemas_gainset.cpp:
void AddGainSetSchemas(Json& sc);  // GainValues, GainSetList, GainSet, GainSetPut
// CompareSpec, CompareResult, GainSetApply
void AddCompareSchemas(Json& sc, const SharedParts& parts);

/// The schema of a declared request message (messages.hpp): its fields' types, ranges, enums,
/// defaults and docs; parts named by the fields ("controllers", "scenario", or a schema's name).
Json SchemaOf(const Message& m, const SharedParts& parts);

/// components/schemas of the document.
Json Schemas();

}  // namespace quadlab::openapi
