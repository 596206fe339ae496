// The unlock protocol on the bus: turns the security frames of a drive (security/unlock_frames.hpp)
// into UnlockSession calls and their answers. Shared by the Linux firmware (host/hil FirmwareNode)
// and any MCU board's CAN service: pure functions on bytes, no heap, no floating point.
//
//   in:  0x600 + node  [50 purpose]  CHALLENGE_REQUEST  -> 0x280 + node CHALLENGE, or a refusal ACK
//        0x600 + node  [51]          LOCK               -> 0x580 + node ACK [51 ...]
//        0x600 + node  [52]          STATUS             -> 0x580 + node ACK [52 ...]
//        0x680 + node  [tag(8)]      UNLOCK_RESPONSE    -> 0x580 + node ACK [53 ...]
//
// The parameter service shares 0x600/0x580: a request whose byte 0 is 0x50..0x53 is a security
// request (is_security_request), anything else a parameter request. A malformed security frame
// (wrong length, 0x53 sent by a host) gets an ACK with status malformed and detail 0; it does not
// touch the session (an outstanding challenge stays outstanding).
//
// Without a session (a bench drive started with --no-write-lock) writes are open: every request
// is answered with an ACK, status ok, unlock time left 0xFFFF ("no write lock fitted").
#pragma once

#include <cstdint>
#include <string_view>

#include "protocol/frames.hpp"
#include "security/unlock.hpp"
#include "security/unlock_frames.hpp"

namespace hddservo::security {

constexpr bool is_security_request(const std::uint8_t* in, std::uint8_t length) {
  return length >= 1 && valid_security_command(in[0]);
}

constexpr std::string_view to_string(UnlockResult r) {
  switch (r) {
    case UnlockResult::ok:
      return "ok";
    case UnlockResult::not_ready:
      return "not ready (the challenge counter could not be persisted at boot)";
    case UnlockResult::backing_off:
      return "backing off after repeated wrong responses";
    case UnlockResult::bad_purpose:
      return "unknown purpose";
    case UnlockResult::no_challenge:
      return "no challenge outstanding (already answered, replaced or locked: a replay?)";
    case UnlockResult::challenge_expired:
      return "challenge expired (answer within its lifetime)";
    case UnlockResult::wrong_response:
      return "wrong response (wrong key or device id?)";
    case UnlockResult::exhausted:
      return "challenge counter exhausted";
  }
  return "unknown unlock result";
}

// unlock_left_100ms of an ACK from a drive without a write lock.
inline constexpr std::uint16_t kNoWriteLock = 0xFFFF;

struct [[nodiscard]] SecurityOut {
  std::uint32_t base = kSecurityAckBase;  // kSecurityAckBase or kChallengeBase; + node = the id
  std::uint8_t length = kSecurityAckLength;
  std::uint8_t data[8]{};
};

inline SecurityOut ack_frame(const SecurityAck& a) {
  SecurityOut o;
  encode(a, o.data);
  return o;
}

inline SecurityAck open_ack(SecurityCommand c) {
  return SecurityAck{c, params::ParamStatus::ok, UnlockResult::ok, 0, kNoWriteLock, 0};
}

// A request on 0x600 + node whose byte 0 is a security command, decoded; false (and the ACK to
// send in `malformed`) if it does not decode.
[[nodiscard]] inline bool decode_security_request(const std::uint8_t* in, std::uint8_t length, SecurityRequest& q,
                                                  SecurityOut& malformed) {
  if (decode(in, length, q) == protocol::DecodeError::none) return true;
  const auto echo =
      length >= 1 && valid_security_command(in[0]) ? static_cast<SecurityCommand>(in[0]) : SecurityCommand::status;
  malformed = ack_frame(SecurityAck{echo, params::ParamStatus::malformed, UnlockResult::ok, 0, 0, 0});
  return false;
}

// The answers of a drive with no write lock fitted (no session linked in at all: an MCU image
// without a nonce store); the same bytes as the functions below with a null session. Not inlined:
// its frame would add to ServoApp::service()'s on every path (the M0+ image's stack budget).
[[gnu::noinline]] inline SecurityOut handle_security_request_open(const std::uint8_t* in, std::uint8_t length) {
  SecurityRequest q;
  SecurityOut o;
  if (!decode_security_request(in, length, q, o)) return o;
  return ack_frame(open_ack(q.command));
}
inline SecurityOut handle_unlock_response_open(const std::uint8_t* in, std::uint8_t length) {
  Tag tag{};
  if (decode_response(in, length, tag) != protocol::DecodeError::none)
    return ack_frame(
        SecurityAck{SecurityCommand::unlock_result, params::ParamStatus::malformed, UnlockResult::ok, 0, 0, 0});
  return ack_frame(open_ack(SecurityCommand::unlock_result));
}

// A request on 0x600 + node whose byte 0 is a security command.
inline SecurityOut handle_security_request(UnlockSession* s, const std::uint8_t* in, std::uint8_t length,
                                           std::uint64_t now_ms) {
  SecurityRequest q;
  SecurityOut malformed;
  if (!decode_security_request(in, length, q, malformed)) return malformed;
  if (s == nullptr) return ack_frame(open_ack(q.command));
  switch (q.command) {
    case SecurityCommand::challenge_request: {
      const ChallengeReply c = s->request_challenge(now_ms, q.purpose);
      if (c.result != UnlockResult::ok) return ack_frame(make_ack(q.command, c.result, *s, now_ms));
      SecurityOut o;
      o.base = kChallengeBase;
      o.length = kChallengeLength;
      encode(c.challenge, o.data);
      return o;
    }
    case SecurityCommand::lock:
      s->lock();
      return ack_frame(make_ack(q.command, UnlockResult::ok, *s, now_ms));
    case SecurityCommand::status:
    case SecurityCommand::unlock_result:  // not decodable as a request; kept for the switch
      return ack_frame(make_ack(q.command, UnlockResult::ok, *s, now_ms));
  }
  return ack_frame(make_ack(q.command, UnlockResult::ok, *s, now_ms));
}

// An UNLOCK_RESPONSE on 0x680 + node.
inline SecurityOut handle_unlock_response(UnlockSession* s, const std::uint8_t* in, std::uint8_t length,
                                          std::uint64_t now_ms) {
  if (s == nullptr) return handle_unlock_response_open(in, length);
  Tag tag{};
  if (decode_response(in, length, tag) != protocol::DecodeError::none)
    return ack_frame(
        SecurityAck{SecurityCommand::unlock_result, params::ParamStatus::malformed, UnlockResult::ok, 0, 0, 0});
  const UnlockResult r = s->submit_response(now_ms, tag);
  return ack_frame(make_ack(SecurityCommand::unlock_result, r, *s, now_ms));
}

}  // namespace hddservo::security
