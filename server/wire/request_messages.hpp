// The fields of the live session's requests, declared once (issue 11), as simulate_fields.hpp
// declares the batch request's: a disturbance, a reference patch, a session spec and a control
// request. The decoders (decode.cpp) take their field names (the "allowed" list of an unknown
// field's error, in this order) and ranges from here, and the OpenAPI document
// (openapi_schemas_session.cpp) derives their schemas (SchemaOf). No I/O; the fuzzer links it.
#pragma once

#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "codec.hpp"

namespace quadlab {

/// One field of a request message.
struct MessageField {
  enum class Type {
    kNumber,   // a finite number in [lo, hi] (lo excluded when exclusive_lo)
    kInteger,  // a non-negative integer in [lo, hi]
    kString,   // a string (matching `pattern` when set)
    kBool,     // true or false
    kEnum,     // one of `ids`
    kPart,     // a value described elsewhere: `part` names it (a schema or a shared part)
  };
  std::string_view name;
  Type type{Type::kNumber};
  double lo{-std::numeric_limits<double>::infinity()};
  double hi{std::numeric_limits<double>::infinity()};
  std::string doc;               // the OpenAPI description ("" for none)
  bool nullable{false};          // null means absent
  bool required{false};          // the decoder refuses a message without it
  bool exclusive_lo{false};      // lo itself is refused (by the validation after decoding)
  std::optional<double> def;     // the documented default
  std::vector<std::string> ids;  // kEnum
  std::string part;              // kPart: "ParamPatch" ($ref), "controllers", "scenario"
  std::string pattern;           // kString: a regular expression the whole value matches
};

/// A request message: its fields in the decoder's order.
struct Message {
  std::string_view name;  // the OpenAPI schema's name
  std::vector<MessageField> fields;
  /// The field called `name`; one that is not declared is a programming error
  /// (std::out_of_range).
  const MessageField& At(std::string_view field) const;
  /// The field names, in order (the decoders' allowed keys).
  std::vector<std::string_view> Names() const;
};

/// POST /api/sessions/{id}/disturbances (and a batch request's disturbances[i]).
const Message& DisturbanceMessage();
/// PATCH /api/sessions/{id}/reference.
Message ReferenceMessage(const DecodeLimits& lim);
/// POST /api/sessions.
Message SessionSpecMessage(const DecodeLimits& lim);
/// POST /api/sessions/{id}/control.
Message ControlMessage(const DecodeLimits& lim);
/// Every message above, for the tests and the OpenAPI document.
std::vector<Message> RequestMessages(const DecodeLimits& lim);

}  // namespace quadlab
