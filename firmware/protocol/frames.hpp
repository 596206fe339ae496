// The CAN protocol of a drive: identifiers, payload layouts and their codecs, as pure functions on
// bytes. One drive is one node (id 1..15); several drives share a bus. hddservo.dbc beside this
// file describes the same frames for CAN tools (node 1); tests/unit/test_protocol.cpp keeps the
// two in step.
//
//   id            dir          len  frame        rate                    content
//   0x080 + node  fw -> host     8  FAULT        on change               fault flags, missed samples, last index
//   0x100 + node  plant -> fw    8  SAMPLE       every sample (10 kHz)   sample index, LDV ADC counts, flags
//   0x180 + node  fw -> plant    8  COMMAND      every sample (10 kHz)   sample index, VCM DAC code, status
//   0x700 + node  fw -> host     8  HEARTBEAT    10 Hz                   state, mode, commit generation
//
// SAMPLE k starts period k: it is the HIL's sample interrupt. COMMAND k carries the code computed
// from SAMPLE k; the plant holds it over the next period. Both carry the 32-bit index, so loss,
// duplication and reordering are detected on either side.
#pragma once

#include <cstdint>
#include <optional>

#include "protocol/bytes.hpp"

namespace hddservo::protocol {

inline constexpr std::uint8_t kMaxNodeId = 15;
inline constexpr std::uint32_t kFaultBase = 0x080;
inline constexpr std::uint32_t kSampleBase = 0x100;
inline constexpr std::uint32_t kCommandBase = 0x180;
inline constexpr std::uint32_t kHeartbeatBase = 0x700;
inline constexpr std::uint32_t kNodeMask = 0x07F;  // low bits carry the node id
inline constexpr std::uint32_t kFunctionMask = 0x780;

constexpr std::uint32_t frame_id(std::uint32_t base, std::uint8_t node) { return base + node; }
constexpr bool valid_node(std::uint8_t node) { return node >= 1 && node <= kMaxNodeId; }

enum class [[nodiscard]] DecodeError : std::uint8_t{none = 0, wrong_length = 1, bad_value = 2};

// --- SAMPLE -----------------------------------------------------------------------------------
enum SampleFlags : std::uint8_t {
  kSampleOverRange = 1,  // the LDV/ADC sat at a rail
  kSampleLast = 2,       // the plant's last sample of a run: the firmware answers, then stops
};
struct SampleFrame {
  std::uint32_t index = 0;
  std::int16_t adc_counts = 0;
  std::uint8_t flags = 0;
  constexpr bool operator==(const SampleFrame&) const = default;
};
inline constexpr std::uint8_t kSampleLength = 8;

constexpr void encode(const SampleFrame& f, std::uint8_t* out) {
  put_u32(out, f.index);
  put_i16(out + 4, f.adc_counts);
  out[6] = f.flags;
  out[7] = 0;
}
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, SampleFrame& f) {
  if (length != kSampleLength) return DecodeError::wrong_length;
  if ((in[6] & ~(kSampleOverRange | kSampleLast)) != 0 || in[7] != 0) return DecodeError::bad_value;
  f = SampleFrame{get_u32(in), get_i16(in + 4), in[6]};
  return DecodeError::none;
}

// --- COMMAND ----------------------------------------------------------------------------------
enum CommandStatus : std::uint8_t {
  kStatusModeMask =
      0x03,  // 0 off, 1 PID, 2 adaptive NN, 3 a benchmark baseline (pid_ff or pid_dob: HEARTBEAT says which)
  kStatusAdcOverRange = 0x04,  // latched fault
  kStatusSampleMissed = 0x08,  // a gap in the sample indices since the last command
  kStatusSafeZero = 0x10,      // samples stopped: the DAC was driven to zero
};
// The controller (app::ControllerMode: 0 off, 1 PID, 2 NN, 3 pid_ff, 4 pid_dob) in the two mode
// bits of the COMMAND status and the FAULT flags: the baselines share 3.
constexpr std::uint8_t status_mode(std::uint8_t controller_mode) {
  return controller_mode > 3 ? std::uint8_t{3} : controller_mode;
}

struct CommandFrame {
  std::uint32_t index = 0;  // the SAMPLE this command answers
  std::int16_t dac_code = 0;
  std::uint8_t status = 0;
  std::uint8_t generation = 0;  // low byte of the parameter commit generation
  constexpr bool operator==(const CommandFrame&) const = default;
};
inline constexpr std::uint8_t kCommandLength = 8;

constexpr void encode(const CommandFrame& f, std::uint8_t* out) {
  put_u32(out, f.index);
  put_i16(out + 4, f.dac_code);
  out[6] = f.status;
  out[7] = f.generation;
}
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, CommandFrame& f) {
  if (length != kCommandLength) return DecodeError::wrong_length;
  if ((in[6] & 0xE0) != 0) return DecodeError::bad_value;
  f = CommandFrame{get_u32(in), get_i16(in + 4), in[6], in[7]};
  return DecodeError::none;
}

// --- FAULT ------------------------------------------------------------------------------------
enum FaultCode : std::uint8_t {
  kFaultCleared = 0,
  kFaultSamplesStopped = 1,  // no SAMPLE for the hold limit: DAC at zero
  kFaultSampleSequence = 2,  // stale, duplicate or out-of-order indices seen (counted)
  kFaultAdcOverRangeCode = 3,
};
struct FaultFrame {
  std::uint8_t code = 0;
  std::uint8_t flags = 0;            // the COMMAND status bits at the time
  std::uint16_t missed_samples = 0;  // saturating count
  std::uint32_t last_index = 0;
  constexpr bool operator==(const FaultFrame&) const = default;
};
inline constexpr std::uint8_t kFaultLength = 8;

constexpr void encode(const FaultFrame& f, std::uint8_t* out) {
  out[0] = f.code;
  out[1] = f.flags;
  put_u16(out + 2, f.missed_samples);
  put_u32(out + 4, f.last_index);
}
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, FaultFrame& f) {
  if (length != kFaultLength) return DecodeError::wrong_length;
  if (in[0] > kFaultAdcOverRangeCode) return DecodeError::bad_value;
  f = FaultFrame{in[0], in[1], get_u16(in + 2), get_u32(in + 4)};
  return DecodeError::none;
}

// --- HEARTBEAT --------------------------------------------------------------------------------
enum class DriveState : std::uint8_t { booting = 0, waiting_for_samples = 1, running = 2, safe_zero = 3, stopped = 4 };
struct HeartbeatFrame {
  DriveState state = DriveState::booting;
  std::uint8_t mode = 0;  // app::ControllerMode: 0 off, 1 PID, 2 adaptive NN, 3 pid_ff, 4 pid_dob
  std::uint16_t faults = 0;
  std::uint32_t generation = 0;
  constexpr bool operator==(const HeartbeatFrame&) const = default;
};
inline constexpr std::uint8_t kHeartbeatLength = 8;

constexpr void encode(const HeartbeatFrame& f, std::uint8_t* out) {
  out[0] = static_cast<std::uint8_t>(f.state);
  out[1] = f.mode;
  put_u16(out + 2, f.faults);
  put_u32(out + 4, f.generation);
}
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, HeartbeatFrame& f) {
  if (length != kHeartbeatLength) return DecodeError::wrong_length;
  if (in[0] > static_cast<std::uint8_t>(DriveState::stopped) || in[1] > 4) return DecodeError::bad_value;
  f = HeartbeatFrame{static_cast<DriveState>(in[0]), in[1], get_u16(in + 2), get_u32(in + 4)};
  return DecodeError::none;
}

}  // namespace hddservo::protocol
