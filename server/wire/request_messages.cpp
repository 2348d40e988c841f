#include "request_messages.hpp"

#include <cstdint>
#include <stdexcept>

#include "disturbances.hpp"

namespace quadlab {

namespace {

using T = MessageField::Type;

template <std::size_t N>
std::vector<std::string> Strings(const std::array<std::string_view, N>& ids) {
  return {ids.begin(), ids.end()};
}

// (Built member by member: GCC warns of every member a designated initializer leaves out.)
MessageField Field(std::string_view name, T type, std::string doc) {
  MessageField f;
  f.name = name;
  f.type = type;
  f.doc = std::move(doc);
  return f;
}

MessageField Number(std::string_view name, double lo, double hi, std::string doc) {
  MessageField f = Field(name, T::kNumber, std::move(doc));
  f.lo = lo;
  f.hi = hi;
  return f;
}

MessageField Integer(std::string_view name, double lo, double hi, std::string doc) {
  MessageField f = Number(name, lo, hi, std::move(doc));
  f.type = T::kInteger;
  return f;
}

MessageField Part(std::string_view name, std::string part, std::string doc = "") {
  MessageField f = Field(name, T::kPart, std::move(doc));
  f.part = std::move(part);
  return f;
}

constexpr double kMaxSeed = 18446744073709551615.0;  // 2^64 - 1

Message MakeDisturbance() {
  const DisturbanceLimits dl{};
  MessageField kind = Field("kind", T::kEnum, "signal");
  kind.required = true;
  kind.ids = Strings(kDisturbanceKindIds);
  MessageField channel = Field("channel", T::kEnum, "channel");
  channel.required = true;
  channel.ids = Strings(kChannelIds);
  MessageField magnitude = Number("magnitude", -dl.max_magnitude, dl.max_magnitude,
                                  "m/s^2 or rad/s^2 (impulse: m/s or rad/s; noise/dryden: "
                                  "std/rms)");
  magnitude.def = 1;
  MessageField start = Number("start", 0, dl.max_start, "s (sim time); absent or null: now");
  start.nullable = true;
  MessageField duration =
      Number("duration", 0, 1e9, "s; absent or null: until cleared (gust: 2 s)");
  duration.nullable = true;
  duration.exclusive_lo = true;
  MessageField frequency = Number("frequency", 0, dl.max_frequency, "Hz (sine)");
  frequency.def = 1;
  MessageField sample_time =
      Number("sample_time", dl.min_sample_time, dl.max_sample_time, "s a noise value is held");
  sample_time.def = 0.01;
  MessageField tau = Number("tau", dl.min_tau, dl.max_tau, "s, Dryden correlation time");
  tau.def = 1;
  return {"DisturbanceSpec",
          {kind, channel, magnitude, start, duration, frequency, sample_time, tau}};
}

}  // namespace

const MessageField& Message::At(std::string_view field) const {
  for (const MessageField& f : fields)
    if (f.name == field) return f;
  throw std::out_of_range("no field " + std::string(field) + " in " + std::string(name));
}

std::vector<std::string_view> Message::Names() const {
  std::vector<std::string_view> out;
  for (const MessageField& f : fields) out.push_back(f.name);
  return out;
}

const Message& DisturbanceMessage() {
  static const Message m = MakeDisturbance();
  return m;
}

Message ReferenceMessage(const DecodeLimits& lim) {
  const double m = lim.max_reference;
  return {"Reference",
          {Number("x", -m, m, "m"), Number("y", -m, m, "m"), Number("z", -m, m, "m"),
           Number("yaw", -100, 100, "rad")}};
}

Message SessionSpecMessage(const DecodeLimits& lim) {
  MessageField id = Field("id", T::kString, "the session's id (default: s1, s2, ...)");
  id.pattern = "[A-Za-z0-9_-]{1,32}";
  MessageField realtime =
      Field("realtime", T::kBool, "false: created paused, advanced by control step (or resume)");
  realtime.def = 1;  // (true)
  MessageField time_scale = Number("time_scale", lim.min_time_scale, lim.max_time_scale,
                                   "simulated seconds per wall-clock second");
  time_scale.def = 1;
  return {"SessionSpec",
          {id, Part("scenario", "scenario"), Part("controllers", "controllers"),
           Integer("seed", 0, kMaxSeed, "seed of every random disturbance"), realtime, time_scale,
           Part("params", "ParamPatch")}};
}

Message ControlMessage(const DecodeLimits& lim) {
  MessageField action = Field("action", T::kEnum,
                              "what to do; undo/redo walk the change history (GET "
                              ".../params/history), revert returns to change `to`");
  for (const auto& entry : kControlActions) action.ids.emplace_back(entry.first);
  MessageField if_unused =
      Field("if_unused", T::kBool,
            "reset only if nobody uses the session: never changed by a request, no other event "
            "stream, no read in the last 10 s; the answer's \"reset\" says whether it did (the "
            "page restarts an untouched default session this way)");
  return {"Control",
          {action,
           Integer("steps", 1, static_cast<double>(lim.max_steps),
                   "physics steps (action step; pauses first)"),
           Number("time_scale", lim.min_time_scale, lim.max_time_scale,
                  "simulated seconds per wall-clock second (alone, or with an action)"),
           Part("scenario", "scenario", "action load"),
           Part("controllers", "controllers", "action load"),
           Integer("seed", 0, kMaxSeed, "action load"), if_unused,
           Integer("to", 0, kMaxSeed,
                   "action revert: the change id to return to (0: before the first)")}};
}

std::vector<Message> RequestMessages(const DecodeLimits& lim) {
  return {DisturbanceMessage(), ReferenceMessage(lim), SessionSpecMessage(lim),
          ControlMessage(lim)};
}

}  // namespace quadlab
