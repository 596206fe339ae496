// LatencyHistogram: fixed memory, no allocation when recording, for latencies from 1 us to
// 100 ms (wake-up lateness, round-trip times, send-to-receive delays).
//
// Bins are log-linear (as in HdrHistogram): each octave [1 us * 2^k, 1 us * 2^(k+1)), k = 0..16,
// is split into 32 equal bins, so a bin is at most 1/32 (3.1 %) of its lower edge wide. Below
// 1 us is one underflow bin, at or above 100 ms one overflow bin. Exact count, min, max and
// mean are kept beside the bins. A percentile is the upper edge of the bin that holds the
// nearest-rank sample, capped at the exact max: it never under-reports, and over-reports by at
// most one bin width.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <string>

namespace hddservo::hal::socketcan {

class LatencyHistogram {
 public:
  static constexpr std::int64_t kMin_ns = 1'000;        // 1 us: below is underflow
  static constexpr std::int64_t kMax_ns = 100'000'000;  // 100 ms: at or above is overflow
  static constexpr int kSubBins = 32;                   // per octave
  static constexpr int kOctaves = 17;                   // 1 us * 2^17 = 131 ms > 100 ms
  static constexpr int kBins = kOctaves * kSubBins;

  void record(std::chrono::nanoseconds latency) noexcept { record_ns(latency.count()); }
  void record_ns(std::int64_t ns) noexcept;  // negative values count as 0
  void merge(const LatencyHistogram& other) noexcept;
  void reset() noexcept { *this = LatencyHistogram{}; }

  std::uint64_t count() const { return count_; }
  std::uint64_t underflow() const { return underflow_; }  // samples below 1 us
  std::uint64_t overflow() const { return overflow_; }    // samples at or above 100 ms
  std::int64_t min_ns() const { return count_ ? min_ : 0; }
  std::int64_t max_ns() const { return count_ ? max_ : 0; }
  double mean_ns() const { return count_ ? static_cast<double>(sum_) / static_cast<double>(count_) : 0.0; }
  // p in [0, 100]; 0 when empty.
  std::int64_t percentile_ns(double p) const;

  struct Summary {
    std::uint64_t count;
    std::int64_t p50_ns, p90_ns, p99_ns, p999_ns, max_ns, min_ns;
    double mean_ns;
  };
  Summary summary() const;
  // e.g. "n=10000 min 81.2us p50 105us p90 130us p99 206us p99.9 1.02ms max 3.41ms (>=100ms: 0)"
  std::string to_string() const;

  // Bin geometry (for tests and plots): bin i covers [lower_edge_ns(i), upper_edge_ns(i)).
  static int bin_index(std::int64_t ns);  // -1 underflow, kBins overflow
  static std::int64_t lower_edge_ns(int bin);
  static std::int64_t upper_edge_ns(int bin);
  std::uint64_t bin_count(int bin) const { return bins_[static_cast<std::size_t>(bin)]; }

 private:
  std::array<std::uint64_t, kBins> bins_{};
  std::uint64_t underflow_ = 0;
  std::uint64_t overflow_ = 0;
  std::uint64_t count_ = 0;
  std::int64_t min_ = 0;
  std::int64_t max_ = 0;
  std::int64_t sum_ = 0;  // saturates; 2^63 ns is 292 years of samples
};

// "105us", "1.02ms", "850ns": three significant digits.
std::string format_duration_ns(std::int64_t ns);

}  // namespace hddservo::hal::socketcan
