// Bus load of a CAN traffic table on classic CAN and on CAN FD, with worst-case bit stuffing.
// vcan has no bit rate, so this is computed, never measured (docs/socketcan.md, "Bus load").
//
// Bits per frame, data frames, the 3-bit intermission included (a frame can follow at once):
//
// Classic CAN (Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN) schedulability
// analysis: Refuted, revisited and revised", Real-Time Systems 35(3), 2007, eq. (1)-(2)):
//   11-bit id: 47 + 8n overhead+data bits, of which 34 + 8n (SOF .. CRC) are stuffed;
//   29-bit id: 67 + 8n, of which 54 + 8n are stuffed;
//   worst-case stuff bits over L stuffed bits = floor((L - 1) / 4): the first stuff bit after
//   5 equal bits, then one every 4 (the stuff bit starts the next run).
//   => 11-bit, 8 bytes: 47 + 64 + floor(97 / 4) = 135 bits.
//
// CAN FD, ISO 11898-1:2015 frame with stuff count (field sizes as in Linux
// include/linux/can/length.h, can_frame_bits(), V. Mailhol 2023, which cites ISO 11898-1:2015
// 10.4.2.6 for the fixed stuff bits):
//   header SOF..DLC: 22 bits (11-bit id: SOF 1, id 11, RRS 1, IDE 1, FDF 1, res 1, BRS 1, ESI 1,
//     DLC 4) or 41 bits (29-bit id: + SRR 1, id extension 18); then 8n data bits.
//   Dynamic stuffing covers SOF .. end of data: worst case floor((header + 8n - 1) / 4).
//   CRC field: stuff count 4 + CRC 17 (n <= 16) or 21 (n > 16) + fixed stuff bits
//     1 + floor((4 + CRC) / 4) = 6 or 7 (one before the stuff count, then one after every 4
//     bits; Vector e-learning "Bit stuffing for CAN FD"), + CRC delimiter 1.
//   Then ACK 1, ACK delimiter 1, EOF 7, intermission 3.
//   => 11-bit, 64 bytes: 22 + 512 + 133 + 4 + 21 + 7 + 1 + 1 + 1 + 7 + 3 = 712 bits (length.h's
//      "CAN-FD SFF bitstuffing" maximum; its other maxima 135, 160 and 736 are tested too).
// Phases with BRS: the nominal rate carries SOF .. BRS (17 bits for an 11-bit id, 36 for a
// 29-bit id) with their worst-case stuff bits (floor((17 - 1) / 4) = 4, floor(35 / 4) = 8), and
// CRC delimiter, ACK, ACK delimiter, EOF, intermission (13 bits); the data rate carries ESI,
// DLC, data, the remaining dynamic stuff bits, stuff count, CRC and fixed stuff bits. The rate
// switches at the sample points of BRS and of the CRC delimiter; counting both bits wholly at
// the nominal rate is the conservative (longer) choice. Without BRS everything is nominal.
// Worst case also ignores that some header bits are fixed (e.g. FDF recessive, res dominant),
// which can only shorten a real frame.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace hddservo::busload {

enum class Stuffing { worst_case, none };  // none: no dynamic stuff bits (FD fixed ones stay)

// One classic CAN data frame of `payload` (0..8) bytes, intermission included.
int classic_frame_bits(int payload, bool extended, Stuffing stuffing = Stuffing::worst_case);

struct FdBits {
  int nominal = 0;  // bits at the nominal (arbitration) rate
  int data = 0;     // bits at the data rate (0 without BRS: all nominal)
  int total() const { return nominal + data; }
};
// One CAN FD data frame; `payload` must be a valid FD length (0..8,12,16,20,24,32,48,64).
FdBits fd_frame_bits(int payload, bool extended, bool brs = true, Stuffing stuffing = Stuffing::worst_case);

struct BusRates {
  double nominal_bps = 1e6;
  double data_bps = 5e6;
};

struct TrafficEntry {
  std::string name;
  std::string id;      // as shown, e.g. "0x101"
  int payload = 8;     // bytes per message
  double rate_hz = 0;  // messages per second (all nodes)
  bool extended = false;
};

struct LoadRow {
  TrafficEntry entry;
  // classic: a message above 8 bytes is split into 8-byte frames (+ the remainder)
  int classic_frames = 0;  // frames per message
  int classic_bits = 0;    // bits per message
  double classic_bps = 0;
  double classic_load = 0;  // fraction of the nominal rate
  // FD: padded up to a DLC length; above 64 bytes split into 64-byte frames
  int fd_length = 0;  // padded payload of the (last) frame
  int fd_frames = 0;
  FdBits fd_bits;        // per message
  double fd_time_s = 0;  // per message
  double fd_bps = 0;     // bits on the wire per second (both phases)
  double fd_load = 0;
};

struct LoadReport {
  BusRates rates;
  Stuffing stuffing = Stuffing::worst_case;
  std::vector<LoadRow> rows;
  double classic_load = 0;
  double classic_frames_per_s = 0;
  double fd_load = 0;
  double fd_frames_per_s = 0;
  double fd_nominal_load = 0;     // the part of fd_load spent at the nominal rate
  double fd_data_bits_per_s = 0;  // data-phase bits per second
  // The CAN FD data rate at which the table reaches `target_load` (fraction), or nothing when the
  // nominal-rate phases alone already exceed it.
  std::optional<double> required_data_bps(double target_load) const;
  // How many 8-byte 11-bit classic frames per second the nominal rate carries.
  double classic_capacity_8byte() const;
};

LoadReport compute_load(const std::vector<TrafficEntry>& traffic, const BusRates& rates,
                        Stuffing stuffing = Stuffing::worst_case);

// This project's HIL traffic (firmware/protocol/frames.hpp): per node SAMPLE 0x100+node and
// COMMAND 0x180+node (8 bytes at sample_rate each), HEARTBEAT 0x700+node (8 bytes), and the
// cyclic telemetry TELEMETRY 0x380+node (docs/telemetry.md: 8-byte frames, a group of 1 + signals
// frames every decimation-th sample; the default is servoctl stream's, e and u every 20th
// sample; 0 signals: none). Rows cover all nodes.
std::vector<TrafficEntry> hil_traffic(int nodes = 1, double sample_rate = 10000, double heartbeat_rate = 10,
                                      int telemetry_signals = 2, int telemetry_decimation = 20);

// The table and the conclusion lines; markdown for docs.
std::string render_report(const LoadReport& report, bool markdown, double target_load = 0.8);

// "1M", "5M", "500k", "2000000" -> bit/s; throws std::invalid_argument.
double parse_rate(const std::string& text);

}  // namespace hddservo::busload
