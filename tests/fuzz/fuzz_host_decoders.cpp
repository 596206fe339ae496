// libFuzzer target: what servoctl does with the drive's answers - the response decoders
// (parameter, telemetry, security), the stream and capture assemblers (hil/telemetry_client.hpp)
// and the CSV and user-unit formatting - on arbitrary bytes, as a buggy or hostile drive could send.
//
// Input: [0..1] stream mask, [2..3] decimation, [4..5] capture samples (mod kMaxSamples), [6..9] the STOP
// answer's frame count (bytes 6..9 shifted right by byte 9 mod 33), then up to 64 9-byte records:
// [kind] [8 frame bytes] (kind % 4: 0 PARAM_RESPONSE, 1 TELEMETRY, 2 CAPTURE, 3 SECURITY_ACK;
// TELEMETRY with kind bit 2 clear: the sequence follows the last frame's, see below).
// Cost bound (so a run makes thousands of executions a second, not a handful): a TELEMETRY frame
// moves the sequence by at most kMaxJump frames either way (a jump back is a repeat or an old
// frame; a larger gap only makes more rows of the same kind), and the assembler materialises at
// most kRowsBeyond rows past the last group received (servoctl: 2^18, the same code path); a
// capture has fewer than kMaxSamples samples (servoctl: up to the drive's 64 KiB).
// Invariants (a violation aborts; the sanitizers catch the rest):
//  - a decoded response re-encodes to the same 8 bytes (nothing the decoder accepts is lost);
//  - the stream assembler counts every frame: received + repeats <= frames given; its rows never
//    outnumber what the frames and the STOP count can describe, and a hostile STOP count (up to
//    2^32) costs no more than a bounded allocation;
//  - the capture assembler accepts a frame exactly when it lies in the capture;
//  - the CSVs and the user-unit strings are produced without throwing.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "hil/telemetry_client.hpp"
#include "hostlib/param_units.hpp"
#include "params/param_table.hpp"
#include "protocol/param_frames.hpp"
#include "protocol/telemetry_frames.hpp"
#include "security/unlock_frames.hpp"
#include "security/unlock_service.hpp"

namespace {
using namespace hddservo;

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_host_decoders: invariant broken: %s\n", what);
  std::abort();
}

std::uint16_t u16(const std::uint8_t* p) { return static_cast<std::uint16_t>(p[0] | (p[1] << 8)); }
std::uint32_t u32(const std::uint8_t* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

constexpr std::uint16_t kMaxJump = 32;      // frames a TELEMETRY sequence moves by, either way
constexpr std::uint64_t kRowsBeyond = 64;   // the assembler's limit past the last group received
constexpr std::uint32_t kMaxSamples = 257;  // a capture has fewer samples (its CSV costs one row a sample)
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 10) return 0;
  std::uint16_t mask = static_cast<std::uint16_t>(u16(data) & protocol::kSelectableMask);
  if (mask == 0) mask = 1u << 1;
  const std::uint16_t decimation = static_cast<std::uint16_t>(u16(data + 2) == 0 ? 1 : u16(data + 2));
  const std::uint32_t samples = u16(data + 4) % kMaxSamples;
  // Log-uniform over 0 .. 2^32: believable counts as often as absurd ones.
  const std::uint32_t shift = data[9] % 33u;
  const std::uint32_t produced = shift >= 32 ? 0u : u32(data + 6) >> shift;
  std::uint16_t capture_mask = static_cast<std::uint16_t>(mask & protocol::kCapturableMask);
  if (capture_mask == 0) capture_mask = 1u << 1;
  hil::StreamAssembler stream(mask, decimation, kRowsBeyond);
  hil::CaptureAssembler capture(capture_mask, samples);
  std::size_t stream_frames = 0;
  std::uint16_t next_seq = 0;
  std::uint8_t b_seq[8]{};
  // At most 64 frames, each moving the sequence by less than kMaxJump (lost groups keep their
  // rows, by design: a larger jump costs rows, not coverage).
  for (std::size_t at = 10, n = 0; at + 9 <= size && n < 64; at += 9, ++n) {
    const std::uint8_t kind = data[at] % 4;
    const std::uint8_t* b = data + at + 1;  // may point at b_seq below
    std::uint8_t again[8]{};
    switch (kind) {
      case 0: {
        protocol::ParamResponse r;
        if (protocol::decode(b, 8, r) == protocol::DecodeError::none) {
          protocol::encode(r, again);
          if (std::memcmp(b, again, 8) != 0) broken("PARAM_RESPONSE re-encodes differently");
          // What servoctl prints of a value: the parameter it names, in user units.
          if (const auto i = params::index_of_raw_id(r.arg)) {
            (void)hostlib::format_value(*i, static_cast<std::int32_t>(r.data));
            (void)hostlib::to_user(*i, static_cast<std::int32_t>(r.data));
          }
        }
        protocol::TelemetryResponse t;
        if (protocol::decode(b, 8, t) == protocol::DecodeError::none) {
          protocol::encode(t, again);
          if (std::memcmp(b, again, 8) != 0) broken("telemetry response re-encodes differently");
        }
        break;
      }
      case 1:
      case 2: {
        protocol::ValueFrame v;
        if (protocol::decode(b, 8, v) != protocol::DecodeError::none) break;
        // Kind bit 2 clear: the sequence moves on by 0..7 from the last frame (a stream as a drive
        // sends it, with some loss); set: up to kMaxJump on or back (repeats, old frames; the first
        // frame: a sequence below kMaxJump).
        if (kind == 1) {
          const auto step = (data[at] & 4) == 0 ? (v.seq & 7u) : (v.seq % (2u * kMaxJump)) - kMaxJump;
          v.seq = static_cast<std::uint16_t>(stream_frames == 0 && (data[at] & 4) ? v.seq % kMaxJump : next_seq + step);
          b_seq[0] = static_cast<std::uint8_t>(v.seq);
          b_seq[1] = static_cast<std::uint8_t>(v.seq >> 8);
          std::memcpy(b_seq + 2, b + 2, 6);
          b = b_seq;
        }
        if (kind == 1) next_seq = static_cast<std::uint16_t>(v.seq + 1);
        protocol::encode(v, again);
        if (std::memcmp(b, again, 8) != 0) broken("value frame re-encodes differently");
        (void)hil::format_value(v.signal, v.value);
        if (kind == 1) {
          stream.add(v);
          ++stream_frames;
        } else {
          const bool inside =
              v.seq < samples && v.tag == 0 && (capture_mask & (1u << static_cast<std::uint8_t>(v.signal))) != 0;
          if (capture.add(v) != inside) broken("capture accepts a frame outside it, or refuses one inside");
        }
        break;
      }
      case 3: {
        security::SecurityAck a;
        if (security::decode(b, 8, a) == protocol::DecodeError::none) {
          security::encode(a, again);
          if (std::memcmp(b, again, 8) != 0) broken("SECURITY_ACK re-encodes differently");
          (void)security::to_string(a.detail);
        }
        break;
      }
    }
  }
  if (stream.received() > stream_frames) broken("more frames received than given");
  stream.finish(produced);
  const std::uint64_t groups_seen = stream_frames * kMaxJump + 1;  // each frame moves the sequence by <= kMaxJump
  if (stream.rows().size() > groups_seen + kRowsBeyond) broken("rows beyond what the frames describe");
  (void)hil::telemetry_csv(stream.rows(), mask);
  (void)capture.csv(static_cast<std::uint32_t>(produced));
  (void)capture.missing_in(0, samples);
  return 0;
}
