// persist::ParamStore behind the parameter service's storage hook (app/param_storage.hpp).
#pragma once

#include "app/param_storage.hpp"
#include "persist/param_store.hpp"

namespace hddservo::persist {

template <Flash F>
class StoreAdapter final : public app::ParamStorage {
 public:
  explicit StoreAdapter(F& flash) : store_(flash) {}
  ParamStore<F>& store() { return store_; }

  app::StorageSaveReply save(const params::ParamSet& set) override {
    const SaveResult r = store_.save(set);
    return app::StorageSaveReply{r.status == SaveStatus::ok, static_cast<std::uint8_t>(r.status),
                                 static_cast<std::uint8_t>(r.flash), static_cast<std::uint8_t>(r.slot), r.generation};
  }
  app::StorageLoadReply load(params::ParamSet& out) override {
    const LoadResult r = store_.load();
    if (r.from_flash()) out = r.set;
    return app::StorageLoadReply{static_cast<std::uint8_t>(r.status), r.generation};
  }

 private:
  ParamStore<F> store_;
};

}  // namespace hddservo::persist
