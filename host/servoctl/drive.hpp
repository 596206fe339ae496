// servoctl's link to one drive: parameter requests matched to answers by sequence number, the
// unlock frames, and the parameter metadata as the drive describes it.
#pragma once

#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

#include "hal/socketcan/can_socket.hpp"
#include "hostlib/cli.hpp"
#include "hostlib/number.hpp"
#include "hostlib/output_file.hpp"
#include "hostlib/param_units.hpp"
#include "params/param_table.hpp"
#include "protocol/frames.hpp"
#include "protocol/param_frames.hpp"
#include "request.hpp"
#include "table_cache.hpp"
#include "security/unlock_frames.hpp"

namespace servoctl {
using namespace hddservo;
using protocol::ParamCommand;
using protocol::ParamRequest;
using protocol::ParamResponse;

using hostlib::NoAnswer;
using hostlib::Refused;

// servoctl's exit code for the exception being handled (hostlib/cli.hpp), its message on stderr.
inline int exit_code_for_current_exception() { return hostlib::exit_code_for_current_exception("servoctl"); }

class Drive {
 public:
  Drive(hal::socketcan::CanSocket& can, std::uint8_t node, std::chrono::milliseconds timeout)
      : can_(can), node_(node), timeout_(timeout) {}

  ParamResponse ask(ParamRequest q) {
    q.seq = ++seq_;
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kParamRequestBase, node_);
    f.length = protocol::encode(q, f.data.data());
    ParamResponse r;
    exchange(f, [&](const hal::CanFrame& in) {
      return in.id == protocol::frame_id(protocol::kParamResponseBase, node_) &&
             protocol::decode(in.data.data(), in.length, r) == protocol::DecodeError::none && r.seq == q.seq;
    });
    return r;
  }

  // The unlock frames (docs/security.md). A challenge request is answered by a CHALLENGE, or by an
  // ACK [50 ...] when refused (or when the drive has no write lock); the others by an ACK.
  struct SecurityAnswer {
    bool is_challenge = false;
    security::Challenge challenge{};
    security::SecurityAck ack{};
  };
  SecurityAnswer ask_security(const security::SecurityRequest& q) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(security::kSecurityRequestBase, node_);
    f.length = security::encode(q, f.data.data());
    return security_exchange(f, q.command);
  }
  SecurityAnswer send_response(const security::Tag& tag) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(security::kUnlockResponseBase, node_);
    f.length = security::kUnlockResponseLength;
    security::encode_response(tag, f.data.data());
    return security_exchange(f, security::SecurityCommand::unlock_result);
  }

  std::uint8_t node() const { return node_; }
  hal::socketcan::CanSocket& socket() { return can_; }

  // Metadata of every parameter, as the drive describes it: from the table cache when the drive
  // reports a table hash the cache has (table_cache.hpp), else read with DESCRIBE (and cached).
  using Param = ParamMeta;
  void set_table_cache(std::optional<std::filesystem::path> dir) { cache_dir_ = std::move(dir); }
  bool table_from_cache() const { return table_from_cache_; }
  const std::vector<Param>& table() {
    if (!table_.empty()) return table_;
    // A firmware without STATE which = 2 answers malformed: read the table, cache nothing.
    const auto t = ask({ParamCommand::state, 0, protocol::kStateTable, 0, 0});
    const bool hashed = t.status == params::ParamStatus::ok;
    if (hashed && cache_dir_) {
      std::string why_not;
      if (auto cached = load_cached_table(*cache_dir_, t.data, t.arg, why_not)) {
        table_ = std::move(*cached);
        table_from_cache_ = true;
        return table_;
      }
      if (!why_not.empty())
        fmt::print(stderr, "servoctl: table cache not used ({}): reading the drive's table\n", why_not);
    }
    read_table();
    if (hashed && cache_dir_) {
      if (describe_hash(table_) != t.data) {
        fmt::print(stderr, "servoctl: the table read does not hash to the drive's {:08x}: not cached\n", t.data);
      } else {
        try {
          store_cached_table(*cache_dir_, t.data, table_);
        } catch (const hostlib::OutputError& e) {
          fmt::print(stderr, "servoctl: table not cached: {}\n", e.what());
        }
      }
    }
    return table_;
  }

  const Param& find(const std::string& name) {
    for (const auto& p : table())
      if (p.name == name) return p;
    throw std::invalid_argument(fmt::format("unknown parameter '{}' (servoctl list shows them)", name));
  }

  static ParamResponse ok(const ParamResponse& r, const char* what) {
    if (r.status != params::ParamStatus::ok)
      throw Refused(fmt::format("{}: refused: {}", what, params::to_string(r.status)));
    return r;
  }

 private:
  void read_table() {
    const auto info = ok(ask({ParamCommand::get_info, 0, 0, 0, 0}), "get_info");
    for (std::uint8_t i = 0; i < info.arg; ++i) {
      const auto h = ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeHeader, 0}), "describe").data;
      Param p{static_cast<std::uint8_t>(h & 0xFF),
              static_cast<std::int8_t>((h >> 8) & 0xFF),
              static_cast<std::uint8_t>((h >> 16) & 0xFF),
              {},
              {},
              0,
              0,
              0};
      p.name = text(i, protocol::kDescribeNameChunk);
      p.unit = text(i, protocol::kDescribeUnitChunk);
      p.min = static_cast<std::int32_t>(
          ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeMin, 0}), "describe").data);
      p.max = static_cast<std::int32_t>(
          ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeMax, 0}), "describe").data);
      p.def = static_cast<std::int32_t>(
          ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeDefault, 0}), "describe").data);
      table_.push_back(p);
    }
  }

  std::string text(std::uint8_t index, std::uint8_t base) {
    std::string s;
    for (std::uint8_t k = 0; k < protocol::kMaxNameChunks; ++k) {
      const auto c =
          ok(ask({ParamCommand::describe, 0, index, static_cast<std::uint8_t>(base + k), 0}), "describe").data;
      for (int b = 0; b < 4; ++b) {
        const char ch = static_cast<char>((c >> (8 * b)) & 0xFF);
        if (ch == 0) return s;
        s += ch;
      }
    }
    return s;
  }

  SecurityAnswer security_exchange(const hal::CanFrame& f, security::SecurityCommand expect) {
    SecurityAnswer a;
    exchange(f, [&](const hal::CanFrame& in) {
      if (expect == security::SecurityCommand::challenge_request &&
          in.id == protocol::frame_id(security::kChallengeBase, node_) &&
          security::decode_challenge(in.data.data(), in.length, a.challenge) == protocol::DecodeError::none) {
        a.is_challenge = true;
        return true;
      }
      return in.id == protocol::frame_id(security::kSecurityAckBase, node_) &&
             security::decode(in.data.data(), in.length, a.ack) == protocol::DecodeError::none &&
             a.ack.command == expect;
    });
    return a;
  }

  // Sends f and waits for the first classic standard frame `match` accepts (others are skipped).
  template <class Match>
  void exchange(const hal::CanFrame& f, Match match) {
    // Drop what queued up since the last request: the answers to the telemetry link's own
    // requests (capture ARM / UPLOAD share the response id) fill this socket's queue during a
    // long capture, and a full queue loses the answer this request waits for.
    for (hal::CanFrame stale; can_.receive(stale);) {
    }
    send_and_wait(can_, f, node_, timeout_,
                  [&](const hal::CanFrame& in) { return !in.extended && !in.fd && match(in); });
  }

  hal::socketcan::CanSocket& can_;
  std::uint8_t node_;
  std::chrono::milliseconds timeout_;
  std::uint8_t seq_ = 0;
  std::vector<Param> table_;
  std::optional<std::filesystem::path> cache_dir_;
  bool table_from_cache_ = false;
};

inline double user(const Drive::Param& p, std::int32_t raw) {
  return std::ldexp(static_cast<double>(raw), -p.frac_bits);
}
// The host's table entry of the same name (for the names of enumerated values), if it has one.
inline std::optional<std::size_t> local_index(const Drive::Param& p) {
  return params::index_of(std::string_view(p.name));
}
inline std::string shown(const Drive::Param& p, std::int32_t raw) {
  if (const auto i = local_index(p); i && (p.flags & params::kFlagEnum)) {
    const std::string name = hostlib::enum_name(*i, raw);
    if (name != std::to_string(raw)) return name;
  }
  return p.unit.empty() ? fmt::format("{}", user(p, raw)) : fmt::format("{:.7g} {}", user(p, raw), p.unit);
}
// A value as the user typed it, in the drive's own units and limits: a number, or a name for an
// enumerated parameter (`set controller pid`). Throws std::invalid_argument naming the limits.
inline std::int32_t raw_value(const Drive::Param& p, double v) {
  const double raw = std::round(std::ldexp(v, p.frac_bits));
  if (!std::isfinite(v) || raw < p.min || raw > p.max)
    throw std::invalid_argument(fmt::format("{}: {:.6g} is outside [{:.6g}, {:.6g}]{}{}", p.name, v, user(p, p.min),
                                            user(p, p.max), p.unit.empty() ? "" : " ", p.unit));
  return static_cast<std::int32_t>(raw);
}
inline std::int32_t parse_value(const Drive::Param& p, const std::string& text) {
  const auto i = local_index(p);
  if ((p.flags & params::kFlagEnum) && i)
    if (const auto e = hostlib::enum_value(*i, text)) return raw_value(p, *e);
  const std::optional<double> v = hostlib::parse_number(text);
  if (!v) {
    if ((p.flags & params::kFlagEnum) && i)
      throw std::invalid_argument(fmt::format("{}: '{}' is not one of its choices ({}, or their numbers)", p.name, text,
                                              hostlib::enum_choices(*i)));
    throw std::invalid_argument(fmt::format("{}: '{}' is not a number", p.name, text));
  }
  return raw_value(p, *v);
}
}  // namespace servoctl
