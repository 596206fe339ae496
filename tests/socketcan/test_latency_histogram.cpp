#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "hal/socketcan/latency_histogram.hpp"

namespace sc = hddservo::hal::socketcan;
using H = sc::LatencyHistogram;

TEST(LatencyHistogram, BinGeometry) {
  EXPECT_EQ(H::bin_index(999), -1);
  EXPECT_EQ(H::bin_index(1000), 0);
  EXPECT_EQ(H::bin_index(1031), 0);  // 1000 + 31.25 is the next edge
  EXPECT_EQ(H::bin_index(1032), 1);
  EXPECT_EQ(H::bin_index(1999), 31);
  EXPECT_EQ(H::bin_index(2000), 32);
  EXPECT_EQ(H::bin_index(99'999'999), H::bin_index(99'999'999));
  EXPECT_LT(H::bin_index(99'999'999), H::kBins);
  EXPECT_EQ(H::bin_index(100'000'000), H::kBins);
  // Every value falls inside its bin's edges, and bins are at most 1/32 of their lower edge wide.
  std::mt19937_64 rng(1);
  for (int i = 0; i < 100000; ++i) {
    const auto v = static_cast<std::int64_t>(1000 + rng() % 99'999'000);
    const int b = H::bin_index(v);
    ASSERT_GE(v, H::lower_edge_ns(b)) << v;
    ASSERT_LT(v, H::upper_edge_ns(b)) << v;
    ASSERT_LE(H::upper_edge_ns(b) - H::lower_edge_ns(b), H::lower_edge_ns(b) / 32 + 1) << b;
  }
  for (int b = 0; b + 1 < H::kBins; ++b) ASSERT_EQ(H::upper_edge_ns(b), H::lower_edge_ns(b + 1));
}

TEST(LatencyHistogram, EmptyIsZero) {
  H h;
  EXPECT_EQ(h.count(), 0u);
  EXPECT_EQ(h.percentile_ns(50), 0);
  EXPECT_EQ(h.max_ns(), 0);
  EXPECT_EQ(h.to_string(), "n=0");
}

TEST(LatencyHistogram, PercentilesOfOneToThousandMicroseconds) {
  H h;
  for (int us = 1; us <= 1000; ++us) h.record_ns(us * 1000LL);
  EXPECT_EQ(h.count(), 1000u);
  EXPECT_EQ(h.min_ns(), 1000);
  EXPECT_EQ(h.max_ns(), 1'000'000);
  EXPECT_DOUBLE_EQ(h.mean_ns(), 500'500.0);
  // Nearest rank: p50 -> 500 us, p90 -> 900 us, p99 -> 990 us, p99.9 -> 999 us; reported as the
  // bin's upper edge: never below the true value, at most one bin (3.1 %) above.
  const std::pair<double, double> expect[] = {{50, 500e3}, {90, 900e3}, {99, 990e3}, {99.9, 999e3}, {100, 1000e3}};
  for (auto [p, v] : expect) {
    const auto got = static_cast<double>(h.percentile_ns(p));
    EXPECT_GE(got, v) << p;
    EXPECT_LE(got, v * (1 + 1.0 / 32) + 1) << p;
  }
  EXPECT_EQ(h.percentile_ns(100), 1'000'000);  // capped at the exact max
}

TEST(LatencyHistogram, MatchesSortedDataWithinOneBin) {
  std::mt19937_64 rng(7);
  std::lognormal_distribution<double> dist(std::log(100e3), 0.8);  // around 100 us
  H h;
  std::vector<std::int64_t> v;
  for (int i = 0; i < 200000; ++i) {
    const auto x = static_cast<std::int64_t>(dist(rng));
    v.push_back(x);
    h.record_ns(x);
  }
  std::sort(v.begin(), v.end());
  for (double p : {50.0, 90.0, 99.0, 99.9}) {
    const auto rank = static_cast<std::size_t>(std::ceil(p / 100 * static_cast<double>(v.size())));
    const auto exact = static_cast<double>(v[rank - 1]);
    const auto got = static_cast<double>(h.percentile_ns(p));
    EXPECT_GE(got, exact) << p;
    EXPECT_LE(got, exact * (1 + 1.0 / 32) + 1) << p;
  }
  EXPECT_EQ(h.max_ns(), v.back());
}

TEST(LatencyHistogram, UnderflowOverflowAndMerge) {
  H a, b;
  a.record_ns(-5);           // counts as 0
  a.record_ns(500);          // < 1 us
  b.record_ns(250'000'000);  // >= 100 ms
  b.record(std::chrono::microseconds(20));
  EXPECT_EQ(a.underflow(), 2u);
  EXPECT_EQ(a.percentile_ns(100), 500);  // underflow bin reports min(1 us, max)
  EXPECT_EQ(b.overflow(), 1u);
  EXPECT_EQ(b.percentile_ns(100), 250'000'000);  // overflow reports the exact max
  a.merge(b);
  EXPECT_EQ(a.count(), 4u);
  EXPECT_EQ(a.min_ns(), 0);
  EXPECT_EQ(a.max_ns(), 250'000'000);
  EXPECT_EQ(a.overflow(), 1u);
  EXPECT_GE(a.percentile_ns(75), 20'000);
  a.reset();
  EXPECT_EQ(a.count(), 0u);
}

TEST(LatencyHistogram, FixedSizeAndPrintable) {
  static_assert(sizeof(H) < 8 * 1024, "fixed memory, a few KiB");
  H h;
  for (int i = 0; i < 100; ++i) h.record_ns(100'000 + i * 100);
  const std::string s = h.to_string();
  EXPECT_NE(s.find("n=100"), std::string::npos) << s;
  EXPECT_NE(s.find("p50 "), std::string::npos) << s;
  EXPECT_NE(s.find("p99.9 "), std::string::npos) << s;
  EXPECT_NE(s.find("max 110us"), std::string::npos) << s;
  EXPECT_EQ(sc::format_duration_ns(850), "850ns");
  EXPECT_EQ(sc::format_duration_ns(1'020'000), "1.02ms");
}
