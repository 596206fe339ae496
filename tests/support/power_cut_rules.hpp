// What the power-cut sweeps of the parameter store (tests/persist on the emulated flash,
// tests/mcu_drivers on the STM32 flash controller fake) require of every cut, in one place:
// which set a reboot may show after a save was cut at step k, and that the next save recovers.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>

#include "file_flash/emulated_flash.hpp"
#include "params/param_table.hpp"
#include "persist/param_store.hpp"

namespace hddservo::test {

// A save cut at step k of its steps, the commit word being step commit_step: the new set may be
// visible only once its commit word is, and must be once the save completed.
inline void expect_visibility_after_cut(std::uint64_t k, std::uint64_t commit_step, hal::CutModel m, bool got_new,
                                        const std::string& where) {
  if (k < commit_step) {
    EXPECT_FALSE(got_new) << where << ": new set visible before its commit word";
  }
  if (k > commit_step) {
    EXPECT_TRUE(got_new) << where << ": complete save not visible";
  }
  if (k == commit_step && m == hal::CutModel::completed) {
    EXPECT_TRUE(got_new) << where;
  }
  if (k == commit_step && m == hal::CutModel::not_started) {
    EXPECT_FALSE(got_new) << where;
  }
}

// Recovery: after the reboot the next save succeeds and is what the following boot loads.
// Returns that boot's load result (the callers check its generation as they know it).
template <class Store, class Flash>
persist::LoadResult expect_next_save_recovers(Flash& flash, const params::ParamSet& set, const std::string& where) {
  Store store(flash);
  const auto again = store.save(set);
  EXPECT_EQ(again.status, persist::SaveStatus::ok) << where << ": " << persist::to_string(again.status);
  const persist::LoadResult r = Store(flash).load();
  EXPECT_EQ(r.set, set) << where;
  return r;
}

}  // namespace hddservo::test
