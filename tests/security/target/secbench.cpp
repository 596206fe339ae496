// Instruction counts of the unlock path on QEMU (scripts/count-instructions) and two official
// SipHash-2-4 vectors on the target. Exit 0 when the vectors match and the unlock succeeds.
#include <cstdint>
#include "cortex_m/bench.h"
#include "cortex_m/console.hpp"
#include "cortex_m/startup.h"
#include "security/unlock.hpp"
namespace sec = hddservo::security;
namespace {
class Store final : public sec::NonceEpochStore {
 public:
  bool load(std::uint32_t& e) override {
    e = v;
    return true;
  }
  bool store(std::uint32_t e) override {
    v = e;
    return true;
  }
  std::uint32_t v = 7;
};
void report(const char* name, std::uint32_t t0, std::uint32_t t1) {
  cortex_m::console().str("bench ").str(name).str(" ticks=").udec(cortex_m_systick_elapsed(t0, t1)).nl();
}
volatile std::uint8_t sink;
}  // namespace
int main() {
  auto& out = cortex_m::console();
  cortex_m_systick_free_run();
  std::uint32_t t0 = cortex_m_bench_begin();
  std::uint32_t t1 = cortex_m_bench_end();
  report("empty", t0, t1);
  // Official vector 63 and 15.
  std::uint8_t key[16], msg[64];
  for (int i = 0; i < 16; ++i) key[i] = static_cast<std::uint8_t>(i);
  for (int i = 0; i < 64; ++i) msg[i] = static_cast<std::uint8_t>(i);
  const sec::SipKey k = sec::sip_key(key);
  t0 = cortex_m_bench_begin();
  const std::uint64_t v15 = sec::siphash24(k, msg, 15);
  t1 = cortex_m_bench_end();
  report("siphash_15B", t0, t1);
  const bool vec_ok = v15 == 0xa129ca6149be45e5ULL && sec::siphash24(k, msg, 63) == 0x958a324ceb064572ULL;

  Store st;
  sec::UnlockSession s(*sec::parse_key_hex("00112233445566778899aabbccddeeff"), 1);
  t0 = cortex_m_bench_begin();
  const bool began = s.begin(st);
  t1 = cortex_m_bench_end();
  report("begin", t0, t1);
  t0 = cortex_m_bench_begin();
  const auto c = s.request_challenge(100);
  t1 = cortex_m_bench_end();
  report("request_challenge", t0, t1);
  const sec::Tag r = sec::unlock_response(*sec::parse_key_hex("00112233445566778899aabbccddeeff"), c.challenge, 1,
                                          sec::Purpose::configure);
  t0 = cortex_m_bench_begin();
  const auto res = s.submit_response(200, r);
  t1 = cortex_m_bench_end();
  report("submit_response", t0, t1);
  t0 = cortex_m_bench_begin();
  const auto a = s.authorize_write(300);
  t1 = cortex_m_bench_end();
  report("authorize_write", t0, t1);
  sink = static_cast<std::uint8_t>(a);
  const bool ok = vec_ok && began && res == sec::UnlockResult::ok && a == hddservo::params::ParamStatus::ok;
  out.str("secbench vectors=").udec(vec_ok).str(" unlock=").udec(res == sec::UnlockResult::ok).nl();
  out.str("stack high water ").udec(cortex_m_stack_high_water()).str(" of ").udec(cortex_m_stack_size()).nl();
  return ok ? 0 : 1;
}
