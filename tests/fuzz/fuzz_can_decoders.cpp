// libFuzzer target: the two CAN controller decoders below the drive's protocol - the STM32
// FDCAN driver (hal/stm32_common/fdcan.hpp: RX FIFO elements -> frames, frames -> TX buffer
// elements, ECR / PSR) over a register block and message RAM in host memory that the input
// fills as a controller (or a fault) could, and SocketCAN's error-frame decoder and bus-off exit
// (hal/socketcan/can_socket.hpp).
//
// Input: a sequence of records, [op] then op's bytes (missing bytes are zero):
//   op % 4 == 0  FDCAN RX: RXF0S fill 1..3 and get index (byte 1), ECR (2-5), PSR (6-9), CCCR.INIT
//                (byte 10 bit 0), the element's header words R0 R1 (11-18) and 16 data words (19-82)
//   op % 4 == 1  FDCAN TX: TXFQS (1-4), PSR (5-8), a frame: id (9-12), flags (13: bit 0 FD,
//                1 BRS, 2 extended), length (14, mod 65), data (15-78)
//   op % 4 == 2  SocketCAN error frame: can_id (1-4), 8 data bytes (5-12)
//   op % 4 == 3  SocketCAN bus-off exit (byte 1 % 3 the evidence), retry check at time bytes 2-9
// Invariants (a violation aborts; the sanitizers catch the rest):
//  - FDCAN RX: a frame the driver returns is valid (11/29-bit id, classic <= 8 bytes without BRS,
//    FD one of the DLC lengths), its bytes are the element's (little-endian words), nothing after
//    its length is set, the FIFO get index is acknowledged, and its header re-encodes as the TX
//    side would write it; the error state is the PSR's;
//  - FDCAN TX: a valid frame with the bus on and room is written whole into the put element
//    (header decodes back to the frame, data zero-padded to the FD length) and requested; any
//    other is refused with the right status and the message RAM is not touched; the driver never
//    writes outside its TX buffer element;
//  - SocketCAN: every error frame is counted once; BUSOFF ends in bus-off, RESTARTED alone in
//    error-active; counters never go down; leaving bus-off counts a recovery exactly when the
//    state was bus-off, and afterwards no retry is due.
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <span>

#include <linux/can/error.h>

#include "hal/socketcan/can_socket.hpp"
#include "stm32_common/fdcan.hpp"

namespace {
using namespace hddservo;
namespace s = hddservo::stm32;
namespace f = hddservo::stm32::fdcan;
namespace sc = hddservo::hal::socketcan;

[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_can_decoders: invariant broken: %s\n", what);
  std::abort();
}
#define CHECK(cond, what)      \
  do {                         \
    if (!(cond)) broken(what); \
  } while (0)

struct Reader {
  const std::uint8_t* p;
  std::size_t n;
  std::uint8_t u8() {
    if (n == 0) return 0;
    --n;
    return *p++;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(u8()) << (8 * i);
    return v;
  }
  std::uint64_t u64() { return u32() | (static_cast<std::uint64_t>(u32()) << 32); }
};

bool valid_length(const hal::CanFrame& fr) {
  if (!fr.fd) return fr.length <= 8 && !fr.bit_rate_switch;
  return fr.length <= 64 && hal::fd_padded_length(fr.length) == fr.length;
}

struct Fdcan {
  s::FdcanRegs regs{};
  std::array<std::uint32_t, f::kRamWords> ram{};
  s::Fdcan can{{&regs, ram.data(), nullptr, s::FdcanTiming{}, true}};
};

void fdcan_rx(Fdcan& d, Reader& in) {
  const std::uint8_t b = in.u8();
  // The get index (F0GI) as a controller gives it, 0..2, and now and then 3, which no correct
  // controller reports: the driver must refuse it without reading or acknowledging.
  const std::uint32_t fill = 1u + b % 3u, get = (b >> 2) & 3u;
  d.regs.RXF0S = fill | (get << f::kRxf0sGetPos);
  d.regs.ECR = in.u32();
  d.regs.PSR = in.u32();
  d.regs.CCCR = (in.u8() & 1u) ? f::kCccrInit : 0u;
  d.regs.RXF0A = 0xFFFFFFFFu;
  std::uint32_t* e = &d.ram[f::kRxFifo0Word + get * f::kElementWords];
  for (std::uint32_t w = 0; w < f::kElementWords; ++w) e[w] = in.u32();
  CHECK(d.can.error_state() == f::error_state_from_psr(d.regs.PSR), "FDCAN error state is not the PSR's");
  hal::CanFrame out;
  out.data.fill(0xA5);  // the driver must set what it returns, and nothing else must matter
  if (get >= f::kRxElements) {
    const std::uint32_t faults = d.can.index_faults();
    CHECK(!d.can.receive(out), "FDCAN RX: a frame from a get index outside FIFO 0");
    CHECK(d.regs.RXF0A == 0xFFFFFFFFu, "FDCAN RX: an impossible get index was acknowledged");
    CHECK(d.can.index_faults() == faults + 1u, "FDCAN RX: an impossible get index was not counted");
    return;
  }
  CHECK(d.can.receive(out), "FDCAN RX: a filled FIFO gave no frame");
  CHECK(d.regs.RXF0A == get, "FDCAN RX: the get index was not acknowledged");
  CHECK(out.extended ? out.id <= 0x1FFFFFFFu : out.id <= 0x7FFu, "FDCAN RX: id out of range");
  CHECK(valid_length(out), "FDCAN RX: a length a controller cannot receive");
  CHECK(f::frame_valid(out, true), "FDCAN RX: a frame the driver itself would not send");
  for (std::uint32_t i = 0; i < out.length; ++i)
    CHECK(out.data[i] == static_cast<std::uint8_t>(e[2u + i / 4u] >> (8u * (i % 4u))),
          "FDCAN RX: a byte that is not the element's");
  const f::TxHeader h = f::tx_header(out);
  const hal::CanFrame again = f::rx_header(h.t0, h.t1);
  CHECK(again.id == out.id && again.extended == out.extended && again.fd == out.fd &&
            again.bit_rate_switch == out.bit_rate_switch && again.length == out.length,
        "FDCAN RX: the header does not re-encode to itself");
}

void fdcan_tx(Fdcan& d, Reader& in) {
  // The put index (TFQPI) as the input gives it: 0..2 (3 TX buffers), or 3, which no correct
  // controller reports and which the driver must refuse without writing.
  d.regs.TXFQS = in.u32();
  d.regs.PSR = in.u32();
  d.regs.TXBAR = 0;
  hal::CanFrame fr;
  fr.id = in.u32();
  const std::uint8_t flags = in.u8();
  fr.fd = (flags & 1u) != 0;
  fr.bit_rate_switch = (flags & 2u) != 0;
  fr.extended = (flags & 4u) != 0;
  fr.length = static_cast<std::uint8_t>(in.u8() % 65u);
  for (auto& byte : fr.data) byte = in.u8();
  const auto before = d.ram;
  const hal::CanSendStatus st = d.can.send(fr);
  const bool valid = f::frame_valid(fr, true);
  const bool bus_off = (d.regs.PSR & f::kPsrBo) != 0u;
  const bool full = (d.regs.TXFQS & f::kTxfqsFull) != 0u || ((d.regs.TXFQS >> f::kTxfqsPutPos) & 3u) >= f::kTxElements;
  if (!valid || bus_off || full) {
    CHECK(st == (!valid    ? hal::CanSendStatus::invalid_frame
                 : bus_off ? hal::CanSendStatus::bus_off
                           : hal::CanSendStatus::queue_full),
          "FDCAN TX: refused with the wrong status");
    CHECK(d.ram == before && d.regs.TXBAR == 0, "FDCAN TX: a refused frame touched the message RAM");
    return;
  }
  CHECK(st == hal::CanSendStatus::ok, "FDCAN TX: a valid frame with room refused");
  const std::uint32_t put = (d.regs.TXFQS >> f::kTxfqsPutPos) & 3u;
  CHECK(d.regs.TXBAR == (1u << put), "FDCAN TX: the put element was not requested");
  const std::uint32_t first = f::kTxBufferWord + put * f::kElementWords;
  for (std::uint32_t w = 0; w < f::kRamWords; ++w)
    if (w < first || w >= first + f::kElementWords)
      CHECK(d.ram[w] == before[w], "FDCAN TX: a word outside the put element changed");
  const hal::CanFrame h = f::rx_header(d.ram[first], d.ram[first + 1]);
  const std::uint8_t padded = fr.fd ? hal::fd_padded_length(fr.length) : fr.length;
  CHECK(h.id == fr.id && h.extended == fr.extended && h.fd == fr.fd && h.bit_rate_switch == fr.bit_rate_switch &&
            h.length == padded,
        "FDCAN TX: the element's header is not the frame's");
  for (std::uint32_t i = 0; i < padded; ++i) {
    const auto byte = static_cast<std::uint8_t>(d.ram[first + 2u + i / 4u] >> (8u * (i % 4u)));
    CHECK(byte == (i < fr.length ? fr.data[i] : 0u), "FDCAN TX: a data byte that is not the frame's (or padding 0)");
  }
}

void socketcan_error(sc::ErrorDetails& d, hal::CanCounters& c, Reader& in) {
  const std::uint32_t id = in.u32();
  std::array<std::uint8_t, 8> data{};
  for (auto& byte : data) byte = in.u8();
  const sc::ErrorDetails d0 = d;
  const hal::CanCounters c0 = c;
  sc::decode_error_frame(id, std::span<const std::uint8_t, 8>(data), d, c);
  CHECK(c.error_frames == c0.error_frames + 1, "SocketCAN: an error frame not counted once");
  CHECK(c.rx_overruns >= c0.rx_overruns && c.tx_dropped >= c0.tx_dropped, "SocketCAN: a counter went down");
  CHECK(d.bus_off_events >= d0.bus_off_events && d.restarts >= d0.restarts && d.bus_errors >= d0.bus_errors &&
            d.lost_arbitration >= d0.lost_arbitration && d.tx_timeouts >= d0.tx_timeouts,
        "SocketCAN: a detail counter went down");
  if (id & CAN_ERR_BUSOFF)
    CHECK(d.state == hal::CanErrorState::bus_off, "SocketCAN: BUSOFF did not end in bus-off");
  else if (id & CAN_ERR_RESTARTED)
    CHECK(d.state == hal::CanErrorState::active, "SocketCAN: RESTARTED did not end in error-active");
  CHECK(d.state == hal::CanErrorState::active || d.state == hal::CanErrorState::warning ||
            d.state == hal::CanErrorState::passive || d.state == hal::CanErrorState::bus_off,
        "SocketCAN: an error state out of range");
}

void socketcan_exit(sc::ErrorDetails& d, Reader& in) {
  const auto why = static_cast<sc::BusOffExit>(in.u8() % 3u);
  const std::int64_t now_ns = static_cast<std::int64_t>(in.u64() >> 2);
  const bool was_off = d.state == hal::CanErrorState::bus_off;
  const std::uint32_t recoveries = d.bus_off_recoveries;
  sc::leave_bus_off(d, why);
  CHECK(d.state != hal::CanErrorState::bus_off, "SocketCAN: still bus-off after the evidence");
  CHECK(d.bus_off_recoveries == recoveries + (was_off ? 1u : 0u), "SocketCAN: a recovery miscounted");
  CHECK(!sc::bus_off_retry_due(d, now_ns, 1), "SocketCAN: a retry due outside bus-off");
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  Fdcan d;  // a fresh controller per input (its RAM carries over between the records)
  sc::ErrorDetails details;
  hal::CanCounters counters;
  Reader in{data, size};
  for (int records = 0; in.n > 0 && records < 64; ++records) {
    switch (in.u8() % 4u) {
      case 0:
        fdcan_rx(d, in);
        break;
      case 1:
        fdcan_tx(d, in);
        break;
      case 2:
        socketcan_error(details, counters, in);
        break;
      case 3:
        socketcan_exit(details, in);
        break;
    }
  }
  return 0;
}
