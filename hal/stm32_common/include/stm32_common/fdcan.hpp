// FDCAN driver for the STM32G4/G0 FDCAN (Bosch M_CAN with ST's fixed message-RAM layout): models
// hal::CanController. Classic CAN and CAN FD (bit-rate switch), standard and extended ids.
//
//   message RAM per instance (212 words, RM0440 44.3.3 / RM0444 35.3.3), word offsets:
//     0   28 standard filters (1 word)        28  8 extended filters (2 words)
//     44  RX FIFO 0: 3 elements of 18 words   98  RX FIFO 1 (unused)
//     152 TX event FIFO (unused)              158 TX buffers: 3 elements of 18 words (TX FIFO mode)
//   an element: 2 header words + 64 data bytes, data little-endian within each word; the RAM is
//   accessed as 32-bit words only.
//
// RX FIFO 0 runs in blocking mode: when it is full a new frame is discarded by the hardware and
// IR.RF0L (message lost) is set; that flag is routed to interrupt line 0 and on_interrupt() counts
// each occurrence in CanCounters::rx_overruns - a full FIFO is counted, never overwritten.
// Errors: error_state() from PSR (BO, EP, EW); error_frames accumulates ECR.CEL (cleared on read)
// in receive(). A bus-off controller sets CCCR.INIT; receive() clears it, which starts the
// recovery (128 x 11 recessive bits) - automatic bus-off recovery.
// Threads: send/receive/set_filters/error_state/counters in the background context,
// on_interrupt() in the FDCAN line-0 interrupt (its only shared word is rx_overruns, one writer).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "hal/can_frame.hpp"
#include "stm32_common/fdcan_bit_timing.hpp"
#include "stm32_common/mmio.hpp"
#include "stm32_common/regs.hpp"

namespace hddservo::stm32 {

namespace fdcan {
// Message RAM layout (words).
inline constexpr std::uint32_t kStdFilterWord = 0, kStdFilters = 28;
inline constexpr std::uint32_t kExtFilterWord = 28, kExtFilters = 8;
inline constexpr std::uint32_t kRxFifo0Word = 44, kRxFifo1Word = 98, kRxElements = 3;
inline constexpr std::uint32_t kTxEventWord = 152, kTxBufferWord = 158, kTxElements = 3;
inline constexpr std::uint32_t kElementWords = 18;
inline constexpr std::uint32_t kRamWords = 212;  // 0x350 bytes
static_assert(kTxBufferWord + kTxElements * kElementWords == kRamWords);
static_assert(kRxFifo0Word + kRxElements * kElementWords == kRxFifo1Word);

// CCCR
inline constexpr std::uint32_t kCccrInit = 1u << 0, kCccrCce = 1u << 1, kCccrDar = 1u << 6;
inline constexpr std::uint32_t kCccrFdoe = 1u << 8, kCccrBrse = 1u << 9;
// IR / IE
inline constexpr std::uint32_t kIrRf0n = 1u << 0, kIrRf0f = 1u << 1, kIrRf0l = 1u << 2;
inline constexpr std::uint32_t kIrEp = 1u << 17, kIrEw = 1u << 18, kIrBo = 1u << 19;
inline constexpr std::uint32_t kIleEint0 = 1u << 0;
// RXGFC
inline constexpr std::uint32_t kRxgfcRrfe = 1u << 0, kRxgfcRrfs = 1u << 1;
inline constexpr std::uint32_t kRxgfcAnfeReject = 2u << 2, kRxgfcAnfsReject = 2u << 4;
inline constexpr std::uint32_t kRxgfcF0om = 1u << 9;  // 0: blocking
inline constexpr std::uint32_t kRxgfcLssPos = 16, kRxgfcLsePos = 24;
// RXF0S / RXF0A
inline constexpr std::uint32_t kRxf0sFillMask = 0xFu, kRxf0sGetPos = 8, kRxf0sFull = 1u << 24, kRxf0sLost = 1u << 25;
// TXBC / TXFQS
inline constexpr std::uint32_t kTxbcTfqm = 1u << 24;
inline constexpr std::uint32_t kTxfqsPutPos = 16, kTxfqsFull = 1u << 21;
// PSR / ECR
inline constexpr std::uint32_t kPsrEp = 1u << 5, kPsrEw = 1u << 6, kPsrBo = 1u << 7;
inline constexpr std::uint32_t kEcrTecMask = 0xFFu, kEcrRecPos = 8, kEcrRecMask = 0x7Fu, kEcrRp = 1u << 15,
                               kEcrCelPos = 16;
// Element header bits (T0/R0, T1/R1)
inline constexpr std::uint32_t kXtd = 1u << 30, kRtr = 1u << 29, kStdIdPos = 18;
inline constexpr std::uint32_t kFdf = 1u << 21, kBrs = 1u << 20, kDlcPos = 16;
// Filter elements
inline constexpr std::uint32_t kSftClassic = 2u << 30, kSfecFifo0 = 1u << 27, kSfid1Pos = 16;
inline constexpr std::uint32_t kEfecFifo0 = 1u << 29, kEftClassic = 2u << 30;

inline constexpr std::uint32_t kConfigPolls = 100000;  // INIT handshake (clock-domain crossing)

constexpr std::uint8_t dlc_for_length(std::uint8_t padded_length) {
  if (padded_length <= 8) return padded_length;
  switch (padded_length) {
    case 12:
      return 9;
    case 16:
      return 10;
    case 20:
      return 11;
    case 24:
      return 12;
    case 32:
      return 13;
    case 48:
      return 14;
    default:
      return 15;
  }
}
constexpr std::uint8_t length_for_dlc(std::uint8_t dlc, bool fd) {
  constexpr std::uint8_t fd_lengths[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  const std::uint8_t d = static_cast<std::uint8_t>(dlc & 0xFu);
  if (!fd) return d > 8 ? std::uint8_t{8} : d;  // classic: DLC 9..15 mean 8 bytes
  return fd_lengths[d];
}

struct TxHeader {
  std::uint32_t t0 = 0, t1 = 0;
  std::uint8_t padded_length = 0;
};
constexpr bool frame_valid(const hal::CanFrame& f, bool fd_enabled) {
  if (f.extended ? f.id > 0x1FFFFFFFu : f.id > 0x7FFu) return false;
  if (f.fd) return fd_enabled && f.length <= 64;
  return !f.bit_rate_switch && f.length <= 8;
}
constexpr TxHeader tx_header(const hal::CanFrame& f) {
  const std::uint8_t padded = f.fd ? hal::fd_padded_length(f.length) : f.length;
  TxHeader h;
  h.t0 = f.extended ? (kXtd | (f.id & 0x1FFFFFFFu)) : ((f.id & 0x7FFu) << kStdIdPos);
  h.t1 = (f.fd ? kFdf : 0u) | (f.fd && f.bit_rate_switch ? kBrs : 0u) |
         (static_cast<std::uint32_t>(dlc_for_length(padded)) << kDlcPos);  // EFC 0, MM 0
  h.padded_length = padded;
  return h;
}
// RX element header -> frame (without data).
constexpr hal::CanFrame rx_header(std::uint32_t r0, std::uint32_t r1) {
  hal::CanFrame f;
  f.extended = (r0 & kXtd) != 0u;
  f.id = f.extended ? (r0 & 0x1FFFFFFFu) : ((r0 >> kStdIdPos) & 0x7FFu);
  f.fd = (r1 & kFdf) != 0u;
  f.bit_rate_switch = f.fd && (r1 & kBrs) != 0u;
  f.length = length_for_dlc(static_cast<std::uint8_t>((r1 >> kDlcPos) & 0xFu), f.fd);
  return f;
}
// Classic filter + mask, matches store in RX FIFO 0.
constexpr std::uint32_t std_filter_element(const hal::CanFilter& f) {
  return kSftClassic | kSfecFifo0 | ((f.id & 0x7FFu) << kSfid1Pos) | (f.mask & 0x7FFu);
}
struct ExtFilterWords {
  std::uint32_t f0 = 0, f1 = 0;
};
constexpr ExtFilterWords ext_filter_element(const hal::CanFilter& f) {
  return {kEfecFifo0 | (f.id & 0x1FFFFFFFu), kEftClassic | (f.mask & 0x1FFFFFFFu)};
}
constexpr hal::CanErrorState error_state_from_psr(std::uint32_t psr) {
  if ((psr & kPsrBo) != 0u) return hal::CanErrorState::bus_off;
  if ((psr & kPsrEp) != 0u) return hal::CanErrorState::passive;
  if ((psr & kPsrEw) != 0u) return hal::CanErrorState::warning;
  return hal::CanErrorState::active;
}
struct ErrorCounters {
  std::uint32_t tec = 0, rec = 0;
  bool receive_passive = false;
  std::uint32_t logged = 0;  // CEL: errors since the last read
};
constexpr ErrorCounters decode_ecr(std::uint32_t ecr) {
  return {ecr & kEcrTecMask, (ecr >> kEcrRecPos) & kEcrRecMask, (ecr & kEcrRp) != 0u, (ecr >> kEcrCelPos) & 0xFFu};
}
}  // namespace fdcan

class Fdcan {
 public:
  struct Config {
    FdcanRegs* regs;
    volatile std::uint32_t* ram;     // this instance's 212 words of message RAM
    FdcanConfigRegs* clock_divider;  // FDCAN_CONFIG (shared by all instances): set by FDCAN1 only
    FdcanTiming timing;
    bool fd;  // FDOE + BRSE
  };

  explicit Fdcan(const Config& c) : c_(c) {}

  // Configures bit timing, an accept-all filter, RX FIFO 0 blocking, TX FIFO, the message-lost
  // interrupt on line 0, and joins the bus. False if the INIT handshake timed out.
  [[nodiscard]] bool init() {
    if (!enter_config()) return false;
    if (c_.clock_divider != nullptr) c_.clock_divider->CKDIV = 0u;
    c_.regs->CCCR = fdcan::kCccrInit | fdcan::kCccrCce | (c_.fd ? (fdcan::kCccrFdoe | fdcan::kCccrBrse) : 0u);
    c_.regs->NBTP = c_.timing.nbtp;
    c_.regs->DBTP = c_.timing.dbtp;
    c_.regs->TDCR = c_.timing.tdcr;
    for (std::uint32_t i = 0; i < fdcan::kRamWords; ++i) c_.ram[i] = 0u;
    c_.regs->RXGFC = fdcan::kRxgfcRrfs | fdcan::kRxgfcRrfe;  // no filter list: accept all into FIFO 0
    c_.regs->TXBC = 0u;                                      // TX FIFO (not queue) mode
    c_.regs->IR = 0xFFFFFFFFu;
    c_.regs->ILS = 0u;
    c_.regs->IE = fdcan::kIrRf0l;
    c_.regs->ILE = fdcan::kIleEint0;
    return leave_config();
  }

  hal::CanSendStatus send(const hal::CanFrame& f) {
    if (!fdcan::frame_valid(f, c_.fd)) return hal::CanSendStatus::invalid_frame;
    if ((c_.regs->PSR & fdcan::kPsrBo) != 0u) return hal::CanSendStatus::bus_off;
    const std::uint32_t fqs = c_.regs->TXFQS;
    if ((fqs & fdcan::kTxfqsFull) != 0u) {
      ++tx_dropped_;
      return hal::CanSendStatus::queue_full;
    }
    const std::uint32_t put = (fqs >> fdcan::kTxfqsPutPos) & 3u;
    if (put >= fdcan::kTxElements) {
      // TFQPI names a buffer this layout does not have (element 3 would be past the instance's
      // message RAM): refused like a full queue, nothing written.
      ++tx_dropped_;
      ++index_faults_;
      return hal::CanSendStatus::queue_full;
    }
    volatile std::uint32_t* e = c_.ram + fdcan::kTxBufferWord + put * fdcan::kElementWords;
    const fdcan::TxHeader h = fdcan::tx_header(f);
    e[0] = h.t0;
    e[1] = h.t1;
    for (std::uint32_t w = 0; w * 4u < h.padded_length; ++w) {
      std::uint32_t word = 0;
      for (std::uint32_t b = 0; b < 4u; ++b) {
        const std::uint32_t i = 4u * w + b;
        const std::uint32_t byte = i < f.length ? f.data[i] : 0u;  // FD padding bytes are zero
        word |= byte << (8u * b);
      }
      e[2u + w] = word;
    }
    c_.regs->TXBAR = 1u << put;
    ++tx_frames_;
    return hal::CanSendStatus::ok;
  }

  [[nodiscard]] bool receive(hal::CanFrame& out) {
    if ((c_.regs->CCCR & fdcan::kCccrInit) != 0u && (c_.regs->PSR & fdcan::kPsrBo) != 0u) {
      reg_clear(c_.regs->CCCR, fdcan::kCccrInit);  // bus-off recovery
    }
    error_frames_ += fdcan::decode_ecr(c_.regs->ECR).logged;
    const std::uint32_t s = c_.regs->RXF0S;
    if ((s & fdcan::kRxf0sFillMask) == 0u) return false;
    const std::uint32_t get = (s >> fdcan::kRxf0sGetPos) & 3u;
    if (get >= fdcan::kRxElements) {
      // F0GI names an element FIFO 0 does not have (3 would be FIFO 1's first): nothing read,
      // nothing acknowledged, counted.
      ++index_faults_;
      return false;
    }
    const volatile std::uint32_t* e = c_.ram + fdcan::kRxFifo0Word + get * fdcan::kElementWords;
    out = fdcan::rx_header(e[0], e[1]);
    const std::uint32_t words = (static_cast<std::uint32_t>(out.length) + 3u) / 4u;
    for (std::uint32_t w = 0; w < words; ++w) {
      const std::uint32_t word = e[2u + w];
      for (std::uint32_t b = 0; b < 4u && 4u * w + b < out.length; ++b) {
        out.data[4u * w + b] = static_cast<std::uint8_t>(word >> (8u * b));
      }
    }
    c_.regs->RXF0A = get;
    ++rx_frames_;
    return true;
  }

  // Replaces the acceptance filters (classic id/mask, matches into FIFO 0, everything else
  // rejected). Zero filters: nothing is received. False if there are more than 28 standard or 8
  // extended filters (nothing changed then) or the INIT handshake failed.
  [[nodiscard]] bool set_filters(const hal::CanFilter* filters, std::size_t count) {
    std::uint32_t n_std = 0, n_ext = 0;
    for (std::size_t i = 0; i < count; ++i) {
      if (filters[i].extended) {
        ++n_ext;
      } else {
        ++n_std;
      }
    }
    if (n_std > fdcan::kStdFilters || n_ext > fdcan::kExtFilters) return false;
    if (!enter_config()) return false;
    std::uint32_t s = 0, x = 0;
    for (std::size_t i = 0; i < count; ++i) {
      if (filters[i].extended) {
        const fdcan::ExtFilterWords w = fdcan::ext_filter_element(filters[i]);
        c_.ram[fdcan::kExtFilterWord + 2u * x] = w.f0;
        c_.ram[fdcan::kExtFilterWord + 2u * x + 1u] = w.f1;
        ++x;
      } else {
        c_.ram[fdcan::kStdFilterWord + s] = fdcan::std_filter_element(filters[i]);
        ++s;
      }
    }
    c_.regs->RXGFC = (n_ext << fdcan::kRxgfcLsePos) | (n_std << fdcan::kRxgfcLssPos) | fdcan::kRxgfcAnfsReject |
                     fdcan::kRxgfcAnfeReject | fdcan::kRxgfcRrfs | fdcan::kRxgfcRrfe;
    return leave_config();
  }

  hal::CanErrorState error_state() const { return fdcan::error_state_from_psr(c_.regs->PSR); }
  fdcan::ErrorCounters error_counters() const { return fdcan::decode_ecr(c_.regs->ECR); }

  // Put / get indices the controller reported outside its 3 elements (a hardware fault: a
  // correct controller never does).
  std::uint32_t index_faults() const { return index_faults_; }

  hal::CanCounters counters() const {
    hal::CanCounters k;
    k.rx_frames = rx_frames_;
    k.tx_frames = tx_frames_;
    k.rx_overruns = rx_overruns_.load(std::memory_order_relaxed);
    k.tx_dropped = tx_dropped_;
    k.error_frames = error_frames_;
    return k;
  }

  // Interrupt line 0 (only RF0L is enabled): one lost frame per occurrence of the flag.
  void on_interrupt() {
    if ((c_.regs->IR & fdcan::kIrRf0l) != 0u) {
      c_.regs->IR = fdcan::kIrRf0l;  // write 1 to clear
      rx_overruns_.store(rx_overruns_.load(std::memory_order_relaxed) + 1u, std::memory_order_relaxed);
    }
  }

 private:
  [[nodiscard]] bool enter_config() {
    reg_set(c_.regs->CCCR, fdcan::kCccrInit);
    if (!wait_bits(c_.regs->CCCR, fdcan::kCccrInit, fdcan::kCccrInit, fdcan::kConfigPolls)) return false;
    reg_set(c_.regs->CCCR, fdcan::kCccrCce);
    return true;
  }
  [[nodiscard]] bool leave_config() {
    reg_clear(c_.regs->CCCR, fdcan::kCccrInit);  // CCE is cleared by the hardware with INIT
    return wait_bits(c_.regs->CCCR, fdcan::kCccrInit, 0u, fdcan::kConfigPolls);
  }

  Config c_;
  std::uint32_t rx_frames_ = 0;
  std::uint32_t tx_frames_ = 0;
  std::uint32_t tx_dropped_ = 0;
  std::uint32_t index_faults_ = 0;
  std::uint32_t error_frames_ = 0;
  std::atomic<std::uint32_t> rx_overruns_{0};
};

}  // namespace hddservo::stm32
