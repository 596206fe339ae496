// The interrupt split of the firmware images on the emulated core: ServoApp::on_sample_interrupt()
// runs in SysTick_Handler (QEMU has no TIM6; SysTick preempts thread mode like the sample interrupt
// does), ServoApp::service() in the main loop, CAN through the real FDCAN driver (stm32_common/
// fdcan.hpp) over a register block and message RAM in RAM (QEMU has no FDCAN either): this
// program plays the controller's hardware side between passes - it places a request frame in RX
// FIFO 0, waits for the driver's acknowledge and the TX request, decodes the response and moves
// the FIFO indices on. Checks GET_INFO, WRITE + COMMIT (derived in the background, swapped in by
// a sample interrupt), READ of the new active value, a refused write, a malformed frame, and that
// samples and heartbeats kept running throughout (1200+ samples). The board fits the write lock as
// the images do (the session's epoch and failure count in app::FlashLockStore over a RAM flash that
// follows the part's rules): while locked every WRITE, COMMIT, MODE and SAVE is refused with the
// active set unchanged; the challenge-response unlock over CAN then opens them.
// Persistence as on the images: the board's storage is stm32_common/drive_store.hpp (the two-slot
// store on the StmFlash driver, the G474 layout on the M4, the G0B1 layout on the M0+). QEMU's
// mps2-an386 and microbit have no STM32 FLASH controller, so the driver runs over registers that
// act like one (SoftFlashRegs below: key sequence, PER + STRT erases the selected bank-2 page and
// keeps BSY set for a while, PG writes program) whose array lives in a .noinit RAM section: the
// emulated reset (AIRCR SYSRESETREQ) reloads the image and zeroes .bss but keeps it, as a reset
// keeps flash. Phase 0 boots with both slots erased (defaults), SAVEs the committed set while the
// sample interrupt keeps running, then resets the emulated MCU; phase 1 boots from the stored slot
// (active from the first sample, STATE which=1 names slot and generation). The line with
// " failures=N" is printed once, at the end of phase 1, and counts the failures of both phases.
#include <cstdint>

#include "app/flash_lock_store.hpp"
#include "cortex_m/console.hpp"
#include "drive/servo_app.hpp"
#include "hal/flash.hpp"
#include "security/device_key.hpp"
#include "security/unlock.hpp"
#include "security/unlock_frames.hpp"
#include "params/param_table.hpp"
#include "protocol/param_frames.hpp"
#include "stm32_common/drive_store.hpp"
#include "stm32_common/fdcan.hpp"
#include "stm32_common/flash.hpp"

namespace {
namespace s = hddservo::stm32;
namespace f = hddservo::stm32::fdcan;
namespace protocol = hddservo::protocol;
using hddservo::params::ParamId;
using hddservo::params::ParamStatus;

struct PlantAdc {  // a still head: mid-scale counts
  hddservo::hal::AdcSample read() { return {}; }
};
struct RecordingDac {
  std::int16_t code = 0;
  void write(std::int16_t c) { code = c; }
  void write_zero() { code = 0; }
  std::int16_t last() const { return code; }
};
struct IdleTimer {
  static constexpr std::uint32_t kPeriod_ns = 100000;
  void start() {}
  void stop() {}
};

s::FdcanRegs regs;
volatile std::uint32_t message_ram[f::kRamWords];
s::FdcanConfigRegs can_config;

// Two pages of RAM with the flash's rules (erase to 1s, double words programmed once).
struct RamFlash {
  static constexpr std::uint32_t kPage = 256;
  std::uint64_t words[2 * kPage / 8];
  RamFlash() {
    for (auto& w : words) w = hddservo::hal::kErasedWord;
  }
  std::uint32_t page_size() const { return kPage; }
  std::uint32_t page_count() const { return 2; }
  hddservo::hal::FlashStatus erase(std::uint32_t page) {
    if (page >= 2) return hddservo::hal::FlashStatus::out_of_range;
    for (std::uint32_t i = 0; i < kPage / 8; ++i) words[page * kPage / 8 + i] = hddservo::hal::kErasedWord;
    return hddservo::hal::FlashStatus::ok;
  }
  hddservo::hal::FlashStatus program(std::uint32_t offset, const std::uint64_t* in, std::size_t n) {
    if (offset % 8 != 0) return hddservo::hal::FlashStatus::unaligned;
    if (offset / 8 + n > 2 * kPage / 8) return hddservo::hal::FlashStatus::out_of_range;
    for (std::size_t i = 0; i < n; ++i) {
      if (words[offset / 8 + i] != hddservo::hal::kErasedWord) return hddservo::hal::FlashStatus::not_erased;
      words[offset / 8 + i] = in[i];
    }
    return hddservo::hal::FlashStatus::ok;
  }
  hddservo::hal::FlashStatus read(std::uint32_t offset, std::uint64_t* out, std::size_t n) const {
    if (offset % 8 != 0) return hddservo::hal::FlashStatus::unaligned;
    if (offset / 8 + n > 2 * kPage / 8) return hddservo::hal::FlashStatus::out_of_range;
    for (std::size_t i = 0; i < n; ++i) out[i] = words[offset / 8 + i];
    return hddservo::hal::FlashStatus::ok;
  }
};
static_assert(hddservo::hal::Flash<RamFlash>);

// --- the flash: a soft FLASH controller over a .noinit array (see the top of the file) ---------
namespace fb = hddservo::stm32::flash_bits;
#if defined(__ARM_ARCH_6M__)
constexpr s::FlashBankLayout kLayout = s::kG0FlashBanks;  // the M0+ image's part
#else
constexpr s::FlashBankLayout kLayout = s::kG4FlashBanks;
#endif
constexpr std::uint32_t kPageWords = 2048 / 4;
constexpr std::uint32_t kKeptWords = 64;  // per page: a slot is 2 * persist::kSlotWords words
static_assert(2 * hddservo::persist::kSlotWords <= kKeptWords);
constexpr std::uint32_t kMagic = 0x50455253u;
constexpr std::uint32_t kEraseBusyReads = 40000;  // BSY after an erase: the background waits, samples go on

struct Kept {  // survives the emulated reset
  std::uint32_t magic;
  std::uint32_t phase;
  std::uint32_t failures;
  std::uint32_t words[2][kKeptWords];  // the first words of bank-2 pages 123 and 124
};
[[gnu::section(".noinit")]] Kept kept;

struct SoftFlash {
  std::uint32_t cr = fb::kCrLock;
  std::uint32_t busy_reads = 0;
  int keys = 0;
  std::uint32_t outside_writes = 0;  // a write past the kept words: the test's model is too small
  std::uint32_t erases = 0;
  std::uint32_t programs = 0;
} soft;

// One object per 32-bit word of the two pages; its position is the word's index.
struct SoftWord {
  SoftWord& operator=(std::uint32_t v);
  operator std::uint32_t() const;
};
SoftWord soft_region[2 * kPageWords];
std::uint32_t* kept_word(const SoftWord* w) {
  const auto i = static_cast<std::uint32_t>(w - soft_region);
  return i % kPageWords < kKeptWords ? &kept.words[i / kPageWords][i % kPageWords] : nullptr;
}
SoftWord& SoftWord::operator=(std::uint32_t v) {
  std::uint32_t* k = kept_word(this);
  if ((soft.cr & fb::kCrPg) == 0u || k == nullptr) {
    ++soft.outside_writes;
  } else {
    *k = v;
    soft.programs += static_cast<std::uint32_t>((this - soft_region) % 2);  // the high word starts it
  }
  return *this;
}
SoftWord::operator std::uint32_t() const {
  const std::uint32_t* k = kept_word(this);
  return k != nullptr ? *k : 0xFFFFFFFFu;
}
struct SoftKey {
  SoftKey& operator=(std::uint32_t v) {
    soft.keys = (soft.keys == 0 && v == fb::kKey1) ? 1 : (soft.keys == 1 && v == fb::kKey2) ? 2 : -1;
    if (soft.keys == 2) soft.cr &= ~fb::kCrLock;
    return *this;
  }
  operator std::uint32_t() const { return 0; }
};
struct SoftSr {
  SoftSr& operator=(std::uint32_t) { return *this; }
  operator std::uint32_t() const {
    if (soft.busy_reads == 0) return 0;
    --soft.busy_reads;
    return kLayout.busy;
  }
};
struct SoftCr {
  SoftCr& operator=(std::uint32_t v) {
    if ((soft.cr & fb::kCrLock) != 0u) return *this;
    soft.cr = v & ~fb::kCrStrt;
    if ((v & fb::kCrLock) != 0u) soft.keys = 0;
    if ((v & fb::kCrStrt) != 0u && (v & fb::kCrPer) != 0u && (v & kLayout.bker) != 0u) {
      const std::uint32_t page =
          ((v >> fb::kCrPnbPos) & kLayout.pnb_mask) - kLayout.bank2_first_pnb - s::kParamStoreFirstPage;
      if (page < 2) {
        for (std::uint32_t& w : kept.words[page]) w = 0xFFFFFFFFu;
        ++soft.erases;
        soft.busy_reads = kEraseBusyReads;
      }
    }
    return *this;
  }
  operator std::uint32_t() const { return soft.cr; }
};
constexpr std::uint32_t kAcr = kLayout.data_cache ? fb::kAcrDcen : 0u;  // the G474 runs its data cache
struct SoftFlashRegs {
  std::uint32_t ACR = kAcr;
  SoftKey KEYR;
  SoftSr SR;
  SoftCr CR;
  std::uint32_t ECCR = 0, ECC2R = 0;
  std::uint32_t OPTR = kLayout.optr_required;
} soft_regs;
using Store = s::DriveStore<SoftFlashRegs, SoftWord>;

struct RamBoard {
  using Adc = PlantAdc;
  using Dac = RecordingDac;
  using Can = s::Fdcan;
  using Timer = IdleTimer;
  static constexpr std::uint32_t kCaptureWords = 512;  // as the images (stm32_common/board.hpp)
  static constexpr bool kWriteLockFitted = true;       // as the images (not a bench build)
  using Storage = Store::Adapter;                      // as the images, over the soft controller
  Adc adc;
  Dac dac;
  Can can{{&regs, message_ram, &can_config, s::FdcanTiming{}, true}};
  Timer timer;
};

RamBoard board;
hddservo::drive::ServoApp<RamBoard> app{board, 1};
Store store{{&soft_regs, soft_region, s::kParamStoreFirstPage, kLayout, nullptr}};
RamFlash lock_flash;
hddservo::app::FlashLockStore<RamFlash> lock_store{lock_flash, 0};
constexpr std::uint32_t kDeviceId = 1;
hddservo::security::UnlockSession session{hddservo::security::build_time_key(), kDeviceId};
hddservo::params::ParamSet before_locked;  // static: main's frame stays small (the 2 KiB stack budget)
std::uint32_t rx_get = 0, tx_put = 0;
int failures = 0;

void check(bool ok, const char* what) {
  if (!ok) {
    cortex_m::console().str("FAIL ").str(what).nl();
    ++failures;
  }
}

// One frame through RX FIFO 0 and the first answer (not HEARTBEAT / FAULT) back out of the TX
// FIFO; false if none came.
bool exchange_frame(std::uint32_t id, const std::uint8_t* data, std::uint8_t length, hddservo::hal::CanFrame& answer) {
  volatile std::uint32_t* e = message_ram + f::kRxFifo0Word + rx_get * f::kElementWords;
  e[0] = id << f::kStdIdPos;
  e[1] = static_cast<std::uint32_t>(length) << f::kDlcPos;
  for (std::uint32_t w = 0; w < 2; ++w) {
    std::uint32_t word = 0;
    for (std::uint32_t b = 0; b < 4; ++b) word |= static_cast<std::uint32_t>(data[4 * w + b]) << (8 * b);
    e[2 + w] = word;
  }
  regs.TXFQS = tx_put << f::kTxfqsPutPos;
  regs.TXBAR = 0;
  regs.RXF0A = 0xFFu;
  regs.RXF0S = 1u | (rx_get << f::kRxf0sGetPos);
  for (int pass = 0; pass < 100 && regs.TXBAR == 0u; ++pass) {
    app.service();
    if (regs.RXF0A == rx_get) regs.RXF0S = 0;                // acknowledged: the FIFO is empty again
    if (regs.TXBAR != 0u && regs.TXBAR != (1u << tx_put)) {  // a status frame: it went out
      tx_put = (tx_put + 1) % f::kTxElements;
      regs.TXFQS = tx_put << f::kTxfqsPutPos;
      regs.TXBAR = 0;
    }
    if (regs.TXBAR != 0u) {
      const volatile std::uint32_t* t = message_ram + f::kTxBufferWord + tx_put * f::kElementWords;
      // The id and length in place (no CanFrame temporary: the 2 KiB stack budget of the M0+).
      answer.extended = false;
      answer.fd = false;
      answer.id = (t[0] >> f::kStdIdPos) & 0x7FFu;
      answer.length = static_cast<std::uint8_t>((t[1] >> f::kDlcPos) & 0xFu);
      if (answer.id == protocol::frame_id(protocol::kHeartbeatBase, 1) ||
          answer.id == protocol::frame_id(protocol::kFaultBase, 1)) {
        tx_put = (tx_put + 1) % f::kTxElements;
        regs.TXFQS = tx_put << f::kTxfqsPutPos;
        regs.TXBAR = 0;
        continue;
      }
      for (std::uint32_t i = 0; i < 8; ++i) answer.data[i] = static_cast<std::uint8_t>(t[2 + i / 4] >> (8 * (i % 4)));
      tx_put = (tx_put + 1) % f::kTxElements;
      rx_get = (rx_get + 1) % f::kRxElements;
      return true;
    }
  }
  return false;
}

// One parameter request and its response (buffers static: the 2 KiB stack budget).
hddservo::hal::CanFrame answer_frame;
std::uint8_t request_bytes[8];
bool exchange(const protocol::ParamRequest& q, protocol::ParamResponse& r, std::uint8_t raw_command = 0) {
  std::uint8_t* data = request_bytes;
  for (std::uint32_t i = 0; i < 8; ++i) data[i] = 0;
  const std::uint8_t length = protocol::encode(q, data);
  if (raw_command != 0) data[0] = raw_command;
  hddservo::hal::CanFrame& a = answer_frame;
  if (!exchange_frame(protocol::frame_id(protocol::kParamRequestBase, 1), data, length, a)) return false;
  return a.id == protocol::frame_id(protocol::kParamResponseBase, 1) &&
         protocol::decode(a.data.data(), a.length, r) == protocol::DecodeError::none;
}

// The host's unlock over CAN: CHALLENGE_REQUEST -> CHALLENGE, UNLOCK_RESPONSE -> ACK ok.
bool unlock_over_can() {
  namespace sec = hddservo::security;
  std::uint8_t q[8] = {};
  const std::uint8_t n = sec::encode(sec::SecurityRequest{sec::SecurityCommand::challenge_request, 1}, q);
  hddservo::hal::CanFrame& a = answer_frame;
  if (!exchange_frame(protocol::frame_id(sec::kSecurityRequestBase, 1), q, n, a) ||
      a.id != protocol::frame_id(sec::kChallengeBase, 1))
    return false;
  sec::Challenge c;
  if (sec::decode_challenge(a.data.data(), a.length, c) != protocol::DecodeError::none) return false;
  const sec::Tag tag = sec::unlock_response(sec::build_time_key(), c, kDeviceId, sec::Purpose::configure);
  std::uint8_t resp[8] = {};
  sec::encode_response(tag, resp);
  if (!exchange_frame(protocol::frame_id(sec::kUnlockResponseBase, 1), resp, sec::kUnlockResponseLength, a))
    return false;
  sec::SecurityAck ack;
  return a.id == protocol::frame_id(sec::kSecurityAckBase, 1) &&
         sec::decode(a.data.data(), a.length, ack) == protocol::DecodeError::none && ack.status == ParamStatus::ok &&
         ack.detail == sec::UnlockResult::ok;
}

// The background loop for n more samples (heartbeats go out; the sample interrupt preempts it).
void run_samples(std::uint32_t n) {
  const std::uint32_t until = app.samples() + n;
  while (static_cast<std::int32_t>(app.samples() - until) < 0) app.service();
}

protocol::ParamRequest request(protocol::ParamCommand c, std::uint8_t seq, std::uint8_t arg0 = 0, std::uint8_t arg1 = 0,
                               std::int32_t value = 0) {
  protocol::ParamRequest q;
  q.command = c;
  q.seq = seq;
  q.arg0 = arg0;
  q.arg1 = arg1;
  q.value = value;
  return q;
}

volatile std::uint32_t* const kSystCsr = reinterpret_cast<volatile std::uint32_t*>(0xE000E010u);
volatile std::uint32_t* const kSystRvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E014u);
volatile std::uint32_t* const kSystCvr = reinterpret_cast<volatile std::uint32_t*>(0xE000E018u);
volatile std::uint32_t* const kAircr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED0Cu);

void start_sample_interrupt() {
  // The "sample interrupt": every 200000 CPU clocks, run under -icount shift=10 (25.6 clocks per
  // instruction on mps2-an386, 16.4 on the microbit): 7800 / 12200 instructions per period.
  *kSystRvr = 200000u - 1u;
  *kSystCvr = 0u;
  *kSystCsr = 7u;  // enable, interrupt, CPU clock
}

bool slots_erased() {
  for (const auto& page : kept.words)
    for (std::uint32_t w : page)
      if (w != 0xFFFFFFFFu) return false;
  return true;
}

constexpr auto kLambda = static_cast<std::uint8_t>(ParamId::nn_lambda);

// Phase 0: the write lock and the parameter service (as before), then a SAVE of the committed
// set while the sample interrupt runs; the caller resets the emulated MCU.
void phase0(hddservo::persist::LoadStatus boot) {
  check(boot == hddservo::persist::LoadStatus::defaults_no_valid_slot, "first boot: both slots erased, defaults");
  protocol::ParamResponse r;
  check(exchange(request(protocol::ParamCommand::get_info, 1), r) && r.seq == 1 && r.status == ParamStatus::ok &&
            r.arg == hddservo::params::kParamCount,
        "GET_INFO");
  const std::uint32_t generation = r.data;
  // Locked (as every image boots): each gated request is refused, the active set unchanged.
  check(lock_store.mount() && session.begin(lock_store.epochs(), 0) &&
            session.attach_failure_store(lock_store.failures(), 0),
        "the write lock's flash store and session");
  app.set_write_lock(&session);
  before_locked = app.loop().params();
  std::uint8_t seq = 100;
  for (protocol::ParamCommand c :
       {protocol::ParamCommand::write, protocol::ParamCommand::commit, protocol::ParamCommand::mode,
        protocol::ParamCommand::save, protocol::ParamCommand::rollback, protocol::ParamCommand::defaults}) {
    ++seq;
    check(exchange(request(c, seq, c == protocol::ParamCommand::write ? kLambda : 0, 0,
                           c == protocol::ParamCommand::write ? 600 << 16 : 0),
                   r) &&
              r.seq == seq && r.status == ParamStatus::locked,
          "a gated request refused while locked");
  }
  run_samples(20);
  check(app.loop().params() == before_locked && app.loop().generation() == generation,
        "the active set unchanged while locked");
  check(slots_erased() && soft.erases == 0 && soft.programs == 0, "the refused SAVE left the flash untouched");
  check(unlock_over_can(), "unlock over CAN (challenge, response, ACK ok)");
  run_samples(300);
  check(exchange(request(protocol::ParamCommand::write, 2, kLambda, 0, 600 << 16), r) && r.status == ParamStatus::ok,
        "WRITE nn_lambda 600");
  run_samples(300);
  check(exchange(request(protocol::ParamCommand::commit, 3), r) && r.status == ParamStatus::ok, "COMMIT");
  for (std::uint32_t i = 0; i < 50000000u && app.loop().generation() == generation; ++i) {
    __asm volatile("" ::: "memory");
  }
  check(app.loop().generation() == generation + 1, "the commit swapped in by a sample interrupt");
  run_samples(2);
  check(app.loop().last().generation == generation + 1, "samples run with the committed set");
  check(exchange(request(protocol::ParamCommand::read, 4, kLambda, 0), r) && r.status == ParamStatus::ok &&
            r.data == static_cast<std::uint32_t>(600 << 16),
        "READ active nn_lambda");
  run_samples(600);
  check(exchange(request(protocol::ParamCommand::write, 5, kLambda, 0, 30000 << 16), r) && r.status != ParamStatus::ok,
        "WRITE out of range refused");
  check(exchange(request(protocol::ParamCommand::get_info, 6), r, 0x55) && r.status == ParamStatus::malformed &&
            r.command == protocol::kUnknownCommandResponse,
        "unknown command answered as malformed");
  // SAVE while the loop runs: the background waits on the erase's BSY, the sample interrupt
  // preempts that wait (nothing in the save masks it).
  const std::uint32_t samples_before = app.samples();
  check(exchange(request(protocol::ParamCommand::save, 7), r) && r.status == ParamStatus::ok &&
            r.arg == static_cast<std::uint8_t>(hddservo::persist::Slot::a) && r.data == 1u,
        "SAVE accepted: slot A, generation 1");
  const std::uint32_t samples_during = app.samples() - samples_before;
  check(soft.erases == 1 && soft.programs == hddservo::persist::kSlotWords && soft.outside_writes == 0,
        "the SAVE: one page erase, one program per slot double word");
  check(samples_during >= 5, "samples kept running during the SAVE");
  check(soft_regs.ACR == kAcr, "FLASH_ACR as before the SAVE (the data cache back on)");
  *kSystCsr = 0u;
  const hddservo::drive::ServiceCounters& c = app.service_counters();
  cortex_m::console()
      .str("servo_service phase 0: requests=")
      .udec(c.param_requests)
      .str(" heartbeats=")
      .udec(c.heartbeats)
      .str(" samples=")
      .udec(app.samples())
      .str(" samples_during_save=")
      .udec(samples_during)
      .str(" generation=")
      .udec(app.loop().generation())
      .str(" rx_frames=")
      .udec(board.can.counters().rx_frames)
      .nl();
  check(c.param_requests == 13 && c.security_requests == 2 && board.can.counters().rx_frames == 15,
        "thirteen parameter requests and two security frames taken, each answered");
  check(app.samples() >= 1200 && c.heartbeats >= 2, "the background kept running under the sample interrupt");
}

// Phase 1, after the reset: the stored set is the active one from the first sample.
void phase1(hddservo::persist::LoadStatus boot) {
  check(boot == hddservo::persist::LoadStatus::loaded_slot_a && store.boot_generation() == 1u,
        "after the reset: booted from slot A, generation 1");
  check(app.loop().params().get<ParamId::nn_lambda>() == (600 << 16), "the stored set staged before the first sample");
  start_sample_interrupt();
  run_samples(50);
  protocol::ParamResponse r;
  check(exchange(request(protocol::ParamCommand::read, 1, kLambda, 0), r) && r.status == ParamStatus::ok &&
            r.data == static_cast<std::uint32_t>(600 << 16),
        "READ active nn_lambda: the saved value");
  check(app.loop().last().generation == app.loop().generation() && app.loop().generation() >= 1u,
        "samples run with the stored set");
  check(exchange(request(protocol::ParamCommand::state, 2, protocol::kStateBoot), r) && r.status == ParamStatus::ok &&
            r.arg == static_cast<std::uint8_t>(hddservo::persist::LoadStatus::loaded_slot_a) && r.data == 1u,
        "STATE boot: loaded slot A, generation 1");
  *kSystCsr = 0u;
}
}  // namespace

extern "C" void SysTick_Handler() { app.on_sample_interrupt(); }

int main() {
  auto& out = cortex_m::console();
  if (kept.magic != kMagic) {  // power-on: the flash as a new chip has it
    for (auto& page : kept.words)
      for (std::uint32_t& w : page) w = 0xFFFFFFFFu;
    kept.phase = 0;
    kept.failures = 0;
    kept.magic = kMagic;
  }
  check(board.can.init(), "FDCAN init");
  const hddservo::persist::LoadStatus boot = store.boot(app);  // before the first sample, as the images
  if (kept.phase == 0) {
    start_sample_interrupt();
    phase0(boot);
    out.str("servo_service phase 0 done, ").dec(failures).str(" failing; resetting the MCU").nl();
    kept.failures = static_cast<std::uint32_t>(failures);
    kept.phase = 1;
    __asm volatile("dsb 0xF" ::: "memory");
    *kAircr = 0x05FA0004u;  // VECTKEY | SYSRESETREQ
    for (;;) {
    }
  }
  phase1(boot);
  failures += static_cast<int>(kept.failures);
  kept.magic = 0;  // the next run starts from an erased flash again
  out.str("servo_service phase 1: booted from slot A generation ")
      .udec(store.boot_generation())
      .str(" samples=")
      .udec(app.samples())
      .str(" failures=")
      .dec(failures)
      .nl();
  return failures == 0 ? 0 : 1;
}
