// The images' persistence end to end on the host: ServoApp over the real FDCAN driver (registers
// and message RAM in host memory) with the write lock attached, and the parameter store of
// stm32_common/drive_store.hpp on the flash driver over the FLASH register fake (flash_fake.hpp),
// for the G474 and the G0B1 flash layout. While locked a SAVE is refused `locked` with the flash
// untouched; unlocked over CAN, WRITE + COMMIT + SAVE are accepted; after a "reset" (a new board,
// app and store over the same flash array) the stored set is active from the first sample and
// STATE which=1 names the slot and generation; LOAD stages it again over a changed set. A slot of another parameter
// table (table hash) boots the defaults with defaults_table_changed; wrong option bytes attach no storage.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "drive/servo_app.hpp"
#include "fakes/fdcan_bus.hpp"
#include "flash_fake.hpp"
#include "params/param_table.hpp"
#include "persist/slot_format.hpp"
#include "protocol/param_frames.hpp"
#include "security/device_key.hpp"
#include "security/unlock.hpp"
#include "security/unlock_frames.hpp"
#include "stm32_common/drive_store.hpp"
#include "stm32_common/fdcan.hpp"
#include "stm32g4/chip.hpp"

// GCC 12 at -O3 reports a dangling pointer to a braced temporary in Drive's constructor (the store's
// Where and the flash Config are copied by value: DriveStore, StmFlash and Fdcan keep copies; ASan
// finds no use after scope in the debug build).
#if defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 12
#pragma GCC diagnostic ignored "-Wdangling-pointer"
#endif

namespace {
namespace s = hddservo::stm32;
namespace f = hddservo::stm32::fdcan;
namespace protocol = hddservo::protocol;
namespace persist = hddservo::persist;
namespace sec = hddservo::security;
using hddservo::hal::CanFrame;
using hddservo::params::ParamId;
using hddservo::params::ParamStatus;

using Store = s::DriveStore<fakes::FlashFakeRegs, fakes::FlashWord>;

using hddservo::test::BusFdcan;
using hddservo::test::FixedAdc;
using hddservo::test::IdleTimer;
using hddservo::test::RecordingDac;

struct StoreBoard {
  using Adc = FixedAdc;
  using Dac = RecordingDac;
  using Can = BusFdcan;
  using Timer = IdleTimer;
  static constexpr bool kWriteLockFitted = true;
  static constexpr std::uint32_t kCaptureWords = 512;
  using Storage = Store::Adapter;  // as stm32::ServoBoard, over the fake controller
  StoreBoard(s::FdcanRegs* regs, std::uint32_t* ram, s::FdcanConfigRegs* config)
      : can({regs, ram, config, hddservo::stm32g4::G474::kCanTiming, true}, regs, ram) {}
  Adc adc;
  Dac dac;
  Can can;
  Timer timer;
};
static_assert(hddservo::hal::Board<StoreBoard>);

struct RamEpochs final : sec::NonceEpochStore {
  std::uint32_t epoch = 0;
  bool load(std::uint32_t& e) override {
    e = epoch;
    return true;
  }
  bool store(std::uint32_t e) override {
    epoch = e;
    return true;
  }
};

constexpr std::uint32_t kDeviceId = 7;

// One power-up of the drive: board, app, lock and store over the flash array `c`.
struct Drive {
  s::FdcanRegs regs{};
  std::array<std::uint32_t, f::kRamWords> ram{};
  s::FdcanConfigRegs config{};
  StoreBoard board{&regs, ram.data(), &config};
  hddservo::drive::ServoApp<StoreBoard> app{board, 1};
  Store store;
  RamEpochs epochs;
  sec::UnlockSession session{sec::build_time_key(), kDeviceId};
  std::uint32_t rx_get = 0;
  std::vector<CanFrame> bus;  // every frame the drive transmitted

  explicit Drive(fakes::FlashController& c)
      : store(Store::Where{c.regs(), c.region(), s::kParamStoreFirstPage, c.layout(), c.ecc_errors()}) {
    board.can.bus = &bus;
  }

  persist::LoadStatus power_up() {
    EXPECT_TRUE(board.can.init());
    const persist::LoadStatus st = store.boot(app);
    EXPECT_TRUE(session.begin(epochs, 12345));
    app.set_write_lock(&session);
    return st;
  }

  // One frame into RX FIFO 0, one pass; the first non-status frame the drive sent back.
  bool exchange(std::uint32_t id, const std::uint8_t* data, std::uint8_t length, CanFrame& answer) {
    std::uint32_t* e = &ram[f::kRxFifo0Word + rx_get * f::kElementWords];
    e[0] = id << f::kStdIdPos;
    e[1] = static_cast<std::uint32_t>(length) << f::kDlcPos;
    e[2] = e[3] = 0;
    for (std::uint32_t i = 0; i < length; ++i) e[2 + i / 4] |= static_cast<std::uint32_t>(data[i]) << (8 * (i % 4));
    regs.RXF0S = 1u | (rx_get << f::kRxf0sGetPos);
    const std::size_t before = bus.size();
    app.service();
    rx_get = (rx_get + 1) % f::kRxElements;
    regs.RXF0S = rx_get << f::kRxf0sGetPos;
    for (std::size_t i = before; i < bus.size(); ++i) {
      const CanFrame& fr = bus[i];
      if (fr.id == protocol::frame_id(protocol::kHeartbeatBase, 1) ||
          fr.id == protocol::frame_id(protocol::kFaultBase, 1))
        continue;
      answer = fr;
      return true;
    }
    return false;
  }
  protocol::ParamResponse request(protocol::ParamCommand c, std::uint8_t seq, std::uint8_t arg0 = 0,
                                  std::int32_t value = 0) {
    protocol::ParamRequest q;
    q.command = c;
    q.seq = seq;
    q.arg0 = arg0;
    q.value = value;
    std::uint8_t data[8] = {};
    const std::uint8_t n = protocol::encode(q, data);
    CanFrame a;
    protocol::ParamResponse r;
    r.status = ParamStatus::malformed;
    EXPECT_TRUE(exchange(protocol::frame_id(protocol::kParamRequestBase, 1), data, n, a));
    EXPECT_EQ(a.id, protocol::frame_id(protocol::kParamResponseBase, 1));
    EXPECT_EQ(protocol::decode(a.data.data(), a.length, r), protocol::DecodeError::none);
    EXPECT_EQ(r.seq, seq);
    return r;
  }
  bool unlock_over_can() {
    std::uint8_t q[8] = {};
    const std::uint8_t n = sec::encode(sec::SecurityRequest{sec::SecurityCommand::challenge_request, 1}, q);
    CanFrame a;
    if (!exchange(protocol::frame_id(sec::kSecurityRequestBase, 1), q, n, a) ||
        a.id != protocol::frame_id(sec::kChallengeBase, 1))
      return false;
    sec::Challenge ch;
    if (sec::decode_challenge(a.data.data(), a.length, ch) != protocol::DecodeError::none) return false;
    std::uint8_t resp[8] = {};
    sec::encode_response(sec::unlock_response(sec::build_time_key(), ch, kDeviceId, sec::Purpose::configure), resp);
    if (!exchange(protocol::frame_id(sec::kUnlockResponseBase, 1), resp, sec::kUnlockResponseLength, a)) return false;
    sec::SecurityAck ack;
    return sec::decode(a.data.data(), a.length, ack) == protocol::DecodeError::none && ack.status == ParamStatus::ok &&
           ack.detail == sec::UnlockResult::ok;
  }
};

struct Chip {
  const char* name;
  s::FlashBankLayout layout;
};
constexpr Chip kChips[] = {{"G474", s::kG4FlashBanks}, {"G0B1", s::kG0FlashBanks}};
constexpr auto kLambda = static_cast<std::uint8_t>(ParamId::nn_lambda);
constexpr std::int32_t kLambda600 = 600 << 16;

TEST(ImageStorageOverCan, LockedSaveRefusedUnlockedSaveSurvivesAReset) {
  for (const Chip& chip : kChips) {
    SCOPED_TRACE(chip.name);
    fakes::FlashController c(chip.layout, s::kParamStoreFirstPage, s::kParamStorePages);
    {
      auto d = std::make_unique<Drive>(c);
      EXPECT_EQ(d->power_up(), persist::LoadStatus::defaults_no_valid_slot) << "a new chip: both slots erased";
      d->app.on_sample_interrupt();
      const hddservo::params::ParamSet before = d->app.loop().params();
      const std::uint32_t generation = d->app.loop().generation();
      protocol::ParamResponse r = d->request(protocol::ParamCommand::state, 1, protocol::kStateBoot);
      EXPECT_EQ(r.arg, static_cast<std::uint8_t>(persist::LoadStatus::defaults_no_valid_slot));
      // Locked: every gated request refused, the flash not touched, the active set unchanged.
      const std::uint64_t steps = c.steps();
      std::uint8_t seq = 10;
      for (protocol::ParamCommand cmd :
           {protocol::ParamCommand::write, protocol::ParamCommand::commit, protocol::ParamCommand::mode,
            protocol::ParamCommand::save, protocol::ParamCommand::load, protocol::ParamCommand::defaults}) {
        r = d->request(cmd, ++seq, cmd == protocol::ParamCommand::write ? kLambda : 0,
                       cmd == protocol::ParamCommand::write ? kLambda600 : 0);
        EXPECT_EQ(r.status, ParamStatus::locked) << static_cast<int>(cmd);
      }
      d->app.on_sample_interrupt();
      EXPECT_EQ(c.steps(), steps) << "a refused SAVE erased or programmed something";
      EXPECT_EQ(d->app.loop().params(), before);
      EXPECT_EQ(d->app.loop().generation(), generation);
      // Unlocked over CAN: WRITE, COMMIT, SAVE accepted.
      ASSERT_TRUE(d->unlock_over_can());
      EXPECT_EQ(d->request(protocol::ParamCommand::write, 30, kLambda, kLambda600).status, ParamStatus::ok);
      EXPECT_EQ(d->request(protocol::ParamCommand::commit, 31).status, ParamStatus::ok);
      d->app.on_sample_interrupt();
      EXPECT_EQ(d->app.loop().params().get<ParamId::nn_lambda>(), kLambda600);
      r = d->request(protocol::ParamCommand::save, 32);
      EXPECT_EQ(r.status, ParamStatus::ok);
      EXPECT_EQ(r.arg, static_cast<std::uint8_t>(persist::Slot::a));
      EXPECT_EQ(r.data, 1u) << "generation 1";
      EXPECT_EQ(c.steps() - steps, 1u + persist::kSlotWords) << "one page erase + the slot's double words";
    }
    // The reset: a new drive over the same flash array.
    c.reboot();
    auto d = std::make_unique<Drive>(c);
    EXPECT_EQ(d->power_up(), persist::LoadStatus::loaded_slot_a);
    EXPECT_EQ(d->store.boot_generation(), 1u);
    EXPECT_EQ(d->app.loop().params().get<ParamId::nn_lambda>(), kLambda600) << "staged for the first sample";
    d->app.on_sample_interrupt();
    EXPECT_EQ(d->app.loop().last().generation, d->app.loop().generation()) << "the first sample ran with it";
    EXPECT_EQ(d->app.loop().params().get<ParamId::nn_lambda>(), kLambda600);
    const protocol::ParamResponse r = d->request(protocol::ParamCommand::state, 40, protocol::kStateBoot);
    EXPECT_EQ(r.arg, static_cast<std::uint8_t>(persist::LoadStatus::loaded_slot_a));
    EXPECT_EQ(r.data, 1u);
    const protocol::ParamResponse g = d->request(protocol::ParamCommand::state, 41, protocol::kStateGeneral);
    EXPECT_NE(g.arg & protocol::kStateStorage, 0u) << "STATE says storage is fitted";
    // LOAD stages the stored set over a changed one; COMMIT applies it at a sample boundary.
    ASSERT_TRUE(d->unlock_over_can());
    EXPECT_EQ(d->request(protocol::ParamCommand::write, 42, kLambda, 900 << 16).status, ParamStatus::ok);
    EXPECT_EQ(d->request(protocol::ParamCommand::commit, 43).status, ParamStatus::ok);
    d->app.on_sample_interrupt();
    ASSERT_EQ(d->app.loop().params().get<ParamId::nn_lambda>(), 900 << 16);
    const protocol::ParamResponse l = d->request(protocol::ParamCommand::load, 44);
    EXPECT_EQ(l.status, ParamStatus::ok);
    EXPECT_EQ(l.arg, static_cast<std::uint8_t>(persist::LoadStatus::loaded_slot_a));
    EXPECT_EQ(d->app.params().staged().get<ParamId::nn_lambda>(), kLambda600) << "LOAD stages";
    EXPECT_EQ(d->app.loop().params().get<ParamId::nn_lambda>(), 900 << 16) << "and does not apply";
    EXPECT_EQ(d->request(protocol::ParamCommand::commit, 45).status, ParamStatus::ok);
    d->app.on_sample_interrupt();
    EXPECT_EQ(d->app.loop().params().get<ParamId::nn_lambda>(), kLambda600);
  }
}

// A slot of a firmware with another parameter table: complete, CRC-valid, its table hash differs.
TEST(ImageStorageOverCan, ASlotOfAnotherTableBootsTheDefaultsAndSaysWhy) {
  for (const Chip& chip : kChips) {
    SCOPED_TRACE(chip.name);
    fakes::FlashController c(chip.layout, s::kParamStoreFirstPage, s::kParamStorePages);
    {
      hddservo::params::ParamSet other = hddservo::params::default_params();
      other.set<ParamId::nn_lambda>(kLambda600);
      persist::SlotImage img = persist::encode_slot(other, 5);
      persist::SlotHeader h = persist::SlotHeader::from_words(img.words[0], img.words[1]);
      h.table_hash ^= 0x00010000u;
      img.words[1] = h.word1();
      persist::Crc32 crc;
      for (std::uint32_t i = 0; i + 1 < persist::kSlotWords; ++i) crc.add_word(img.words[i]);
      img.words[persist::kSlotWords - 1] = persist::commit_word(crc.value());
      Store::Flash flash(c.config(s::kParamStoreFirstPage, s::kParamStorePages));
      ASSERT_EQ(flash.program(0, img.words, persist::kSlotWords), hddservo::hal::FlashStatus::ok);
    }
    auto d = std::make_unique<Drive>(c);
    EXPECT_EQ(d->power_up(), persist::LoadStatus::defaults_table_changed);
    EXPECT_EQ(d->store.boot_slot_state(persist::Slot::a), persist::SlotState::foreign);
    d->app.on_sample_interrupt();
    EXPECT_EQ(d->app.loop().params(), hddservo::params::default_params());
    const protocol::ParamResponse r = d->request(protocol::ParamCommand::state, 1, protocol::kStateBoot);
    EXPECT_EQ(r.arg, static_cast<std::uint8_t>(persist::LoadStatus::defaults_table_changed));
    // A SAVE still works, into the other slot: the foreign one is kept until the next save.
    ASSERT_TRUE(d->unlock_over_can());
    const protocol::ParamResponse sv = d->request(protocol::ParamCommand::save, 2);
    EXPECT_EQ(sv.status, ParamStatus::ok);
    EXPECT_EQ(sv.arg, static_cast<std::uint8_t>(persist::Slot::b));
    EXPECT_EQ(sv.data, 6u) << "generation: the newest complete slot's + 1";
  }
}

TEST(ImageStorageOverCan, OptionBytesOfAnotherFlashMapAttachNoStorage) {
  for (const Chip& chip : kChips) {
    SCOPED_TRACE(chip.name);
    fakes::FlashController c(chip.layout, s::kParamStoreFirstPage, s::kParamStorePages);
    c.set_optr(0);  // G474 DBANK = 0 (one bank of 4 KiB pages); G0B1 single bank / banks swapped
    auto d = std::make_unique<Drive>(c);
    EXPECT_EQ(d->power_up(), persist::LoadStatus::defaults_flash_error);
    ASSERT_TRUE(d->unlock_over_can());
    const protocol::ParamResponse r = d->request(protocol::ParamCommand::save, 1);
    EXPECT_EQ(r.status, ParamStatus::wrong_state);
    EXPECT_EQ(r.arg, protocol::kNoStorage);
    EXPECT_EQ(c.steps(), 0u);
  }
}

}  // namespace
