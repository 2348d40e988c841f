// libFuzzer target over the request decoders (server/codec.cpp): parameter patch, disturbance
// spec, session spec, simulate spec, reference, control, and the `since` query. The first byte
// picks the decoder, the rest is the body. Invariants checked beyond "no crash, no sanitizer
// report": a decoder either succeeds or returns a 4xx error with a code and a message; a
// decoded patch validates all-or-nothing; a decoded disturbance is valid for the core.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "codec.hpp"

using namespace quadlab;

namespace {
void Check(bool ok) {
  if (!ok) std::abort();
}
template <class T>
void CheckError(const Result<T>& r) {
  if (r) return;
  const ApiError& e = r.error();
  Check(e.status >= 400 && e.status < 500);
  Check(!e.code.empty() && !e.message.empty());
  Check(!EncodeError(e).empty());
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view body(reinterpret_cast<const char*>(data + 1), size - 1);
  switch (data[0] % 7) {
    case 0: {
      auto r = DecodeParamPatch(body);
      CheckError(r);
      if (r) {
        Params p;
        const Params before = p;
        const auto errors = ApplyParamPatch(p, r.value().values);
        if (!errors.empty() || !r.value().errors.empty()) {
          // All or nothing: a rejected patch leaves every value as it was.
          if (!errors.empty())
            for (const auto& row : ParamTable()) Check(GetParam(p, row) == GetParam(before, row));
        } else {
          for (const auto& row : ParamTable()) {
            const double v = GetParam(p, row);
            Check(std::isfinite(v) && v >= row.min && v <= row.max);
          }
        }
      }
      break;
    }
    case 1: {
      auto r = DecodeDisturbance(body, 3.0);
      CheckError(r);
      if (r) Check(ValidateDisturbance(r.value()).empty());
      break;
    }
    case 2:
      CheckError(DecodeSessionSpec(body));
      break;
    case 3: {
      auto r = DecodeSimulateSpec(body);
      CheckError(r);
      if (r)
        Check(r.value().duration >= 0 && r.value().duration <= DecodeLimits{}.max_batch_duration);
      break;
    }
    case 4:
      CheckError(DecodeReference(body));
      break;
    case 5:
      CheckError(DecodeControl(body));
      break;
    case 6: {
      auto r = DecodeSince(body);
      CheckError(r);
      if (r) Check(!std::isnan(r.value()) && (body.empty() || std::isfinite(r.value())));
      break;
    }
  }
  return 0;
}
