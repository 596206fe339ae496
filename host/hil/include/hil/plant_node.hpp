// The plant side of the HIL: the simulated drive as a CAN node. Per sample it sends SAMPLE k
// (the LDV ADC counts, index k), takes COMMAND k from the firmware and advances the drive one
// period with it (DriveSide applies the one-sample computational delay). Templated on the CAN
// controller like the firmware node; hil-plant runs it over SocketCAN in lockstep or real time.
#pragma once

#include <cstdint>
#include <optional>

#include "hal/interfaces.hpp"
#include "loop/drive_side.hpp"
#include "loop/trajectory.hpp"
#include "protocol/frames.hpp"

namespace hddservo::hil {

// Faults the plant can inject, for the firmware's fault handling tests (docs/hil.md).
struct FaultInjection {
  std::uint32_t drop_from = UINT32_MAX;  // do not send SAMPLE k for drop_from <= k < drop_from + drop_count
  std::uint32_t drop_count = 0;
  std::uint32_t duplicate_every = 0;  // send every n-th SAMPLE twice
  std::uint32_t malformed_every = 0;  // after every n-th SAMPLE, a 7-byte SAMPLE and an unknown function id
  std::uint32_t stale_every = 0;      // after every n-th SAMPLE, resend SAMPLE k-1 (out of order)
};

struct PlantCounters {
  std::uint64_t samples_sent = 0;
  std::uint64_t samples_dropped = 0;     // by fault injection
  std::uint64_t commands = 0;            // COMMAND for the awaited index
  std::uint64_t stale_commands = 0;      // COMMAND for another index (late, duplicate)
  std::uint64_t malformed = 0;           // our COMMAND id with a bad payload
  std::uint64_t other_frames = 0;        // other ids (FAULT, HEARTBEAT, other nodes)
  std::uint64_t faults_reported = 0;     // FAULT frames from the firmware
  std::uint64_t heartbeats = 0;          // HEARTBEAT frames from the firmware
  std::uint64_t missing_commands = 0;    // periods applied without a COMMAND (real time: late)
  std::uint64_t safe_zero_commands = 0;  // COMMANDs with kStatusSafeZero
};

template <hal::CanController Can>
class PlantNode {
 public:
  PlantNode(Can& can, loop::DriveSide& drive, std::uint8_t node, const FaultInjection& faults = {})
      : can_(can), drive_(drive), node_(node), faults_(faults) {}

  const PlantCounters& counters() const { return counters_; }
  std::uint32_t index() const { return drive_.index(); }
  // The COMMAND received for the current index (until advance() applies it).
  std::optional<protocol::CommandFrame> command() const { return command_; }

  // Sends SAMPLE for the drive's current index (unless fault injection drops it). Returns whether
  // it went out, so a lockstep caller knows not to wait for an answer.
  bool send_sample(bool last) {
    const std::uint32_t k = drive_.index();
    command_.reset();
    if (k >= faults_.drop_from && k - faults_.drop_from < faults_.drop_count) {
      ++counters_.samples_dropped;
      return false;
    }
    const protocol::SampleFrame s{k, drive_.counts(),
                                  static_cast<std::uint8_t>((drive_.over_range() ? protocol::kSampleOverRange : 0) |
                                                            (last ? protocol::kSampleLast : 0))};
    send(s);
    ++counters_.samples_sent;
    if (faults_.duplicate_every && (k % faults_.duplicate_every) == faults_.duplicate_every - 1) send(s);
    if (faults_.stale_every && k > 0 && (k % faults_.stale_every) == faults_.stale_every - 1)
      send(protocol::SampleFrame{k - 1, s.adc_counts, 0});
    if (faults_.malformed_every && (k % faults_.malformed_every) == faults_.malformed_every - 1) {
      hal::CanFrame bad{};
      bad.id = protocol::frame_id(protocol::kSampleBase, node_);
      bad.length = 7;
      (void)can_.send(bad);
      bad.id = 0x300 + node_;  // addressed to the node, but no such function
      bad.length = 8;
      (void)can_.send(bad);
    }
    return true;
  }

  // Offers a received frame; true when it is the COMMAND for the current index.
  bool on_frame(const hal::CanFrame& f) {
    if (f.extended || f.id != protocol::frame_id(protocol::kCommandBase, node_)) {
      if (!f.extended && f.id == protocol::frame_id(protocol::kFaultBase, node_)) ++counters_.faults_reported;
      if (!f.extended && f.id == protocol::frame_id(protocol::kHeartbeatBase, node_)) ++counters_.heartbeats;
      ++counters_.other_frames;
      return false;
    }
    protocol::CommandFrame c;
    if (f.fd || protocol::decode(f.data.data(), f.length, c) != protocol::DecodeError::none) {
      ++counters_.malformed;
      return false;
    }
    if (c.status & protocol::kStatusSafeZero) ++counters_.safe_zero_commands;
    if (c.index != drive_.index() || command_) {
      ++counters_.stale_commands;
      // A safe-zero command is obeyed whatever its index: the firmware drives the DAC to zero.
      if ((c.status & protocol::kStatusSafeZero) && c.dac_code == 0) held_code_ = 0;
      return false;
    }
    command_ = c;
    ++counters_.commands;
    return true;
  }

  // Records sample k and advances the drive one period with COMMAND k, or - when it did not come -
  // with the code the driver holds (the last one applied).
  loop::PlantSample advance() {
    loop::PlantSample p;
    p.k = drive_.index();
    p.adc_counts = drive_.counts();
    p.y_um = drive_.plant().position_um();
    p.x_um = drive_.plant().rigid_position_um();
    p.v_um_s = drive_.plant().velocity_um_s();
    p.z_um = drive_.plant().bristle_z();
    p.friction_V = drive_.plant().friction_V();
    if (command_) {
      held_code_ = command_->dac_code;
    } else {
      ++counters_.missing_commands;
    }
    command_.reset();
    p.dac_code = held_code_;
    drive_.apply(held_code_);
    p.applied_V = drive_.applied_V();
    return p;
  }

 private:
  void send(const protocol::SampleFrame& s) {
    hal::CanFrame f{};
    f.id = protocol::frame_id(protocol::kSampleBase, node_);
    f.length = protocol::kSampleLength;
    protocol::encode(s, f.data.data());
    (void)can_.send(f);
  }

  Can& can_;
  loop::DriveSide& drive_;
  std::uint8_t node_;
  FaultInjection faults_;
  PlantCounters counters_{};
  std::optional<protocol::CommandFrame> command_;
  std::int16_t held_code_ = 0;
};

}  // namespace hddservo::hil
