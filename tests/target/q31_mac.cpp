// Q31 multiply-accumulate workload: 25 taps, 64-bit accumulator, round to nearest, saturate.
// Checks 200 outputs bit for bit against the host model (gen_q31_vectors.py), prints a checksum
// and the SysTick ticks of three regions for scripts/count-instructions:
//   empty      begin/end back to back        (CORTEX_M_BENCH_OVERHEAD instructions)
//   calib1000  a call to a 1000-nop sled     (overhead + 1002)
//   q31_mac25  one call of q31_mac25()
// Exit status: 0 if every output matches, 1 otherwise.
#include <cstdint>

#include "cortex_m/bench.h"
#include "cortex_m/console.hpp"
#include "cortex_m/startup.h"
#include "q31_vectors.h"

extern "C" void bench_nop_sled_1000();

namespace {
// volatile pointers: the inputs are opaque to the optimiser, as a real sample stream would be.
const std::int32_t* volatile coeffs = q31_vectors::h;
const std::int32_t* volatile samples = q31_vectors::x;
}  // namespace

extern "C" __attribute__((noinline)) std::int32_t q31_mac25(const std::int32_t* h, const std::int32_t* x) {
  std::int64_t acc = 0;
  for (int i = 0; i < q31_vectors::taps; ++i) acc += static_cast<std::int64_t>(h[i]) * x[i];
  acc = (acc + (std::int64_t{1} << 30)) >> 31;
  if (acc > INT32_MAX) return INT32_MAX;
  if (acc < INT32_MIN) return INT32_MIN;
  return static_cast<std::int32_t>(acc);
}

namespace {
void report(const char* name, std::uint32_t t0, std::uint32_t t1) {
  cortex_m::console().str("bench ").str(name).str(" ticks=").udec(cortex_m_systick_elapsed(t0, t1)).nl();
}
}  // namespace

int main() {
  auto& out = cortex_m::console();
  cortex_m_systick_free_run();

  std::uint32_t t0 = cortex_m_bench_begin();
  std::uint32_t t1 = cortex_m_bench_end();
  report("empty", t0, t1);

  t0 = cortex_m_bench_begin();
  bench_nop_sled_1000();
  t1 = cortex_m_bench_end();
  report("calib1000", t0, t1);

  const std::int32_t* h = coeffs;
  const std::int32_t* x = samples;
  t0 = cortex_m_bench_begin();
  const std::int32_t first = q31_mac25(h, x);
  t1 = cortex_m_bench_end();
  report("q31_mac25", t0, t1);

  std::uint32_t checksum = 0x811C9DC5u;
  int mismatches = 0;
  for (int n = 0; n < q31_vectors::trials; ++n) {
    const std::int32_t y = q31_mac25(h, x + n);
    if (y != q31_vectors::y[n]) {
      if (++mismatches <= 5)
        out.str("mismatch n=").dec(n).str(" got=").dec(y).str(" want=").dec(q31_vectors::y[n]).nl();
    }
    checksum = (checksum ^ static_cast<std::uint32_t>(y)) * 0x01000193u;
  }
  out.str("q31_mac25 y[0]=")
      .dec(first)
      .str(" trials=")
      .dec(q31_vectors::trials)
      .str(" checksum=")
      .hex(checksum)
      .str(" expected=")
      .hex(q31_vectors::expected_checksum)
      .str(" mismatches=")
      .dec(mismatches)
      .nl();
  out.str("stack high water ")
      .udec(cortex_m_stack_high_water())
      .str(" of ")
      .udec(cortex_m_stack_size())
      .str(" bytes")
      .nl();
  return (mismatches == 0 && checksum == q31_vectors::expected_checksum) ? 0 : 1;
}
