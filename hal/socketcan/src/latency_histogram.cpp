#include "hal/socketcan/latency_histogram.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <limits>

namespace hddservo::hal::socketcan {

int LatencyHistogram::bin_index(std::int64_t ns) {
  if (ns < kMin_ns) return -1;
  if (ns >= kMax_ns) return kBins;
  const auto q = static_cast<std::uint64_t>(ns / kMin_ns);  // in [2^k, 2^(k+1))
  const int k = std::bit_width(q) - 1;
  const std::int64_t base = kMin_ns << k;
  const auto sub = static_cast<int>((ns - base) * kSubBins / base);
  return k * kSubBins + sub;
}

std::int64_t LatencyHistogram::lower_edge_ns(int bin) {
  if (bin <= 0) return bin < 0 ? 0 : kMin_ns;
  if (bin >= kBins) return kMin_ns << kOctaves;
  const int k = bin / kSubBins, sub = bin % kSubBins;
  const std::int64_t base = kMin_ns << k;
  // The smallest ns with floor((ns - base) * 32 / base) == sub.
  return base + (static_cast<std::int64_t>(sub) * base + kSubBins - 1) / kSubBins;
}

std::int64_t LatencyHistogram::upper_edge_ns(int bin) { return lower_edge_ns(bin + 1); }

void LatencyHistogram::record_ns(std::int64_t ns) noexcept {
  if (ns < 0) ns = 0;
  const int b = bin_index(ns);
  if (b < 0)
    ++underflow_;
  else if (b >= kBins)
    ++overflow_;
  else
    ++bins_[static_cast<std::size_t>(b)];
  if (count_ == 0 || ns < min_) min_ = ns;
  if (count_ == 0 || ns > max_) max_ = ns;
  ++count_;
  sum_ = ns > std::numeric_limits<std::int64_t>::max() - sum_ ? std::numeric_limits<std::int64_t>::max() : sum_ + ns;
}

void LatencyHistogram::merge(const LatencyHistogram& o) noexcept {
  if (o.count_ == 0) return;
  for (std::size_t i = 0; i < bins_.size(); ++i) bins_[i] += o.bins_[i];
  underflow_ += o.underflow_;
  overflow_ += o.overflow_;
  min_ = count_ ? std::min(min_, o.min_) : o.min_;
  max_ = count_ ? std::max(max_, o.max_) : o.max_;
  count_ += o.count_;
  sum_ = o.sum_ > std::numeric_limits<std::int64_t>::max() - sum_ ? std::numeric_limits<std::int64_t>::max()
                                                                  : sum_ + o.sum_;
}

std::int64_t LatencyHistogram::percentile_ns(double p) const {
  if (count_ == 0) return 0;
  p = std::clamp(p, 0.0, 100.0);
  auto rank = static_cast<std::uint64_t>(std::ceil(p / 100.0 * static_cast<double>(count_)));
  rank = std::clamp<std::uint64_t>(rank, 1, count_);
  std::uint64_t seen = underflow_;
  if (rank <= seen) return std::min(kMin_ns, max_);
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[static_cast<std::size_t>(b)];
    if (rank <= seen) return std::min(upper_edge_ns(b), max_);
  }
  return max_;  // overflow bin
}

LatencyHistogram::Summary LatencyHistogram::summary() const {
  return Summary{count_,   percentile_ns(50), percentile_ns(90), percentile_ns(99), percentile_ns(99.9),
                 max_ns(), min_ns(),          mean_ns()};
}

std::string format_duration_ns(std::int64_t ns) {
  char buf[32];
  const double v = static_cast<double>(ns);
  if (ns < 1000)
    std::snprintf(buf, sizeof buf, "%lldns", static_cast<long long>(ns));
  else if (ns < 1'000'000)
    std::snprintf(buf, sizeof buf, "%.3gus", v / 1e3);
  else if (ns < 1'000'000'000)
    std::snprintf(buf, sizeof buf, "%.3gms", v / 1e6);
  else
    std::snprintf(buf, sizeof buf, "%.3gs", v / 1e9);
  return buf;
}

std::string LatencyHistogram::to_string() const {
  const Summary s = summary();
  std::string out = "n=" + std::to_string(s.count);
  if (s.count == 0) return out;
  out += " min " + format_duration_ns(s.min_ns) + " p50 " + format_duration_ns(s.p50_ns) + " p90 " +
         format_duration_ns(s.p90_ns) + " p99 " + format_duration_ns(s.p99_ns) + " p99.9 " +
         format_duration_ns(s.p999_ns) + " max " + format_duration_ns(s.max_ns) + " mean " +
         format_duration_ns(static_cast<std::int64_t>(s.mean_ns)) + " (>=100ms: " + std::to_string(overflow_) + ")";
  return out;
}

}  // namespace hddservo::hal::socketcan
