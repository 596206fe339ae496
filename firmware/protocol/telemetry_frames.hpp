// Telemetry and capture over CAN (docs/telemetry.md): the signals, the frames and the commands.
//
//   id            dir          len  frame        rate                         content
//   0x380 + node  fw -> host     8  TELEMETRY    per decimated sample, 1+S    seq u16, signal u8, index low byte, value i32
//   0x480 + node  fw -> host     8  CAPTURE      on upload request            sample u16, signal u8, 00, value i32
//
// Both carry one 32-bit value of one signal; byte 2 names the signal (a DBC multiplexer), so every
// frame is self-describing. TELEMETRY: per decimated sample k a group of 1 + S frames, the sample
// index k first (signal 0), then the S chosen signals in signal-id order; `seq` counts every frame
// the firmware produced (wraps at 2^16), so the host sees each lost frame - on the bus, in a full
// transmit queue or in an overrun of the firmware's sample ring - as a gap. CAPTURE: the frames of
// an upload, sample-major; the host checks every (sample, signal) pair it asked for.
//
// Values are raw, in the firmware's Q formats (signals.hpp); Q64 estimates are sent as their high
// word (Q(n - 32)). The host converts with kSignalInfo (value = raw * 2^-frac_bits).
//
// Commands on the parameter request id (0x600 + node, protocol/param_frames.hpp), range 0x30-0x3F;
// the answer comes on the parameter response id, byte 0 = command | 0x80, byte 1 = seq, byte 2 =
// ParamStatus, byte 3 = arg, bytes 4-7 = data (u32), as every parameter response:
//
//   30 STREAM_START   seq mask(u16) decimation(u16)       b0 seq st frames_per_group generation(u32)
//                                                         over the bus budget (below): st 02, arg = frames_per_group,
//                                                         data = the smallest decimation within it
//   31 STREAM_STOP    seq                                 b1 seq st 00 frames produced(u32) (seq count)
//   38 CAPTURE_ARM    seq mask(u16) samples(u16) trigger(u8) signal(u8)
//                                                         b8 seq st signals capacity(u32 samples for this mask)
//   39 CAPTURE_LEVEL  seq level(i32)                      b9 seq st 00 level (raw, in the trigger signal's Q format)
//   3a CAPTURE_STATUS seq                                 ba seq st state samples recorded(u32)
//   3b CAPTURE_INDEX  seq                                 bb seq st state index of the first captured sample(u32)
//   3c CAPTURE_UPLOAD seq first(u16) count(u16)           bc seq st signals frames that follow(u32)
//   3d CAPTURE_ABORT  seq                                 bd seq st state 0
//
// A level is sent before ARM (it is kept); ARM with a refused mask, size or trigger changes nothing.
// No command here needs the write lock: telemetry only reads.
#pragma once

#include <cstdint>
#include <string_view>

#include "params/param_table.hpp"
#include "protocol/bytes.hpp"
#include "protocol/frames.hpp"

namespace hddservo::protocol {

inline constexpr std::uint32_t kTelemetryBase = 0x380;
inline constexpr std::uint32_t kCaptureDataBase = 0x480;
inline constexpr std::uint8_t kTelemetryFrameLength = 8;

// --- signals -----------------------------------------------------------------------------------
enum class Signal : std::uint8_t {
  k = 0,            // sample index (u32), always first in a telemetry group
  e = 1,            // Q24 um
  x = 2,            // Q24 um
  x_d = 3,          // Q24 um
  u = 4,            // Q27 V (after saturation)
  sigma_hat = 5,    // high word of Q64<70>: Q38 V s/um
  m_hat = 6,        // high word of Q64<83>: Q51 V s^2/um
  phi_hat = 7,      // high word of Q64<59>: Q27 V
  w_hat_max = 8,    // max_i |W_hat_i|, high words: Q27 V (formed in the background: telemetry only)
  faults = 9,       // app::FaultFlags (u8)
  generation = 10,  // commit generation (u32)
  d = 11,           // Q27 V: the injected test signal (docs/frf.md), included in u
};
inline constexpr std::uint8_t kSignalCount = 12;
// Signals a stream may select (bit i = signal i; bit 0, k, is implicit in telemetry and in
// capture): d is capture-only (a measurement needs every sample of it; the stream's bus budget and
// its figures stay those of the ten loop signals).
inline constexpr std::uint16_t kSelectableMask = static_cast<std::uint16_t>(((1u << 11) - 1u) & ~1u);
// Signals the 10 kHz capture can record (w_hat_max is a 49-node reduction: not in the step), d
// included.
inline constexpr std::uint16_t kCapturableMask =
    static_cast<std::uint16_t>((kSelectableMask & ~(1u << 8)) | (1u << static_cast<unsigned>(Signal::d)));

struct SignalInfo {
  std::string_view name;
  std::string_view unit;  // of value = raw * 2^-frac_bits
  std::int8_t frac_bits;
  bool is_signed;
};
inline constexpr SignalInfo kSignalInfo[kSignalCount] = {
    {"k", "", 0, false},
    {"e", "um", 24, true},
    {"x", "um", 24, true},
    {"x_d", "um", 24, true},
    {"u", "V", 27, true},
    {"sigma_hat", "V_s_per_um", 38, true},
    {"m_hat", "V_s2_per_um", 51, true},
    {"phi_hat", "V", 27, true},
    {"w_hat_max", "V", 27, true},
    {"faults", "", 0, false},
    {"generation", "", 0, false},
    {"d", "V", 27, true},
};

constexpr int popcount16(std::uint16_t m) {
  int n = 0;
  for (; m; m = static_cast<std::uint16_t>(m & (m - 1))) ++n;
  return n;
}

// --- the bus budget of a stream ------------------------------------------------------------------
// TELEMETRY's id (0x380 + node) outranks the parameter, lock and heartbeat frames, so a stream
// that fills the bus starves them. STREAM_START is refused (out_of_range) when the stream's frame
// rate exceeds the budget: half of the nominal bit rate, in frames of the worst-case length of a
// classic 8-byte frame on an 11-bit id (135 bits, bit stuffing included: host/bus-load,
// classic_frame_bits(8, false)). A group of F frames every D samples at 10 kHz is F * 10000 / D
// frames/s; at 1 Mbit/s (both boards, stm32 chip.hpp) the budget is 3703 frames/s: all ten
// signals (F = 11) need D >= 30, the default e,u (F = 3) D >= 9 (docs/telemetry.md).
inline constexpr std::uint32_t kStreamSampleRate_Hz = 10'000;
inline constexpr std::uint32_t kTelemetryFrameBits = 135;
inline constexpr std::uint32_t kCanNominalBitRate_bps = 1'000'000;
inline constexpr std::uint32_t kStreamBusSharePercent = 50;
constexpr std::uint32_t stream_budget_frames_per_s(std::uint32_t bit_rate_bps = kCanNominalBitRate_bps,
                                                   std::uint32_t share_percent = kStreamBusSharePercent) {
  return static_cast<std::uint32_t>(std::uint64_t{bit_rate_bps} * share_percent / 100u / kTelemetryFrameBits);
}
// The smallest decimation whose stream of `frames_per_group` frames fits `budget_frames_per_s`
// (> 65535: none does).
constexpr std::uint32_t min_stream_decimation(std::uint32_t frames_per_group, std::uint32_t budget_frames_per_s) {
  if (budget_frames_per_s == 0) return 0xFFFFFFFFu;
  if (frames_per_group > 1u + kSignalCount) return 0xFFFFFFFFu;  // no such group
  const std::uint32_t rate =
      frames_per_group * kStreamSampleRate_Hz;  // <= 120000: 32-bit (no 64-bit divide on the M0+)
  return rate / budget_frames_per_s + (rate % budget_frames_per_s != 0 ? 1u : 0u);
}
static_assert(stream_budget_frames_per_s() == 3703);
static_assert(min_stream_decimation(11, stream_budget_frames_per_s()) == 30);
static_assert(min_stream_decimation(3, stream_budget_frames_per_s()) == 9);

// --- TELEMETRY and CAPTURE data frames ---------------------------------------------------------
struct ValueFrame {
  std::uint16_t seq = 0;  // TELEMETRY: frame sequence; CAPTURE: sample offset in the capture
  Signal signal = Signal::k;
  std::uint8_t tag = 0;    // TELEMETRY: low byte of the sample index; CAPTURE: 0
  std::int32_t value = 0;  // raw
  constexpr bool operator==(const ValueFrame&) const = default;
};

constexpr void encode(const ValueFrame& f, std::uint8_t* out) {
  put_u16(out, f.seq);
  out[2] = static_cast<std::uint8_t>(f.signal);
  out[3] = f.tag;
  put_i32(out + 4, f.value);
}
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, ValueFrame& f) {
  if (length != kTelemetryFrameLength) return DecodeError::wrong_length;
  if (in[2] >= kSignalCount) return DecodeError::bad_value;
  f = ValueFrame{get_u16(in), static_cast<Signal>(in[2]), in[3], get_i32(in + 4)};
  return DecodeError::none;
}

// --- commands ----------------------------------------------------------------------------------
enum class TelemetryCommand : std::uint8_t {
  stream_start = 0x30,
  stream_stop = 0x31,
  capture_arm = 0x38,
  capture_level = 0x39,
  capture_status = 0x3A,
  capture_index = 0x3B,
  capture_upload = 0x3C,
  capture_abort = 0x3D,
};
inline constexpr std::uint8_t kTelemetryCommandFirst = 0x30;
inline constexpr std::uint8_t kTelemetryCommandLast = 0x3F;
constexpr bool is_telemetry_command(std::uint8_t c) {
  return c >= kTelemetryCommandFirst && c <= kTelemetryCommandLast;
}

enum class Trigger : std::uint8_t {
  now = 0,      // the next sample (the command itself is the trigger)
  rising = 1,   // signal(k-1) < level <= signal(k)
  falling = 2,  // signal(k-1) > level >= signal(k)
  step = 3,     // reference edge: |x_d(k) - x_d(k-1)| >= level (level in Q24 um; signal ignored)
};
inline constexpr std::uint8_t kTriggerCount = 4;

enum class CaptureState : std::uint8_t { idle = 0, armed = 1, recording = 2, done = 3 };

struct TelemetryRequest {
  TelemetryCommand command = TelemetryCommand::stream_stop;
  std::uint8_t seq = 0;
  std::uint16_t a = 0;       // mask (START, ARM) or first sample (UPLOAD)
  std::uint16_t b = 0;       // decimation (START), samples (ARM) or count (UPLOAD)
  std::uint8_t trigger = 0;  // ARM
  std::uint8_t signal = 0;   // ARM: the trigger signal
  std::int32_t level = 0;    // LEVEL
  constexpr bool operator==(const TelemetryRequest&) const = default;
};

constexpr bool known_telemetry_command(std::uint8_t c) {
  switch (static_cast<TelemetryCommand>(c)) {
    case TelemetryCommand::stream_start:
    case TelemetryCommand::stream_stop:
    case TelemetryCommand::capture_arm:
    case TelemetryCommand::capture_level:
    case TelemetryCommand::capture_status:
    case TelemetryCommand::capture_index:
    case TelemetryCommand::capture_upload:
    case TelemetryCommand::capture_abort:
      return true;
  }
  return false;
}

constexpr std::uint8_t request_length(TelemetryCommand c) {
  switch (c) {
    case TelemetryCommand::stream_start:
      return 6;
    case TelemetryCommand::capture_arm:
      return 8;
    case TelemetryCommand::capture_level:
      return 6;
    case TelemetryCommand::capture_upload:
      return 6;
    case TelemetryCommand::stream_stop:
    case TelemetryCommand::capture_status:
    case TelemetryCommand::capture_index:
    case TelemetryCommand::capture_abort:
      return 2;
  }
  return 8;
}

// As the parameter requests: the exact length or longer with zero padding; seq recovered whenever
// there are two bytes, so a refusal can be answered.
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, TelemetryRequest& r) {
  if (length < 2 || length > 8) return DecodeError::wrong_length;
  r.seq = in[1];
  if (!known_telemetry_command(in[0])) return DecodeError::bad_value;
  const auto c = static_cast<TelemetryCommand>(in[0]);
  const std::uint8_t need = request_length(c);
  if (length < need) return DecodeError::wrong_length;
  for (std::uint8_t i = need; i < length; ++i)
    if (in[i] != 0) return DecodeError::bad_value;
  r.command = c;
  r.a = r.b = 0;
  r.trigger = r.signal = 0;
  r.level = 0;
  if (c == TelemetryCommand::capture_level) {
    r.level = get_i32(in + 2);
  } else if (need >= 6) {
    r.a = get_u16(in + 2);
    r.b = get_u16(in + 4);
    if (c == TelemetryCommand::capture_arm) {
      r.trigger = in[6];
      r.signal = in[7];
    }
  }
  return DecodeError::none;
}

constexpr std::uint8_t encode(const TelemetryRequest& r, std::uint8_t* out) {
  for (int i = 0; i < 8; ++i) out[i] = 0;
  out[0] = static_cast<std::uint8_t>(r.command);
  out[1] = r.seq;
  if (r.command == TelemetryCommand::capture_level) {
    put_i32(out + 2, r.level);
  } else {
    put_u16(out + 2, r.a);
    put_u16(out + 4, r.b);
    out[6] = r.trigger;
    out[7] = r.signal;
  }
  return 8;  // the DBC's PARAM_REQUEST length, zero padded (as encode(ParamRequest))
}

// The answer has the layout of a parameter response (ParamResponse, encode() in param_frames.hpp).
struct TelemetryResponse {
  std::uint8_t command = 0;  // request | 0x80
  std::uint8_t seq = 0;
  params::ParamStatus status = params::ParamStatus::ok;
  std::uint8_t arg = 0;
  std::uint32_t data = 0;
  constexpr bool operator==(const TelemetryResponse&) const = default;
};
inline constexpr std::uint8_t kTelemetryResponseFlag = 0x80;

constexpr void encode(const TelemetryResponse& r, std::uint8_t* out) {
  out[0] = r.command;
  out[1] = r.seq;
  out[2] = static_cast<std::uint8_t>(r.status);
  out[3] = r.arg;
  put_u32(out + 4, r.data);
}
constexpr DecodeError decode(const std::uint8_t* in, std::uint8_t length, TelemetryResponse& r) {
  if (length != 8) return DecodeError::wrong_length;
  if ((in[0] & kTelemetryResponseFlag) == 0 ||
      !is_telemetry_command(static_cast<std::uint8_t>(in[0] & ~kTelemetryResponseFlag)) ||
      in[2] > static_cast<std::uint8_t>(params::ParamStatus::inconsistent))
    return DecodeError::bad_value;
  r = TelemetryResponse{in[0], in[1], static_cast<params::ParamStatus>(in[2]), in[3], get_u32(in + 4)};
  return DecodeError::none;
}

}  // namespace hddservo::protocol
