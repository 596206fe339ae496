// EmulatedFlash: the STM32G4/G0 main-flash rules on the host, over RAM (fast unit tests) or a
// file (the firmware process on Linux: parameters survive a restart). Models hal::Flash.
//
// Rules (the same as hal/include/hal/flash.hpp and the part):
//   * erase(page): the page becomes 0xFF; one step.
//   * program(offset, words, n): offset 8-byte aligned (else unaligned), inside the region (else
//     out_of_range, nothing written); the n double words are programmed in ascending order, one
//     step each; a double word that is not erased, or was programmed since its page's last erase
//     (even with all 1s), is refused with not_erased and the call stops there (PROGERR).
//   * read: memory copy.
// Power-cut injection: cut_power_at(k, model) lets k more steps complete; step k is interrupted
// as the model says, the rest of the call is not executed, the call returns power_lost, and every
// later operation fails with power_lost until power_on() (the "reboot"). The image - in RAM and
// in the file - is left exactly as the interrupted step left it.
// File errors: an erase or program whose write-through to the file (pwrite) or fsync fails
// returns hardware_error - never throws, so a SAVE over CAN is answered with a status and the
// firmware runs on - and is undone in RAM (the image, the programmed and ECC marks, the counters
// as before the call; the file gets the old bytes back where it can), so no later read of this
// run sees half of a failed SAVE. The file itself may keep part of it, as after a power cut, which
// the store's two slots are made for.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "hal/flash.hpp"

namespace hddservo::hal {

// What an interrupted step leaves behind.
enum class CutModel : std::uint8_t {
  not_started = 0,   // the step never began: its page / double word is unchanged
  completed = 1,     // the step finished, power failed before the next one (and before the
                     // driver saw the status)
  half_low = 2,      // erase: the first half of the page erased, the second half old;
                     // program: the low 32 bits programmed, the high 32 bits not
  half_high = 3,     // erase: the second half erased, the first half old; program: the reverse
  partial_bits = 4,  // erase: a random subset of the 0 bits went to 1 (old | random);
                     // program: a random subset of the bits to clear got cleared
                     // (old & (new | random)) - "old bits AND new bits" and everything between
  garbage = 5,       // the page / double word holds arbitrary content
};

inline constexpr CutModel kAllCutModels[] = {CutModel::not_started, CutModel::completed,    CutModel::half_low,
                                             CutModel::half_high,   CutModel::partial_bits, CutModel::garbage};

std::string_view to_string(CutModel m);

struct FileFlashOptions {
  bool fsync_each_operation = false;  // fsync after every erase / program call (and at a cut)
};

class EmulatedFlash {
 public:
  // In RAM, erased. page_size: a non-zero multiple of 8 (std::invalid_argument otherwise).
  EmulatedFlash(std::uint32_t page_size, std::uint32_t page_count);
  // Backed by a file of page_count * page_size bytes: created erased if missing, loaded if
  // present (std::runtime_error if its size differs or I/O fails). Every operation writes
  // through to the file. Double words of a loaded file count as programmed unless all 1s.
  static EmulatedFlash open_file(const std::string& path, std::uint32_t page_size, std::uint32_t page_count,
                                 FileFlashOptions options = {});

  EmulatedFlash(EmulatedFlash&& other) noexcept;
  EmulatedFlash& operator=(EmulatedFlash&& other) noexcept;
  EmulatedFlash(const EmulatedFlash&) = delete;
  EmulatedFlash& operator=(const EmulatedFlash&) = delete;
  ~EmulatedFlash();

  // --- hal::Flash ------------------------------------------------------------------------------
  std::uint32_t page_size() const { return page_size_; }
  std::uint32_t page_count() const { return page_count_; }
  FlashStatus erase(std::uint32_t page);
  FlashStatus program(std::uint32_t offset, const std::uint64_t* words, std::size_t n);
  FlashStatus read(std::uint32_t offset, std::uint64_t* out, std::size_t n) const;

  // --- fault injection -------------------------------------------------------------------------
  // Interrupt the step that comes after `steps_from_now` more completed steps (0: the next one).
  // seed drives the random content of partial_bits and garbage.
  void cut_power_at(std::uint64_t steps_from_now, CutModel model, std::uint64_t seed = 1);
  void disarm() { armed_ = false; }
  bool powered() const { return powered_; }
  bool cut_happened() const { return cut_happened_; }
  void power_on();  // the reboot: power back, any pending cut disarmed
  // Every file write and fsync fails with errno `err` (EIO, ENOSPC ...) until called with 0.
  void inject_file_error(int err) { injected_errno_ = err; }
  std::uint64_t file_errors() const { return file_errors_; }  // failed erase / program write-throughs
  int last_file_errno() const { return last_file_errno_; }

  // ECC model (off by default). The G4/G0 store 8 ECC bits per double word; a double word left
  // half-way by an interrupted program or erase (half_low, half_high, partial_bits, garbage) has
  // ECC bits that do not match its data, and reading it is an ECC double error (ECCD, an NMI on
  // the part). With the model on, read() of such a word fails with hardware_error - what the MCU
  // driver reports - until its page is erased. Not kept in the file.
  void model_ecc(bool on) { ecc_ = on; }
  bool ecc_error(std::uint32_t offset) const { return ecc_bad_.at(offset / kWordBytes); }

  // --- statistics and test access --------------------------------------------------------------
  std::uint64_t steps() const { return steps_; }        // erase + double-word program steps begun
  std::uint64_t erases() const { return erases_; }      // completed page erases
  std::uint64_t programs() const { return programs_; }  // completed double-word programs
  const std::vector<std::uint8_t>& image() const { return mem_; }
  // Flip bits of one byte (bit rot, a test's corruption); written through to the file. Marks the
  // double word programmed.
  void corrupt(std::uint32_t offset, std::uint8_t xor_mask);

 private:
  EmulatedFlash() = default;
  [[nodiscard]] bool begin_step();  // false: this step is the cut one (or power is off)
  std::uint64_t next_random();
  std::uint64_t get_word(std::size_t w) const;
  void put_word(std::size_t w, std::uint64_t v);
  [[nodiscard]] bool write_through(std::size_t offset, std::size_t n);  // false: errno in last_file_errno_
  [[nodiscard]] bool sync();
  struct Undo;
  [[nodiscard]] Undo save_words(std::size_t first_word, std::size_t words) const;
  // Writes the changed words through and syncs; on failure restores `undo` (RAM, then the file as
  // far as it goes) and says hardware_error.
  [[nodiscard]] FlashStatus persist(const Undo& undo, std::size_t first_word, std::size_t words, FlashStatus status);

  std::uint32_t page_size_ = 0;
  std::uint32_t page_count_ = 0;
  std::vector<std::uint8_t> mem_;
  std::vector<bool> programmed_;  // per double word, since its page's last erase
  std::vector<bool> ecc_bad_;     // per double word: left by an interrupted step
  bool ecc_ = false;
  int fd_ = -1;
  FileFlashOptions options_{};

  bool armed_ = false;
  bool powered_ = true;
  bool cut_happened_ = false;
  std::uint64_t cut_step_ = 0;
  CutModel model_ = CutModel::not_started;
  std::uint64_t rng_ = 1;

  std::uint64_t steps_ = 0;
  std::uint64_t erases_ = 0;
  std::uint64_t programs_ = 0;
  int injected_errno_ = 0;
  int last_file_errno_ = 0;
  std::uint64_t file_errors_ = 0;
};

static_assert(Flash<EmulatedFlash>);

}  // namespace hddservo::hal
