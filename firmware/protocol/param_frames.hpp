// Parameter access over CAN: requests 0x600 + node (host -> drive), responses 0x580 + node
// (drive -> host), classic 8-byte frames so plain `cansend` can drive it. Byte 0 is the command,
// byte 1 a sequence number the response echoes (the host matches answers to questions with it),
// the rest little-endian arguments. Every request is answered, with a ParamStatus code.
//
//   request                                   response (byte 0 = command | 0x80, byte 1 = seq, byte 2 = status)
//   01 GET_INFO  seq                          81 seq st count(u8) generation(u32)
//   03 STATE     seq which                    83 seq st arg data              which 0: arg = StateFlags, data = generation
//                                                                             (32: the lock's key is the published development key)
//                                                                             which 1: arg = LoadStatus at boot (FF: no storage), data = its generation
//   02 DESCRIBE  seq index field              82 seq st index data(4)        field: see DescribeField
//   10 READ      seq id which(0 act, 1 stg)   90 seq st id value(i32)
//   11 WRITE     seq id value(i32) 00         91 seq st id value(i32)        stages; the active set is untouched
//   12 COMMIT    seq                          92 seq st bad_id generation(u32)  the staged set, at a sample boundary
//   13 ROLLBACK  seq                          93 seq st 00 generation(u32)   back to the set before the last commit
//   14 DISCARD   seq                          94 seq st 00 generation(u32)   staged := active
//   15 SAVE      seq                          95 seq st slot generation(u32)  the active set into non-volatile storage
//                                             failed: st 04 wrong_state, arg = SaveStatus (FF: no storage), data = FlashStatus
//   16 LOAD      seq                          96 seq st load generation(u32)  staged := the stored set; COMMIT applies it
//                                             load = LoadStatus (0/1 slot A/B); nothing loadable: st 04, staged untouched
//   17 DEFAULTS  seq                          97 seq st 00 generation(u32)   staged := the table defaults; COMMIT applies it
//   20 MODE      seq what value               a0 seq st what value ...       what: 1 adaptation (0 freeze, 1 run, 2 reset)
//   anything else                             80 seq 06 (malformed)          so a host newer than the drive is told
//
// e.g. stage nn_lambda (id 20) = 600.0 (Q16: 0x02580000) and commit it on node 1:
//   cansend vcan0 601#1101140000580200 ; cansend vcan0 601#1202
//
// Byte 0 = 0x50..0x53 on the same ids is the write lock's (security/unlock_frames.hpp,
// docs/security.md): 601#5001 challenge request (-> 0x281 CHALLENGE), 681#<tag> the response,
// 601#51 lock, 601#52 status (-> 0x581 [cmd status detail failures unlock_left(u16) backoff(u16)]).
// WRITE, COMMIT, ROLLBACK and MODE need the drive unlocked (else status 05 locked).
#pragma once

#include <cstdint>

#include "params/param_table.hpp"
#include "protocol/bytes.hpp"
#include "protocol/frames.hpp"  // DecodeError, frame_id

namespace hddservo::protocol {

inline constexpr std::uint32_t kParamRequestBase = 0x600;
inline constexpr std::uint32_t kParamResponseBase = 0x580;
inline constexpr std::uint8_t kParamFrameLength = 8;

enum class ParamCommand : std::uint8_t {
  get_info = 0x01,
  describe = 0x02,
  state = 0x03,
  read = 0x10,
  write = 0x11,
  commit = 0x12,
  rollback = 0x13,
  discard = 0x14,
  save = 0x15,
  load = 0x16,
  defaults = 0x17,
  mode = 0x20,
};
inline constexpr std::uint8_t kResponseFlag = 0x80;
// The answer to a command the drive does not know: command byte 0x80, status malformed.
inline constexpr std::uint8_t kUnknownCommandResponse = kResponseFlag;

// DESCRIBE fields: 0 header (id, frac_bits, flags, name length), 1 min, 2 max, 3 default,
// 16 + k: 4 characters of the name from 4k, 32 + k: 4 characters of the unit from 4k.
enum DescribeField : std::uint8_t {
  kDescribeHeader = 0,
  kDescribeMin = 1,
  kDescribeMax = 2,
  kDescribeDefault = 3,
  kDescribeNameChunk = 16,
  kDescribeUnitChunk = 32,
};
inline constexpr std::uint8_t kMaxNameChunks = 8;  // names and units up to 32 characters

// STATE which = 0: flags in arg.
enum StateFlags : std::uint8_t {
  kStateStagedChanges = 1,    // writes, LOAD or DEFAULTS staged and not yet committed
  kStateCommitPending = 2,    // a commit waits for the next sample boundary
  kStateWriteLock = 4,        // a write lock is fitted
  kStateUnlocked = 8,         // ... and the drive is unlocked now
  kStateStorage = 16,         // non-volatile storage is fitted (SAVE / LOAD work)
  kStateDevelopmentKey = 32,  // the write lock's key is the published development key: a bench
                              // drive anyone can unlock (docs/security.md)
};
// STATE which = 2 (kStateTable): arg the parameter count, data params::kDescribeHash (a host
// caches the DESCRIBE answers under it; a firmware with another table answers another hash).
enum StateWhich : std::uint8_t { kStateGeneral = 0, kStateBoot = 1, kStateTable = 2 };
inline constexpr std::uint8_t kNoStorage = 0xFF;  // SAVE / LOAD / STATE boot: no storage fitted

enum ModeWhat : std::uint8_t { kModeAdaptation = 1 };
enum AdaptationMode : std::uint8_t { kAdaptationFreeze = 0, kAdaptationRun = 1, kAdaptationReset = 2 };

struct ParamRequest {
  ParamCommand command = ParamCommand::get_info;
  std::uint8_t seq = 0;
  std::uint8_t arg0 = 0;   // id, index or `what`
  std::uint8_t arg1 = 0;   // which, field or `value` (READ / DESCRIBE / MODE)
  std::int32_t value = 0;  // WRITE
  constexpr bool operator==(const ParamRequest&) const = default;
};

struct ParamResponse {
  std::uint8_t command = 0;  // request command | 0x80
  std::uint8_t seq = 0;
  params::ParamStatus status = params::ParamStatus::ok;
  std::uint8_t arg = 0;    // id, index, count, bad id or `what`
  std::uint32_t data = 0;  // value, generation or describe data
  constexpr bool operator==(const ParamResponse&) const = default;
};

constexpr bool known_command(std::uint8_t c) {
  switch (static_cast<ParamCommand>(c)) {
    case ParamCommand::get_info:
    case ParamCommand::describe:
    case ParamCommand::state:
    case ParamCommand::read:
    case ParamCommand::write:
    case ParamCommand::commit:
    case ParamCommand::rollback:
    case ParamCommand::discard:
    case ParamCommand::save:
    case ParamCommand::load:
    case ParamCommand::defaults:
    case ParamCommand::mode:
      return true;
  }
  return false;
}

// Length each request needs: shorter is malformed; bytes past it must be zero.
constexpr std::uint8_t request_length(ParamCommand c) {
  switch (c) {
    case ParamCommand::get_info:
      return 2;
    case ParamCommand::describe:
      return 4;
    case ParamCommand::state:
      return 3;
    case ParamCommand::read:
      return 4;
    case ParamCommand::write:
      return 7;
    case ParamCommand::commit:
      return 2;
    case ParamCommand::rollback:
      return 2;
    case ParamCommand::discard:
      return 2;
    case ParamCommand::save:
      return 2;
    case ParamCommand::load:
      return 2;
    case ParamCommand::defaults:
      return 2;
    case ParamCommand::mode:
      return 4;
  }
  return 8;
}

// Decodes a request. Anything but a known command of sufficient length with zero padding is
// malformed; `seq` is recovered whenever the frame has two bytes, so the error can be answered.
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, ParamRequest& r) {
  if (length < 2 || length > 8) return DecodeError::wrong_length;
  r.seq = in[1];
  if (!known_command(in[0])) return DecodeError::bad_value;
  const auto command = static_cast<ParamCommand>(in[0]);
  const std::uint8_t need = request_length(command);
  if (length < need) return DecodeError::wrong_length;
  for (std::uint8_t i = need; i < length; ++i)
    if (in[i] != 0) return DecodeError::bad_value;
  r.command = command;
  r.arg0 = need > 2 ? in[2] : 0;
  r.arg1 =
      (command == ParamCommand::describe || command == ParamCommand::read || command == ParamCommand::mode) ? in[3] : 0;
  r.value = command == ParamCommand::write ? get_i32(in + 3) : 0;
  return DecodeError::none;
}

constexpr std::uint8_t encode(const ParamRequest& r, std::uint8_t* out) {
  for (int i = 0; i < 8; ++i) out[i] = 0;
  out[0] = static_cast<std::uint8_t>(r.command);
  out[1] = r.seq;
  out[2] = r.arg0;
  if (r.command == ParamCommand::write) {
    put_i32(out + 3, r.value);
  } else {
    out[3] = r.arg1;
  }
  // Always the DBC's 8 bytes (zero padded): a strict DBC decoder refuses shorter frames. The
  // drive accepts any length from request_length() on (cansend's short forms).
  return kParamFrameLength;
}

constexpr void encode(const ParamResponse& r, std::uint8_t* out) {
  out[0] = r.command;
  out[1] = r.seq;
  out[2] = static_cast<std::uint8_t>(r.status);
  out[3] = r.arg;
  put_u32(out + 4, r.data);
}

constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, ParamResponse& r) {
  if (length != kParamFrameLength) return DecodeError::wrong_length;
  if ((in[0] & kResponseFlag) == 0 || in[2] > static_cast<std::uint8_t>(params::ParamStatus::inconsistent))
    return DecodeError::bad_value;
  if (in[0] == kUnknownCommandResponse) {
    if (in[2] != static_cast<std::uint8_t>(params::ParamStatus::malformed)) return DecodeError::bad_value;
  } else if (!known_command(static_cast<std::uint8_t>(in[0] & ~kResponseFlag))) {
    return DecodeError::bad_value;
  }
  r = ParamResponse{in[0], in[1], static_cast<params::ParamStatus>(in[2]), in[3], get_u32(in + 4)};
  return DecodeError::none;
}

}  // namespace hddservo::protocol
