// The parameter service's non-volatile storage: SAVE and LOAD served by app::serve_storage over a
// store type S (app does not depend on persist, which depends on app for the validation; the board
// passes a persist::StoreAdapter<Flash>, persist/store_adapter.hpp). A template over the concrete
// type, so an MCU image has direct calls only (its stack depth stays provable); host code that
// wants to choose at run time uses the ParamStorage interface below as S. Background context
// only: a save erases and programs flash (tens of ms on the MCU, docs/persistence.md).
//
// Codes are the persist module's, carried as bytes so that they travel in the CAN responses
// unchanged: persist::LoadStatus, persist::SaveStatus, persist::FlashStatus, persist::Slot.
#pragma once

#include <cstdint>

#include "app/param_service.hpp"
#include "params/param_table.hpp"
#include "protocol/param_frames.hpp"

namespace hddservo::app {

struct StorageSaveReply {
  bool ok = false;
  std::uint8_t save_status = 0;   // persist::SaveStatus (0 ok)
  std::uint8_t flash_status = 0;  // persist::FlashStatus when save_status is flash_error
  std::uint8_t slot = 0;          // persist::Slot written (or attempted)
  std::uint32_t generation = 0;   // written (or attempted)
};

struct StorageLoadReply {
  std::uint8_t load_status = 0;  // persist::LoadStatus: 0 / 1 loaded slot A / B, 2.. defaults and why
  std::uint32_t generation = 0;  // of the loaded slot
  bool loaded() const { return load_status <= 1; }
};

class ParamStorage {
 public:
  virtual StorageSaveReply save(const params::ParamSet& set) = 0;
  // The stored set into out (only when loaded(); out is untouched otherwise).
  virtual StorageLoadReply load(params::ParamSet& out) = 0;

 protected:
  ~ParamStorage() = default;
};

// SAVE (the active set) or LOAD (the stored set, staged) on `storage`; the other commands are
// not this function's. Same gate and answers as documented in protocol/param_frames.hpp.
template <class S>
protocol::ParamResponse serve_storage(ParamService& service, S& storage, const protocol::ParamRequest& q, std::uint64_t now_ms) {
  protocol::ParamResponse r{static_cast<std::uint8_t>(static_cast<std::uint8_t>(q.command) | protocol::kResponseFlag), q.seq,
                            params::ParamStatus::ok, 0, 0};
  if ((r.status = service.authorize(now_ms)) != params::ParamStatus::ok) return r;
  if (q.command == protocol::ParamCommand::save) {
    const StorageSaveReply s = storage.save(service.active());
    if (s.ok) {
      r.arg = s.slot;
      r.data = s.generation;
    } else {
      r.status = params::ParamStatus::wrong_state;
      r.arg = s.save_status;
      r.data = s.flash_status;
    }
    return r;
  }
  params::ParamSet stored = service.active();
  const StorageLoadReply l = storage.load(stored);
  r.arg = l.load_status;
  if (!l.loaded()) {
    r.status = params::ParamStatus::wrong_state;
    return r;
  }
  service.stage_whole_set(stored);
  r.data = l.generation;
  return r;
}

}  // namespace hddservo::app
