#include "storage.hpp"

#include <fmt/format.h>

#include <stdexcept>

namespace servo_fw {
using namespace hddservo;

std::unique_ptr<Storage> open_storage(const Options& o) {
  if (o.flash_path.empty()) return nullptr;
  auto s = std::make_unique<Storage>();
  try {
    s->flash = std::make_unique<hal::EmulatedFlash>(
        hal::EmulatedFlash::open_file(o.flash_path, 2048, 2, {.fsync_each_operation = true}));
  } catch (const std::exception& e) {
    throw std::runtime_error(fmt::format("--flash {}: {}", o.flash_path, e.what()));
  }
  s->adapter = std::make_unique<Storage::Adapter>(*s->flash);
  s->boot = s->adapter->store().load();
  const auto& boot = s->boot;
  const auto slots = fmt::format("slot A {}, slot B {}", persist::to_string(boot.slot[0].state),
                                 persist::to_string(boot.slot[1].state));
  if (boot.from_flash()) {
    const bool on_top = !o.params_path.empty() || !o.scenario.empty() || !o.controller.empty();
    fmt::print(stderr, "servo-fw: flash {}: booted from slot {}, generation {} ({}){}\n", o.flash_path,
               persist::to_string(boot.loaded_slot()), boot.generation, slots,
               on_top ? "; --params/--scenario/--controller applied on top" : "");
  } else {
    fmt::print(stderr, "servo-fw: flash {}: {} ({}): running the table defaults\n", o.flash_path,
               persist::to_string(boot.status), slots);
  }
  if (o.cut_at >= 0) {
    for (const auto m : hal::kAllCutModels)
      if (hal::to_string(m) == o.cut_model_name) {
        s->flash->cut_power_at(static_cast<std::uint64_t>(o.cut_at), m);
        fmt::print(stderr, "servo-fw: TEST: the flash loses power at step {} from now ({})\n", o.cut_at,
                   o.cut_model_name);
      }
  }
  return s;
}

}  // namespace servo_fw
