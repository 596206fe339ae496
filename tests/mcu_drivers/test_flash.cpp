// The STM32 flash driver (stm32_common/flash.hpp) against a register fake that acts like the
// controller: the key sequence unlocks CR, PER + STRT erases the page PNB selects (bank 2 via
// BKER), SR error bits are scripted. Then the write lock's flash store on this driver.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "app/flash_lock_store.hpp"
#include "stm32_common/flash.hpp"

namespace {
namespace s = hddservo::stm32;
namespace hal = hddservo::hal;
namespace fb = hddservo::stm32::flash_bits;

constexpr std::uint32_t kPages = 3;
constexpr std::uint32_t kFirstPage = 120;  // of bank 2

struct FakeController {
  std::vector<std::uint32_t> mem = std::vector<std::uint32_t>(kPages * 512, 0xFFFFFFFFu);
  s::FlashBankLayout layout;
  std::uint32_t cr = fb::kCrLock;
  std::uint32_t sr = 0;
  int keys_seen = 0;
  bool stuck_busy = false;
  std::uint32_t inject_error = 0;  // SR bits set by the next operation
  std::vector<std::uint32_t> cr_writes;
  std::vector<std::uint32_t> erased_pnb;
};

struct KeyReg {
  FakeController* c;
  KeyReg& operator=(std::uint32_t v) {
    c->keys_seen = (c->keys_seen == 0 && v == fb::kKey1) ? 1 : (c->keys_seen == 1 && v == fb::kKey2) ? 2 : -1;
    if (c->keys_seen == 2) c->cr &= ~fb::kCrLock;
    return *this;
  }
  operator std::uint32_t() const { return 0; }
};
struct SrReg {
  FakeController* c;
  SrReg& operator=(std::uint32_t v) {
    c->sr &= ~(v & fb::kSrErrors);  // write 1 to clear
    return *this;
  }
  operator std::uint32_t() const { return c->sr | (c->stuck_busy ? c->layout.busy : 0u); }
};
struct CrReg {
  FakeController* c;
  CrReg& operator=(std::uint32_t v) {
    if ((c->cr & fb::kCrLock) != 0u) return *this;  // locked: writes ignored
    c->cr_writes.push_back(v);
    c->cr = v & ~fb::kCrStrt;
    if ((v & fb::kCrLock) != 0u) c->keys_seen = 0;  // locked again: the next unlock needs both keys
    if ((v & fb::kCrStrt) != 0u && (v & fb::kCrPer) != 0u) {
      const std::uint32_t pnb = (v >> fb::kCrPnbPos) & c->layout.pnb_mask;
      c->erased_pnb.push_back(pnb);
      if ((v & c->layout.bker) != 0u) {
        const std::uint32_t page = pnb - c->layout.bank2_first_pnb - kFirstPage;
        if (page < kPages)
          for (std::uint32_t i = 0; i < 512; ++i) c->mem[page * 512 + i] = 0xFFFFFFFFu;
      }
      c->sr |= c->inject_error;
    }
    if ((v & fb::kCrPg) != 0u) c->sr |= c->inject_error;
    return *this;
  }
  operator std::uint32_t() const { return c->cr; }
};
struct FakeRegs {
  explicit FakeRegs(FakeController* c) : KEYR{c}, SR{c}, CR{c} {}
  std::uint32_t ACR = 0;  // data cache off: flash_fake.hpp's controller checks the cache handling
  KeyReg KEYR;
  SrReg SR;
  CrReg CR;
};

struct Rig {
  explicit Rig(s::FlashBankLayout layout = s::kG4FlashBanks) : c(make(layout)) {}
  static FakeController make(s::FlashBankLayout layout) {
    FakeController f;
    f.layout = layout;
    return f;
  }
  FakeController c;
  FakeRegs regs{&c};
  s::StmFlash<FakeRegs> flash{
      {&regs, reinterpret_cast<volatile std::uint32_t*>(c.mem.data()), kFirstPage, kPages, c.layout}};
};
static_assert(hal::Flash<s::StmFlash<FakeRegs>>);

TEST(StmFlash, EraseSelectsTheBank2PageAndLocksAfter) {
  for (const auto& [layout, pnb] : {std::pair{s::kG4FlashBanks, 121u}, std::pair{s::kG0FlashBanks, 256u + 121u}}) {
    Rig rig(layout);
    rig.c.mem[512 + 7] = 0x12345678u;  // region page 1
    EXPECT_EQ(rig.flash.erase(1), hal::FlashStatus::ok);
    ASSERT_EQ(rig.c.erased_pnb, std::vector<std::uint32_t>{pnb});
    EXPECT_EQ(rig.c.mem[512 + 7], 0xFFFFFFFFu);
    ASSERT_GE(rig.c.cr_writes.size(), 2u);
    // First the selection (PER, PNB, BKER), then STRT on top of it.
    EXPECT_EQ(rig.c.cr_writes[0], fb::kCrPer | (pnb << fb::kCrPnbPos) | layout.bker);
    EXPECT_EQ(rig.c.cr_writes[1], rig.c.cr_writes[0] | fb::kCrStrt);
    EXPECT_NE(rig.c.cr & fb::kCrLock, 0u) << "locked again";
    EXPECT_EQ(rig.c.cr & fb::kCrPer, 0u);
    EXPECT_EQ(rig.flash.erase(kPages), hal::FlashStatus::out_of_range);
  }
}

TEST(StmFlash, ProgramsDoubleWordsOnceAndMapsTheErrors) {
  Rig rig;
  const std::uint64_t words[2] = {0x1122334455667788ull, 0x99AABBCCDDEEFF00ull};
  EXPECT_EQ(rig.flash.program(16, words, 2), hal::FlashStatus::ok);
  EXPECT_EQ(rig.c.mem[4], 0x55667788u);
  EXPECT_EQ(rig.c.mem[5], 0x11223344u);
  std::uint64_t back[2] = {};
  EXPECT_EQ(rig.flash.read(16, back, 2), hal::FlashStatus::ok);
  EXPECT_EQ(back[1], words[1]);
  EXPECT_EQ(rig.flash.program(16, words, 1), hal::FlashStatus::not_erased) << "programmed twice";
  EXPECT_EQ(rig.flash.program(4, words, 1), hal::FlashStatus::unaligned);
  EXPECT_EQ(rig.flash.program(kPages * 2048 - 8, words, 2), hal::FlashStatus::out_of_range);
  EXPECT_NE(rig.c.cr & fb::kCrLock, 0u);
  EXPECT_EQ(rig.c.cr & fb::kCrPg, 0u);
  rig.c.inject_error = fb::kSrWrperr;
  EXPECT_EQ(rig.flash.program(64, words, 1), hal::FlashStatus::hardware_error) << "write protected";
  rig.c.inject_error = fb::kSrProgerr;
  EXPECT_EQ(rig.flash.program(72, words, 1), hal::FlashStatus::not_erased);
  rig.c.inject_error = 0;
  rig.c.stuck_busy = true;
  EXPECT_EQ(rig.flash.erase(0), hal::FlashStatus::hardware_error) << "a BSY that never clears: bounded";
}

TEST(StmFlash, TheWriteLockStoreRunsOnTheDriver) {
  Rig rig;
  using Store = hddservo::app::FlashLockStore<s::StmFlash<FakeRegs>>;
  for (std::uint32_t boot = 1; boot <= 600; ++boot) {  // > 255 records per page: compactions
    Store store(rig.flash, 0);
    ASSERT_TRUE(store.mount()) << boot;
    std::uint32_t e = 0;
    ASSERT_TRUE(store.epochs().load(e));
    ASSERT_EQ(e, boot - 1);
    ASSERT_TRUE(store.epochs().store(boot));
  }
  EXPECT_FALSE(rig.c.erased_pnb.empty());
}

}  // namespace
