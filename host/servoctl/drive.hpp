// servoctl's link to one drive: parameter requests matched to answers by sequence number, the
// unlock frames, and the parameter metadata as the drive describes it.
#pragma once

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "hal/socketcan/can_socket.hpp"
#include "params/param_table.hpp"
#include "protocol/frames.hpp"
#include "protocol/param_frames.hpp"
#include "security/unlock_frames.hpp"

namespace servoctl {
using namespace hddservo;
using protocol::ParamCommand;
using protocol::ParamRequest;
using protocol::ParamResponse;

struct NoAnswer : std::runtime_error {
  using std::runtime_error::runtime_error;
};
struct Refused : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// servoctl's exit code for the exception being handled, its message on stderr: 3 no answer from
// the drive, 1 refused by the drive, 2 bad input or anything else. Call from a catch (...) block.
inline int exit_code_for_current_exception() {
  try {
    throw;
  } catch (const NoAnswer& e) {
    std::fprintf(stderr, "servoctl: %s\n", e.what());
    return 3;
  } catch (const Refused& e) {
    std::fprintf(stderr, "servoctl: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "servoctl: %s\n", e.what());
    return 2;
  }
}

class Drive {
 public:
  Drive(hal::socketcan::CanSocket& can, std::uint8_t node, std::chrono::milliseconds timeout) : can_(can), node_(node), timeout_(timeout) {}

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

  // Metadata of every parameter, as the drive describes it.
  struct Param {
    std::uint8_t id;
    std::int8_t frac_bits;
    std::uint8_t flags;
    std::string name, unit;
    std::int32_t min, max, def;
  };
  const std::vector<Param>& table() {
    if (!table_.empty()) return table_;
    const auto info = ok(ask({ParamCommand::get_info, 0, 0, 0, 0}), "get_info");
    for (std::uint8_t i = 0; i < info.arg; ++i) {
      const auto h = ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeHeader, 0}), "describe").data;
      Param p{static_cast<std::uint8_t>(h & 0xFF), static_cast<std::int8_t>((h >> 8) & 0xFF), static_cast<std::uint8_t>((h >> 16) & 0xFF), {}, {}, 0, 0, 0};
      p.name = text(i, protocol::kDescribeNameChunk);
      p.unit = text(i, protocol::kDescribeUnitChunk);
      p.min = static_cast<std::int32_t>(ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeMin, 0}), "describe").data);
      p.max = static_cast<std::int32_t>(ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeMax, 0}), "describe").data);
      p.def = static_cast<std::int32_t>(ok(ask({ParamCommand::describe, 0, i, protocol::kDescribeDefault, 0}), "describe").data);
      table_.push_back(p);
    }
    return table_;
  }

  const Param& find(const std::string& name) {
    for (const auto& p : table())
      if (p.name == name) return p;
    throw std::invalid_argument(fmt::format("unknown parameter '{}' (servoctl list shows them)", name));
  }

  static ParamResponse ok(const ParamResponse& r, const char* what) {
    if (r.status != params::ParamStatus::ok) throw Refused(fmt::format("{}: refused: {}", what, params::to_string(r.status)));
    return r;
  }

 private:
  std::string text(std::uint8_t index, std::uint8_t base) {
    std::string s;
    for (std::uint8_t k = 0; k < protocol::kMaxNameChunks; ++k) {
      const auto c = ok(ask({ParamCommand::describe, 0, index, static_cast<std::uint8_t>(base + k), 0}), "describe").data;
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
      if (expect == security::SecurityCommand::challenge_request && in.id == protocol::frame_id(security::kChallengeBase, node_) &&
          security::decode_challenge(in.data.data(), in.length, a.challenge) == protocol::DecodeError::none) {
        a.is_challenge = true;
        return true;
      }
      return in.id == protocol::frame_id(security::kSecurityAckBase, node_) &&
             security::decode(in.data.data(), in.length, a.ack) == protocol::DecodeError::none && a.ack.command == expect;
    });
    return a;
  }

  // Sends f and waits for the first frame `match` accepts (others are skipped).
  template <class Match>
  void exchange(const hal::CanFrame& f, Match match) {
    if (can_.send(f) != hal::CanSendStatus::ok) throw NoAnswer(fmt::format("{}: could not send the request", can_.interface_name()));
    const auto deadline = std::chrono::steady_clock::now() + timeout_;
    for (;;) {
      const auto left = deadline - std::chrono::steady_clock::now();
      hal::CanFrame in;
      if (left <= std::chrono::nanoseconds::zero() || !can_.receive_wait(in, std::chrono::duration_cast<std::chrono::nanoseconds>(left)))
        throw NoAnswer(fmt::format("no answer from node {} on {} within {} ms: is the drive (servo-fw) running?", node_,
                                   can_.interface_name(), timeout_.count()));
      if (!in.extended && !in.fd && match(in)) return;
    }
  }

  hal::socketcan::CanSocket& can_;
  std::uint8_t node_;
  std::chrono::milliseconds timeout_;
  std::uint8_t seq_ = 0;
  std::vector<Param> table_;
};

inline double user(const Drive::Param& p, std::int32_t raw) { return std::ldexp(static_cast<double>(raw), -p.frac_bits); }
inline std::string shown(const Drive::Param& p, std::int32_t raw) {
  return p.unit.empty() ? fmt::format("{}", user(p, raw)) : fmt::format("{:.7g} {}", user(p, raw), p.unit);
}
}  // namespace servoctl
