// Compile check of the drive's parameter store under the core's flags, instantiated over a
// minimal in-RAM model of the Flash concept. External linkage on purpose: the code is emitted, so
// `size` on this object gives the store's footprint on each target. Nothing here is linked into
// an image unless referenced (a static library).
#include "app/store_adapter.hpp"

namespace hddservo::app {
namespace compile_check {

// The smallest model of the Flash concept (no rule checks: hal/file_flash has the real models).
class NullFlash {
 public:
  std::uint32_t page_size() const { return 2048; }
  std::uint32_t page_count() const { return 2; }
  hal::FlashStatus erase(std::uint32_t) { return hal::FlashStatus::ok; }
  hal::FlashStatus program(std::uint32_t, const std::uint64_t*, std::size_t) { return hal::FlashStatus::ok; }
  hal::FlashStatus read(std::uint32_t, std::uint64_t* out, std::size_t n) const {
    for (std::size_t i = 0; i < n; ++i) out[i] = hal::kErasedWord;
    return hal::FlashStatus::ok;
  }
};
static_assert(hal::Flash<NullFlash>);

}  // namespace compile_check

template class StoreAdapter<compile_check::NullFlash>;  // the parameter service's storage hook

}  // namespace hddservo::app

template class hddservo::persist::ParamStore<hddservo::app::compile_check::NullFlash, hddservo::app::StageCheck>;
