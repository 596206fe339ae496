// The parameter service: the CAN parameter protocol (protocol/param_frames.hpp) on top of
// ServoLoop. Background context only (never the 10 kHz step).
//
// Writes are staged in a copy of the set and applied as one set by COMMIT (ServoLoop::stage():
// validated, derived, swapped at the next sample boundary); the set before the last commit is
// kept for ROLLBACK. Every write, commit, rollback and mode change must pass the write lock
// (security::UnlockSession::authorize_write) when one is given; reads never need it. A refused
// request leaves the staged and the active set as they were.
//
// With storage fitted (app::serve_storage, param_storage.hpp), SAVE writes the active set to non-volatile storage, LOAD
// stages the stored set and DEFAULTS the table defaults - both still need a COMMIT, so the switch
// happens at a sample boundary like any other and can be inspected (READ staged) or dropped
// (DISCARD) first. All three need the lock. A COMMIT that would change a board-scaling parameter
// (kFlagStopToChange) while the controller runs is refused with wrong_state (the same rule as a
// WRITE, and what keeps a LOAD or DEFAULTS from rescaling a running loop).
#pragma once

#include <cstdint>

#include "app/servo_loop.hpp"
#include "params/param_table.hpp"
#include "persist/store_status.hpp"
#include "protocol/param_frames.hpp"
#include "security/unlock.hpp"

namespace hddservo::app {

class ParamService {
 public:
  // `lock` may be null: a bench build without write protection.
  ParamService(ServoLoop& loop, security::UnlockSession* lock) : loop_(loop), lock_(lock), staged_(loop.params()) {}

  // The staged set: a copy of the active one until the first write after a commit or discard
  // (so a set staged on the loop directly, e.g. at start-up, is what writes build on).
  const params::ParamSet& staged() const { return dirty_ ? staged_ : loop_.params(); }
  void set_lock(security::UnlockSession* lock) { lock_ = lock; }
  // The lock's key is the published development key (a bench drive): STATE says so, so a tuning
  // host can warn that anyone on the bus can unlock it.
  void set_development_key(bool development) { development_key_ = development; }
  // Non-volatile storage: handle() answers SAVE / LOAD with wrong_state + kNoStorage (after the
  // lock check); a board with storage routes them to app::serve_storage instead and says so here
  // (STATE). The boot code reports what it loaded at start-up (STATE which = 1).
  void set_storage_fitted(bool fitted) { storage_fitted_ = fitted; }
  void set_boot_info(persist::LoadStatus load_status, std::uint32_t generation) {
    boot_status_ = static_cast<std::uint8_t>(load_status);
    boot_generation_ = generation;
  }
  bool staged_changes() const { return dirty_; }

  // For app::serve_storage: the write lock's verdict, and LOAD's staging of a whole set.
  params::ParamStatus authorize(std::uint64_t now_ms) {
    return lock_ ? lock_->authorize_write(now_ms) : params::ParamStatus::ok;
  }
  void stage_whole_set(const params::ParamSet& set) {
    staged_ = set;
    dirty_ = true;
  }
  const params::ParamSet& active() const { return loop_.params(); }

  [[nodiscard]] protocol::ParamResponse handle(const protocol::ParamRequest& q, std::uint64_t now_ms);

 private:
  // wrong_state and the first stop-to-change parameter that `set` would change while the
  // controller runs; ok if none.
  [[nodiscard]] static params::SetCheck check_not_rescaling(const params::ParamSet& active,
                                                            const params::ParamSet& set);
  ServoLoop& loop_;
  security::UnlockSession* lock_;
  bool storage_fitted_ = false;
  bool development_key_ = false;
  std::uint8_t boot_status_ = protocol::kNoStorage;  // a persist::LoadStatus once set
  std::uint32_t boot_generation_ = 0;
  params::ParamSet staged_;
  params::ParamSet previous_{};
  bool have_previous_ = false;
  bool dirty_ = false;  // staged_ holds writes not yet committed
};

}  // namespace hddservo::app
