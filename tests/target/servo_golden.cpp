// Golden-vector image: the real ServoLoop on the emulated core.
//
//   semihosting command line: servo_golden.elf CONTROLLER SCENARIO ADC_IN.bin DAC_OUT.bin
//                             [DUMP_N | telemetry | inject_sine | inject_prbs | inject_chirp]
//
// With DUMP_N, the first DUMP_N samples are also printed with servo_golden::dump_line() (the
// host twin prints the same lines), to find where a mismatch starts.
// With `telemetry`, each step is followed by TelemetryService::on_sample() as in the images'
// sample interrupt (drive/servo_app.hpp; a 512-word capture, the images' size), in its most
// expensive configuration: streaming all ten signals at decimation 1 and a capture of all ten
// capturable signals, re-armed as soon as it is done (triggers `now` and `step` in turn, so the
// arm request, the trigger test, the firing and the recording all occur). Between samples the
// "background" drains the telemetry ring (untimed), so every sample is stored. Printed as
// `stat on_sample` (the hook alone) and `stat sample` (step + on_sample per sample, worst sum).
// Reads ADC counts (int32 LE) through SYS_OPEN/SYS_READ, runs ServoLoop::step() on each, writes
// the DAC commands (int16 LE) through SYS_WRITE; the host twin (host/servo_golden_host.cpp)
// produces the same file from the same input and servo_golden_test.sh compares them bit for
// bit. Every step is bracketed with the SysTick markers: under -icount the image prints the
// per-step tick statistics that scripts/count-instructions turns into instruction counts.
// Exit status: 0 ok, 2 bad command line, 3 file error, 4 parameter set refused.
#include <cstdint>
#include <string_view>

#include "app/servo_loop.hpp"
#include "app/telemetry_service.hpp"
#include "cortex_m/bench.h"
#include "cortex_m/console.hpp"
#include "cortex_m/semihosting.hpp"
#include "cortex_m/startup.h"
#include "servo_golden.hpp"

namespace sh = cortex_m::semihosting;

namespace {
hddservo::app::ServoLoop loop;  // static storage: the object is ~ a few KiB, not on the stack
hddservo::app::BasicTelemetryService<512> telemetry{loop};  // the images' capture size

namespace protocol = hddservo::protocol;
constexpr std::uint16_t kAllSignals = protocol::kSelectableMask;
constexpr std::uint16_t kCaptureSignals = protocol::kCapturableMask;

// The background's share of the telemetry run (untimed): send every pending frame, re-arm the
// capture when it is done, alternating the trigger.
void telemetry_background() {
  std::uint32_t base = 0;
  protocol::ValueFrame f;
  while (telemetry.next_frame(base, f)) telemetry.frame_sent(base);
  static unsigned arms = 0;
  auto& cap = telemetry.capture();
  if (cap.state() == protocol::CaptureState::done || arms == 0) {
    const auto trigger = (arms++ % 2 == 0) ? protocol::Trigger::now : protocol::Trigger::step;
    cap.set_level(0);
    (void)cap.arm(kCaptureSignals, static_cast<std::uint16_t>(cap.capacity(kCaptureSignals)), trigger,
                  protocol::Signal::e);
  }
}

char cmdline[256];
constexpr std::size_t kChunk = 256;
std::int32_t adc_buf[kChunk];
std::int16_t dac_buf[kChunk];
char line[420];

struct Args {
  std::string_view word[6];
  int count = 0;
};

Args split(char* s) {
  Args a;
  while (*s != '\0' && a.count < 6) {
    while (*s == ' ') *s++ = '\0';
    if (*s == '\0') break;
    char* start = s;
    while (*s != '\0' && *s != ' ') ++s;
    a.word[a.count++] = std::string_view(start, static_cast<std::size_t>(s - start));
    if (*s == ' ') *s++ = '\0';
  }
  return a;
}

int to_int(std::string_view w) {
  int v = 0;
  for (char c : w) {
    if (c < '0' || c > '9') return -1;
    v = v * 10 + (c - '0');
  }
  return w.empty() ? -1 : v;
}
}  // namespace

int main() {
  auto& out = cortex_m::console();
  if (!sh::get_cmdline(cmdline, sizeof cmdline)) {
    out.str("servo_golden: no semihosting command line").nl();
    return 2;
  }
  const Args a = split(cmdline);
  if (a.count != 5 && a.count != 6) {
    out.str("usage: servo_golden.elf CONTROLLER SCENARIO ADC_IN.bin DAC_OUT.bin [DUMP_N]").nl();
    return 2;
  }
  const int controller = to_int(a.word[1]);
  const bool with_telemetry = a.count == 6 && a.word[5] == "telemetry";
  // inject_sine / inject_prbs / inject_chirp: the step's cost with a generator on (the DAC file
  // is then not the golden one).
  int inject = 0;
  if (a.count == 6 && a.word[5] == "inject_sine") inject = 1;
  if (a.count == 6 && a.word[5] == "inject_prbs") inject = 2;
  if (a.count == 6 && a.word[5] == "inject_chirp") inject = 3;
  const int dump_n = a.count == 6 && !with_telemetry && inject == 0 ? to_int(a.word[5]) : 0;
  if (!servo_golden::configure(loop, controller, a.word[2], inject)) {
    out.str("servo_golden: controller/scenario refused").nl();
    return 4;
  }
  // The paths are NUL-terminated in place by split().
  const int in = sh::open(a.word[3].data(), sh::Mode::rb);
  const int dst = sh::open(a.word[4].data(), sh::Mode::wb);
  if (in < 0 || dst < 0) {
    out.str("servo_golden: cannot open the input or output file").nl();
    return 3;
  }
  const long bytes = sh::flen(in);
  if (bytes < 0 || bytes % 4 != 0) {
    out.str("servo_golden: input length is not a whole number of int32 samples").nl();
    return 3;
  }
  const auto samples = static_cast<std::uint32_t>(bytes / 4);

  cortex_m_systick_free_run();
  std::uint32_t t0 = cortex_m_bench_begin();
  std::uint32_t t1 = cortex_m_bench_end();
  const std::uint32_t empty_ticks = cortex_m_systick_elapsed(t0, t1);
  out.str("bench empty ticks=").udec(empty_ticks).nl();
  if (with_telemetry && telemetry.telemetry().start(kAllSignals, 1) != hddservo::params::ParamStatus::ok) {
    out.str("servo_golden: telemetry start refused").nl();
    return 4;
  }
  // on_sample alone, and step + on_sample per sample (minus one marker overhead, so that the
  // converted "net" is that of the two calls).
  struct Stat {
    std::uint32_t min = 0xFFFFFFFFu, max = 0, sum_hi = 0, sum_lo = 0, argmax = 0;
    void add(std::uint32_t t, std::uint32_t at) {
      if (t < min) min = t;
      if (t > max) {
        max = t;
        argmax = at;
      }
      const std::uint32_t lo = sum_lo + t;
      sum_hi += lo < sum_lo ? 1u : 0u;
      sum_lo = lo;
    }
  } on_sample_stat, sample_stat;

  std::uint32_t tmin = 0xFFFFFFFFu, tmax = 0, tsum_hi = 0, tsum_lo = 0, argmax = 0;
  std::uint32_t checksum = servo_golden::fnv1a_init;
  std::uint32_t done = 0;
  while (done < samples) {
    const std::uint32_t n = samples - done < kChunk ? samples - done : kChunk;
    if (sh::read(in, adc_buf, n * 4) != 0) {
      out.str("servo_golden: short read").nl();
      return 3;
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      t0 = cortex_m_bench_begin();
      const std::int16_t dac = loop.step(adc_buf[i]);
      t1 = cortex_m_bench_end();
      const std::uint32_t t = cortex_m_systick_elapsed(t0, t1);
      if (t < tmin) tmin = t;
      if (t > tmax) {
        tmax = t;
        argmax = done + i;
      }
      const std::uint32_t lo = tsum_lo + t;
      tsum_hi += lo < tsum_lo ? 1u : 0u;
      tsum_lo = lo;
      if (with_telemetry) {
        const std::uint32_t t2 = cortex_m_bench_begin();
        telemetry.on_sample();
        const std::uint32_t t3 = cortex_m_bench_end();
        const std::uint32_t ts = cortex_m_systick_elapsed(t2, t3);
        on_sample_stat.add(ts, done + i);
        sample_stat.add(t + ts - empty_ticks, done + i);
        telemetry_background();
      }
      dac_buf[i] = dac;
      if (static_cast<int>(done + i) < dump_n) {
        out.flush();
        servo_golden::dump_line(line, done + i, loop);
        sh::write0(line);
      }
      checksum = servo_golden::fnv1a(checksum, dac);
    }
    if (sh::write(dst, dac_buf, n * 2) != 0) {
      out.str("servo_golden: short write").nl();
      return 3;
    }
    done += n;
  }
  sh::close(in);
  sh::close(dst);
  out.str("stat step n=")
      .udec(samples)
      .str(" ticks_min=")
      .udec(tmin)
      .str(" ticks_max=")
      .udec(tmax)
      .str(" ticks_sum=")
      .hex64((static_cast<std::uint64_t>(tsum_hi) << 32) | tsum_lo)
      .str(" argmax=")
      .udec(argmax)
      .nl();
  if (with_telemetry) {
    auto print = [&](const char* name, const Stat& st) {
      out.str("stat ")
          .str(name)
          .str(" n=")
          .udec(samples)
          .str(" ticks_min=")
          .udec(st.min)
          .str(" ticks_max=")
          .udec(st.max)
          .str(" ticks_sum=")
          .hex64((static_cast<std::uint64_t>(st.sum_hi) << 32) | st.sum_lo)
          .str(" argmax=")
          .udec(st.argmax)
          .nl();
    };
    print("on_sample", on_sample_stat);
    print("sample", sample_stat);
    out.str("telemetry frames=")
        .udec(telemetry.telemetry().frames_produced())
        .str(" overruns=")
        .udec(telemetry.telemetry().overruns())
        .str(" capture_state=")
        .udec(static_cast<unsigned>(telemetry.capture().state()))
        .nl();
  }

  // Steps of this controller that take a parameter commit (the swap is inside step()), timed on
  // their own after the run (not part of the DAC file): #0 the same set again (buffer swap only),
  // #1 the switch back into this controller after one (untimed) step of the other one, which
  // resets the incoming controller's state. The first step of the run takes a commit too.
  {
    const int other = controller == 1 ? 2 : 1;
    const int sequence[3] = {controller, other, controller};
    const std::int32_t last_adc = samples > 0 ? adc_buf[(samples - 1) % kChunk] : 0;
    std::uint32_t cmin = 0xFFFFFFFFu, cmax = 0, csum = 0, cargmax = 0, timed = 0;
    for (int i = 0; i < 3; ++i) {
      if (!servo_golden::configure(loop, sequence[i], a.word[2])) return 4;
      if (sequence[i] != controller) {
        (void)loop.step(last_adc);
        continue;
      }
      t0 = cortex_m_bench_begin();
      (void)loop.step(last_adc);
      t1 = cortex_m_bench_end();
      const std::uint32_t t = cortex_m_systick_elapsed(t0, t1);
      if (t < cmin) cmin = t;
      if (t > cmax) {
        cmax = t;
        cargmax = timed;
      }
      csum += t;
      ++timed;
    }
    out.str("stat commit n=")
        .udec(timed)
        .str(" ticks_min=")
        .udec(cmin)
        .str(" ticks_max=")
        .udec(cmax)
        .str(" ticks_sum=")
        .udec(csum)
        .str(" argmax=")
        .udec(cargmax)
        .nl();
  }
  out.str("servo_golden controller=")
      .dec(controller)
      .str(" samples=")
      .udec(samples)
      .str(" checksum=")
      .hex(checksum)
      .nl();
  out.str("stack high water ")
      .udec(cortex_m_stack_high_water())
      .str(" of ")
      .udec(cortex_m_stack_size())
      .str(" bytes")
      .nl();
  return 0;
}
