// Compile check of ParamStore under the core's flags (-ffreestanding, no exceptions, no RTTI,
// -Wconversion): the template is instantiated here over a minimal in-RAM model of the concept,
// and the format's compile-time facts are asserted. Nothing here is linked into an image unless
// referenced (hddservo_core is a static library).
#include "persist/param_store.hpp"
#include "persist/store_adapter.hpp"

namespace hddservo::persist {
namespace compile_check {

// The smallest model of the Flash concept (no rule checks: hal/file_flash has the real models).
class NullFlash {
 public:
  std::uint32_t page_size() const { return 2048; }
  std::uint32_t page_count() const { return 2; }
  FlashStatus erase(std::uint32_t) { return FlashStatus::ok; }
  FlashStatus program(std::uint32_t, const std::uint64_t*, std::size_t) { return FlashStatus::ok; }
  FlashStatus read(std::uint32_t, std::uint64_t* out, std::size_t n) const {
    for (std::size_t i = 0; i < n; ++i) out[i] = kErasedWord;
    return FlashStatus::ok;
  }
};
static_assert(Flash<NullFlash>);

}  // namespace compile_check

// External linkage on purpose: the code is emitted, so `size` on this object gives the store's
// footprint on each target.
template class ParamStore<compile_check::NullFlash>;
template class StoreAdapter<compile_check::NullFlash>;  // the parameter service's storage hook

// One slot fits one 2 KiB STM32G4/G0 page many times over.
static_assert(kSlotBytes <= 2048, "a slot no longer fits one STM32G4/G0 page");
static_assert(ParamStore<compile_check::NullFlash>::pages_per_slot(2048) == 1);
namespace {
constexpr std::uint8_t kCheckInput[] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};
}
static_assert(crc32(kCheckInput, sizeof kCheckInput) == 0xCBF43926u, "CRC-32 check value");

}  // namespace hddservo::persist
