// The flash models keep the STM32G4/G0 rules: erase to 0xFF, 64-bit aligned programming, each
// double word once per erase; power cuts leave what the models say; the file survives reopening.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <string>

#include "file_flash/emulated_flash.hpp"

namespace {

using hddservo::hal::CutModel;
using hddservo::hal::EmulatedFlash;
using hddservo::hal::FlashStatus;
using hddservo::hal::kErasedWord;

std::uint64_t word_at(const EmulatedFlash& f, std::uint32_t offset) {
  std::uint64_t v = 0;
  EXPECT_EQ(f.read(offset, &v, 1), FlashStatus::ok);
  return v;
}

TEST(EmulatedFlash, StartsErasedAndErasesToOnes) {
  EmulatedFlash f(64, 4);
  EXPECT_EQ(f.page_size(), 64u);
  EXPECT_EQ(f.page_count(), 4u);
  for (std::uint32_t off = 0; off < 256; off += 8) EXPECT_EQ(word_at(f, off), kErasedWord);
  const std::uint64_t w[2] = {0x0123456789ABCDEFu, 0};
  ASSERT_EQ(f.program(64, w, 2), FlashStatus::ok);
  EXPECT_EQ(word_at(f, 64), w[0]);
  EXPECT_EQ(word_at(f, 72), 0u);
  ASSERT_EQ(f.erase(1), FlashStatus::ok);
  EXPECT_EQ(word_at(f, 64), kErasedWord);
  EXPECT_EQ(word_at(f, 72), kErasedWord);
  EXPECT_EQ(f.erases(), 1u);
  EXPECT_EQ(f.programs(), 2u);
  EXPECT_EQ(f.steps(), 3u);
}

TEST(EmulatedFlash, ProgramTwiceIsRejectedEvenWithOnes) {
  EmulatedFlash f(64, 2);
  const std::uint64_t ones = kErasedWord;
  const std::uint64_t value = 0x5555AAAA5555AAAAu;
  ASSERT_EQ(f.program(0, &value, 1), FlashStatus::ok);
  EXPECT_EQ(f.program(0, &value, 1), FlashStatus::not_erased);  // same value: still PROGERR
  const std::uint64_t zero = 0;
  EXPECT_EQ(f.program(0, &zero, 1), FlashStatus::not_erased);
  // All 1s programmed once count as programmed although the word still reads erased.
  ASSERT_EQ(f.program(8, &ones, 1), FlashStatus::ok);
  EXPECT_EQ(word_at(f, 8), kErasedWord);
  EXPECT_EQ(f.program(8, &value, 1), FlashStatus::not_erased);
  EXPECT_EQ(word_at(f, 0), value);
  // After the erase both can be programmed again.
  ASSERT_EQ(f.erase(0), FlashStatus::ok);
  EXPECT_EQ(f.program(8, &value, 1), FlashStatus::ok);
}

TEST(EmulatedFlash, MultiWordProgramStopsAtTheFirstProgrammedWord) {
  EmulatedFlash f(64, 1);
  const std::uint64_t middle = 7;
  ASSERT_EQ(f.program(16, &middle, 1), FlashStatus::ok);
  const std::uint64_t w[4] = {1, 2, 3, 4};
  EXPECT_EQ(f.program(0, w, 4), FlashStatus::not_erased);
  EXPECT_EQ(word_at(f, 0), 1u);
  EXPECT_EQ(word_at(f, 8), 2u);
  EXPECT_EQ(word_at(f, 16), 7u);
  EXPECT_EQ(word_at(f, 24), kErasedWord);
}

TEST(EmulatedFlash, UnalignedAndOutOfRangeAreRejected) {
  EmulatedFlash f(64, 2);
  const std::uint64_t w = 0;
  for (std::uint32_t off : {1u, 4u, 7u, 12u}) EXPECT_EQ(f.program(off, &w, 1), FlashStatus::unaligned) << off;
  EXPECT_EQ(f.program(128, &w, 1), FlashStatus::out_of_range);
  EXPECT_EQ(f.program(120, &w, 2), FlashStatus::out_of_range);
  EXPECT_EQ(f.program(0xFFFFFFF8u, &w, 1), FlashStatus::out_of_range);
  EXPECT_EQ(f.erase(2), FlashStatus::out_of_range);
  std::uint64_t out = 0;
  EXPECT_EQ(f.read(4, &out, 1), FlashStatus::unaligned);
  EXPECT_EQ(f.read(128, &out, 1), FlashStatus::out_of_range);
  EXPECT_EQ(f.steps(), 0u);  // refused operations do not start
  for (std::uint32_t off = 0; off < 128; off += 8) EXPECT_EQ(word_at(f, off), kErasedWord);
  EXPECT_THROW(EmulatedFlash(12, 1), std::invalid_argument);
}

TEST(EmulatedFlash, ProgramCutModels) {
  const std::uint64_t want = 0x00FF0F0F12345678u;
  for (CutModel m : hddservo::hal::kAllCutModels) {
    EmulatedFlash f(64, 1);
    const std::uint64_t w[2] = {want, want};
    f.cut_power_at(0, m, 42);
    EXPECT_EQ(f.program(0, w, 2), FlashStatus::power_lost) << to_string(m);
    EXPECT_FALSE(f.powered());
    EXPECT_TRUE(f.cut_happened());
    std::uint64_t dummy = 0;
    EXPECT_EQ(f.read(0, &dummy, 1), FlashStatus::power_lost);
    EXPECT_EQ(f.erase(0), FlashStatus::power_lost);
    f.power_on();
    const std::uint64_t got = word_at(f, 0);
    EXPECT_EQ(word_at(f, 8), kErasedWord) << "the second word never started";
    switch (m) {
      case CutModel::not_started:
        EXPECT_EQ(got, kErasedWord);
        break;
      case CutModel::completed:
        EXPECT_EQ(got, want);
        break;
      case CutModel::half_low:
        EXPECT_EQ(got, 0xFFFFFFFF12345678u);
        break;
      case CutModel::half_high:
        EXPECT_EQ(got, 0x00FF0F0FFFFFFFFFu);
        break;
      case CutModel::partial_bits:
        EXPECT_EQ(got & want, want) << "only bits to clear may be cleared";
        break;
      case CutModel::garbage:
        break;
    }
    // Whatever an interrupted program left (not_started aside), it is programmed: a retry is refused.
    if (m != CutModel::not_started) {
      EXPECT_EQ(f.program(0, w, 1), FlashStatus::not_erased) << to_string(m);
    }
  }
}

TEST(EmulatedFlash, EraseCutModels) {
  for (CutModel m : hddservo::hal::kAllCutModels) {
    EmulatedFlash f(64, 2);
    std::uint64_t zeros[16] = {};
    ASSERT_EQ(f.program(0, zeros, 16), FlashStatus::ok);
    f.cut_power_at(0, m, 7);
    EXPECT_EQ(f.erase(0), FlashStatus::power_lost);
    f.power_on();
    int erased = 0;
    for (std::uint32_t off = 0; off < 64; off += 8) erased += word_at(f, off) == kErasedWord ? 1 : 0;
    switch (m) {
      case CutModel::not_started:
        EXPECT_EQ(erased, 0);
        break;
      case CutModel::completed:
        EXPECT_EQ(erased, 8);
        break;
      case CutModel::half_low:
        EXPECT_EQ(word_at(f, 0), kErasedWord);
        EXPECT_EQ(word_at(f, 56), 0u);
        break;
      case CutModel::half_high:
        EXPECT_EQ(word_at(f, 0), 0u);
        EXPECT_EQ(word_at(f, 56), kErasedWord);
        break;
      case CutModel::partial_bits:
      case CutModel::garbage:
        EXPECT_LT(erased, 8);
        break;
    }
    // The other page is untouched.
    EXPECT_EQ(word_at(f, 64), 0u);
  }
}

TEST(EmulatedFlash, EccModelFailsReadsOfHalfDoneWordsUntilErased) {
  for (CutModel m : hddservo::hal::kAllCutModels) {
    EmulatedFlash f(64, 2);
    f.model_ecc(true);
    const std::uint64_t w = 0x0123456789ABCDEFu;
    f.cut_power_at(0, m);
    EXPECT_EQ(f.program(8, &w, 1), FlashStatus::power_lost);
    f.power_on();
    std::uint64_t out[2] = {};
    const bool half_done = m != CutModel::not_started && m != CutModel::completed;
    EXPECT_EQ(f.read(0, out, 2), half_done ? FlashStatus::hardware_error : FlashStatus::ok) << to_string(m);
    EXPECT_EQ(f.ecc_error(8), half_done);
    EXPECT_EQ(f.read(0, out, 1), FlashStatus::ok) << "the neighbour reads";
    ASSERT_EQ(f.erase(0), FlashStatus::ok);
    EXPECT_EQ(f.read(0, out, 2), FlashStatus::ok);
    // An interrupted erase leaves the page's old half readable and the rest (except for the
    // erased half of the half models) unreadable.
    const std::uint64_t zeros[8] = {};
    ASSERT_EQ(f.program(0, zeros, 8), FlashStatus::ok);
    f.cut_power_at(0, m, 3);
    EXPECT_EQ(f.erase(0), FlashStatus::power_lost);
    f.power_on();
    const bool all_bad = m == CutModel::partial_bits || m == CutModel::garbage;
    EXPECT_EQ(f.ecc_error(0), all_bad) << to_string(m);
    EXPECT_EQ(f.ecc_error(56), all_bad) << to_string(m);
  }
  EmulatedFlash off(64, 1);
  const std::uint64_t w = 1;
  off.cut_power_at(0, CutModel::garbage);
  EXPECT_EQ(off.program(0, &w, 1), FlashStatus::power_lost);
  off.power_on();
  std::uint64_t out = 0;
  EXPECT_EQ(off.read(0, &out, 1), FlashStatus::ok) << "ECC model off by default";
}

TEST(EmulatedFlash, CutCountsStepsAcrossCalls) {
  EmulatedFlash f(64, 2);
  f.cut_power_at(3, CutModel::not_started);
  const std::uint64_t w[4] = {1, 2, 3, 4};
  EXPECT_EQ(f.erase(0), FlashStatus::ok);                  // step 0
  EXPECT_EQ(f.program(0, w, 4), FlashStatus::power_lost);  // steps 1, 2 done; 3 cut
  f.power_on();
  EXPECT_EQ(word_at(f, 0), 1u);
  EXPECT_EQ(word_at(f, 8), 2u);
  EXPECT_EQ(word_at(f, 16), kErasedWord);
  EXPECT_EQ(f.program(16, &w[2], 2), FlashStatus::ok) << "power_on disarms, not_started left it erased";
}

// A failing file (pwrite or fsync: EIO, ENOSPC) is a hardware_error of that call, never an
// exception, and the call is undone in RAM: the run goes on with the flash as it was before.
TEST(EmulatedFlash, FileErrorsFailTheCallAndUndoIt) {
  const auto path = std::filesystem::path(::testing::TempDir()) /
                    ("hddservo_emulated_flash_err_" + std::to_string(::getpid()) + ".bin");
  std::filesystem::remove(path);
  const std::uint64_t w[2] = {0x1111, 0x2222};
  {
    auto f = EmulatedFlash::open_file(path.string(), 64, 4, {.fsync_each_operation = true});
    ASSERT_EQ(f.program(0, w, 2), FlashStatus::ok);
    const auto before = f.image();
    const auto programs = f.programs();
    f.inject_file_error(EIO);
    FlashStatus s = FlashStatus::ok;
    EXPECT_NO_THROW(s = f.program(64, w, 2));
    EXPECT_EQ(s, FlashStatus::hardware_error);
    EXPECT_NO_THROW(s = f.erase(0));
    EXPECT_EQ(s, FlashStatus::hardware_error);
    EXPECT_EQ(f.file_errors(), 2u);
    EXPECT_EQ(f.last_file_errno(), EIO);
    EXPECT_EQ(f.image(), before);  // nothing half-applied
    EXPECT_EQ(f.programs(), programs);
    f.inject_file_error(0);
    // The undone words are erased again (programmable); the erase did not happen.
    EXPECT_EQ(f.program(64, w, 2), FlashStatus::ok);
    EXPECT_EQ(word_at(f, 0), 0x1111u);
  }
  auto f = EmulatedFlash::open_file(path.string(), 64, 4);
  EXPECT_EQ(word_at(f, 0), 0x1111u);
  EXPECT_EQ(word_at(f, 64), 0x1111u);
  EXPECT_EQ(word_at(f, 72), 0x2222u);
  std::filesystem::remove(path);
}

TEST(EmulatedFlash, FileBackingSurvivesReopenAndCuts) {
  const auto path = std::filesystem::path(::testing::TempDir()) /
                    ("hddservo_emulated_flash_test_" + std::to_string(::getpid()) + ".bin");
  std::filesystem::remove(path);
  const std::uint64_t w[2] = {0x1111, 0x2222};
  {
    auto f = EmulatedFlash::open_file(path.string(), 64, 4, {.fsync_each_operation = true});
    EXPECT_EQ(std::filesystem::file_size(path), 256u);
    ASSERT_EQ(f.program(64, w, 2), FlashStatus::ok);
    f.cut_power_at(0, CutModel::half_low);
    const std::uint64_t x = 0x00000000AAAAAAAAu;
    EXPECT_EQ(f.program(128, &x, 1), FlashStatus::power_lost);
  }
  {
    auto f = EmulatedFlash::open_file(path.string(), 64, 4);
    EXPECT_EQ(word_at(f, 64), 0x1111u);
    EXPECT_EQ(word_at(f, 72), 0x2222u);
    EXPECT_EQ(word_at(f, 128), 0xFFFFFFFFAAAAAAAAu);
    EXPECT_EQ(word_at(f, 0), kErasedWord);
    // Programmed words stay programmed across a reopen.
    EXPECT_EQ(f.program(64, w, 1), FlashStatus::not_erased);
    ASSERT_EQ(f.erase(1), FlashStatus::ok);
  }
  {
    auto f = EmulatedFlash::open_file(path.string(), 64, 4);
    EXPECT_EQ(word_at(f, 64), kErasedWord);
  }
  EXPECT_THROW(EmulatedFlash::open_file(path.string(), 64, 8), std::runtime_error) << "size mismatch";
  std::filesystem::remove(path);
}

}  // namespace
