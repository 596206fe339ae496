// CAN frames of the unlock protocol, in the style of protocol/frames.hpp: pure codecs on bytes.
// A proposal for the parameter protocol to fold in (the request/reply pair shares the
// parameter service's 0x600/0x580 identifiers and its leading command byte; the command values
// below are reserved for security). docs/security.md has the sequence and the rationale.
//
//   id            dir          len  frame             content
//   0x600 + node  host -> fw     8  SECURITY_REQUEST  [0] command (0x50 challenge, 0x51 lock, 0x52 status), [1] purpose,
//                                                     zero padded (the DBC's length; 1-2 bytes are accepted too: cansend 601#51)
//   0x580 + node  fw -> host     8  SECURITY_ACK      command echo (0x53 for a response), status, detail, counters
//   0x280 + node  fw -> host     8  CHALLENGE         the 64-bit challenge
//   0x680 + node  host -> fw     8  UNLOCK_RESPONSE   the 64-bit SipHash-2-4 tag
//
// CHALLENGE and UNLOCK_RESPONSE have identifiers of their own because their 8-byte payloads fill a
// classic frame: no room for a command byte. With one challenge outstanding per drive, the
// identifier (node) says which challenge a response answers.
#pragma once

#include <cstdint>

#include "protocol/bytes.hpp"
#include "protocol/frames.hpp"
#include "security/unlock.hpp"

namespace hddservo::security {

inline constexpr std::uint32_t kSecurityRequestBase = 0x600;
inline constexpr std::uint32_t kSecurityAckBase = 0x580;
inline constexpr std::uint32_t kChallengeBase = 0x280;
inline constexpr std::uint32_t kUnlockResponseBase = 0x680;

enum class SecurityCommand : std::uint8_t {
  challenge_request = 0x50,  // request: [0x50, purpose]       -> CHALLENGE, or an ACK with the refusal
  lock = 0x51,               // request: [0x51]                -> ACK (ok)
  status = 0x52,             // request: [0x52]                -> ACK (ok) with the counters
  unlock_result = 0x53,      // ACK only: the verdict on an UNLOCK_RESPONSE
};
constexpr bool valid_security_command(std::uint8_t c) { return c >= 0x50 && c <= 0x53; }

using protocol::DecodeError;

// --- SECURITY_REQUEST ---------------------------------------------------------------------
struct SecurityRequest {
  SecurityCommand command = SecurityCommand::status;
  std::uint8_t purpose = 0;  // challenge_request only
  constexpr bool operator==(const SecurityRequest&) const = default;
};

inline constexpr std::uint8_t kSecurityRequestLength = 8;

constexpr std::uint8_t encode(const SecurityRequest& r, std::uint8_t* out) {
  for (std::uint8_t i = 0; i < kSecurityRequestLength; ++i) out[i] = 0;
  out[0] = static_cast<std::uint8_t>(r.command);
  if (r.command == SecurityCommand::challenge_request) out[1] = r.purpose;
  return kSecurityRequestLength;
}
// The command's bytes (2 for a challenge request, else 1), then only zero padding up to 8.
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, SecurityRequest& r) {
  if (length < 1) return DecodeError::wrong_length;
  std::uint8_t need = 1;
  switch (in[0]) {
    case static_cast<std::uint8_t>(SecurityCommand::challenge_request):
      need = 2;
      break;
    case static_cast<std::uint8_t>(SecurityCommand::lock):
    case static_cast<std::uint8_t>(SecurityCommand::status):
      need = 1;
      break;
    default:
      return DecodeError::bad_value;
  }
  if (length < need || length > kSecurityRequestLength) return DecodeError::wrong_length;
  for (std::uint8_t i = need; i < length; ++i)
    if (in[i] != 0) return DecodeError::bad_value;
  r = SecurityRequest{static_cast<SecurityCommand>(in[0]), need == 2 ? in[1] : std::uint8_t{0}};
  return DecodeError::none;
}

// --- SECURITY_ACK -------------------------------------------------------------------------
//   [0] command echoed (0x53 answers an UNLOCK_RESPONSE)
//   [1] ParamStatus (ok, locked, wrong_state, malformed)
//   [2] UnlockResult (the detail)
//   [3] consecutive failures (saturating)
//   [4..5] u16 unlock time left, units of 100 ms, saturating (0: locked)
//   [6..7] u16 back-off left, units of 100 ms, saturating (0: challenges accepted)
struct SecurityAck {
  SecurityCommand command = SecurityCommand::status;
  params::ParamStatus status = params::ParamStatus::ok;
  UnlockResult detail = UnlockResult::ok;
  std::uint8_t failures = 0;
  std::uint16_t unlock_left_100ms = 0;
  std::uint16_t backoff_left_100ms = 0;
  constexpr bool operator==(const SecurityAck&) const = default;
};
inline constexpr std::uint8_t kSecurityAckLength = 8;

constexpr std::uint16_t to_100ms(std::uint64_t ms) {
  const std::uint64_t units = (ms + 99) / 100;  // round up: "0" only when really nothing is left
  return units > 0xFFFF ? std::uint16_t{0xFFFF} : static_cast<std::uint16_t>(units);
}

// The ACK describing a session's state at now_ms.
inline SecurityAck make_ack(SecurityCommand command, UnlockResult detail, const UnlockSession& s,
                            std::uint64_t now_ms) {
  return SecurityAck{command,
                     to_param_status(detail),
                     detail,
                     s.consecutive_failures(),
                     to_100ms(s.unlock_remaining_ms(now_ms)),
                     to_100ms(s.retry_after_ms(now_ms))};
}

constexpr void encode(const SecurityAck& a, std::uint8_t* out) {
  out[0] = static_cast<std::uint8_t>(a.command);
  out[1] = static_cast<std::uint8_t>(a.status);
  out[2] = static_cast<std::uint8_t>(a.detail);
  out[3] = a.failures;
  protocol::put_u16(out + 4, a.unlock_left_100ms);
  protocol::put_u16(out + 6, a.backoff_left_100ms);
}
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, SecurityAck& a) {
  if (length != kSecurityAckLength) return DecodeError::wrong_length;
  if (!valid_security_command(in[0]) || in[1] > static_cast<std::uint8_t>(params::ParamStatus::inconsistent) ||
      in[2] > static_cast<std::uint8_t>(UnlockResult::exhausted))
    return DecodeError::bad_value;
  a = SecurityAck{static_cast<SecurityCommand>(in[0]), static_cast<params::ParamStatus>(in[1]),
                  static_cast<UnlockResult>(in[2]),    in[3],
                  protocol::get_u16(in + 4),           protocol::get_u16(in + 6)};
  return DecodeError::none;
}

// --- CHALLENGE and UNLOCK_RESPONSE: 8 opaque bytes each ---------------------------------------
inline constexpr std::uint8_t kChallengeLength = 8;
inline constexpr std::uint8_t kUnlockResponseLength = 8;

constexpr void encode(const Challenge& c, std::uint8_t* out) {
  for (std::size_t i = 0; i < kChallengeBytes; ++i) out[i] = c[i];
}
constexpr DecodeError decode_challenge(const std::uint8_t* in, std::uint8_t length, Challenge& c) {
  if (length != kChallengeLength) return DecodeError::wrong_length;
  for (std::size_t i = 0; i < kChallengeBytes; ++i) c[i] = in[i];
  return DecodeError::none;
}
constexpr void encode_response(const Tag& t, std::uint8_t* out) {
  for (std::size_t i = 0; i < kTagBytes; ++i) out[i] = t[i];
}
constexpr DecodeError decode_response(const std::uint8_t* in, std::uint8_t length, Tag& t) {
  if (length != kUnlockResponseLength) return DecodeError::wrong_length;
  for (std::size_t i = 0; i < kTagBytes; ++i) t[i] = in[i];
  return DecodeError::none;
}

}  // namespace hddservo::security
