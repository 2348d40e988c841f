// The fields of the batch request (POST /api/simulate's body and its "sweep" member), declared
// once (issue 11): the decoder (codec.cpp) reads their ranges from here, the OpenAPI document
// (openapi.cpp) their ranges and docs, and `quadlab run` (cli_run.cpp) its flags and usage text.
// No I/O; the decoder's fuzzer links it.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "codec.hpp"

namespace quadlab {

/// One field of the batch request.
struct SimulateField {
  /// How `quadlab run` spells the field's value on its command line.
  enum class Form {
    kNone,      // not a flag: the API's only
    kNumber,    // --dt 0.002                    -> 0.002
    kInteger,   // --seed 7                      -> 7
    kString,    // --scenario paper-4.2          -> "paper-4.2"
    kList,      // --controllers pid-adrc,smc    -> ["pid-adrc", "smc"]
    kKeyValue,  // --set K=V (repeatable)        -> {"K": V, ...}
    kJson,      // --disturbance '{...}' (rep.)  -> [{...}, ...]
    kGrid,      // --sweep K=V1,V2 (repeatable)  -> the Cartesian product as [{K: V1}, ...]
    kWidths,    // --uncertainty mass=0.1,...    -> {"mass": 0.1, ...}
    kSwitch,    // --counterfactual              -> true
  };
  std::string_view json;   // path in the JSON body: "dt", "sweep.seeds"
  std::string_view flag;   // quadlab run's flag, "" for a field of the API only
  std::string_view value;  // the flag's metavariable in the usage text
  Form form{Form::kNone};
  /// The accepted range of a number; NaN: set per door by DecodeLimits (named in `doc`).
  double lo{0}, hi{0};
  std::string doc;  // usage text and OpenAPI description (without the range)
};

/// Every field of POST /api/simulate's body and its "sweep" member, in the order of the usage
/// text. Fields whose value is an object of its own (params, reference) are described by
/// their own schemas.
const std::vector<SimulateField>& SimulateFields();
/// The field at `json` (e.g. "sweep.seeds"); a field that is not declared is a programming
/// error (std::out_of_range).
const SimulateField& SimulateFieldAt(std::string_view json);

/// The limits of `quadlab run`, next to the server's defaults (DecodeLimits{}): a local run
/// may be longer and larger than what a server accepts from a client. Documented in docs/api.md
/// ("Limits").
DecodeLimits CommandLineLimits();

}  // namespace quadlab
