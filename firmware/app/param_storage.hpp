// The parameter service's non-volatile storage: SAVE and LOAD served by app::serve_storage over a
// store type S (the board passes an app::StoreAdapter<Flash>, app/store_adapter.hpp: the
// persist::ParamStore behind this interface). A template over the concrete type, so an MCU image
// has direct calls only (its stack depth stays provable); host code that wants to choose at run
// time uses the ParamStorage interface below as S. Background context only: a save erases and
// programs flash (tens of ms on the MCU, docs/persistence.md).
//
// The verdicts are the persist module's (persist/store_status.hpp, hal/flash.hpp); they travel in
// the CAN responses as their byte values (protocol/param_frames.hpp).
#pragma once

#include <cstdint>

#include "app/param_service.hpp"
#include "hal/flash.hpp"
#include "params/param_table.hpp"
#include "persist/store_status.hpp"
#include "protocol/param_frames.hpp"

namespace hddservo::app {

struct [[nodiscard]] StorageSaveReply {
  persist::SaveStatus status = persist::SaveStatus::ok;
  hal::FlashStatus flash = hal::FlashStatus::ok;  // when status is flash_error
  persist::Slot slot = persist::Slot::none;       // written (or attempted)
  std::uint32_t generation = 0;                   // written (or attempted)
  constexpr bool ok() const { return status == persist::SaveStatus::ok; }
};

struct [[nodiscard]] StorageLoadReply {
  persist::LoadStatus status = persist::LoadStatus::defaults_no_valid_slot;
  std::uint32_t generation = 0;  // of the loaded slot
  constexpr bool loaded() const {
    return status == persist::LoadStatus::loaded_slot_a || status == persist::LoadStatus::loaded_slot_b;
  }
};

class ParamStorage {
 public:
  [[nodiscard]] virtual StorageSaveReply save(const params::ParamSet& set) = 0;
  // The stored set into out (only when loaded(); out is untouched otherwise).
  [[nodiscard]] virtual StorageLoadReply load(params::ParamSet& out) = 0;

 protected:
  ~ParamStorage() = default;
};

// SAVE (the active set) or LOAD (the stored set, staged) on `storage`; the other commands are
// not this function's. Same gate and answers as documented in protocol/param_frames.hpp.
template <class S>
[[nodiscard]] protocol::ParamResponse serve_storage(ParamService& service, S& storage, const protocol::ParamRequest& q,
                                                    std::uint64_t now_ms) {
  protocol::ParamResponse r{static_cast<std::uint8_t>(static_cast<std::uint8_t>(q.command) | protocol::kResponseFlag),
                            q.seq, params::ParamStatus::ok, 0, 0};
  if ((r.status = service.authorize(now_ms)) != params::ParamStatus::ok) return r;
  if (q.command == protocol::ParamCommand::save) {
    const StorageSaveReply s = storage.save(service.active());
    if (s.ok()) {
      r.arg = static_cast<std::uint8_t>(s.slot);
      r.data = s.generation;
    } else {
      r.status = params::ParamStatus::wrong_state;
      r.arg = static_cast<std::uint8_t>(s.status);
      r.data = static_cast<std::uint8_t>(s.flash);
    }
    return r;
  }
  params::ParamSet stored = service.active();
  const StorageLoadReply l = storage.load(stored);
  r.arg = static_cast<std::uint8_t>(l.status);
  if (!l.loaded()) {
    r.status = params::ParamStatus::wrong_state;
    return r;
  }
  service.stage_whole_set(stored);
  r.data = l.generation;
  return r;
}

}  // namespace hddservo::app
