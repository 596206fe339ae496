// Bit counts against hand-computed values (bus_load.hpp has the formulas and their sources).
#include <gtest/gtest.h>

#include "bus_load.hpp"

namespace bl = hddservo::busload;

TEST(BusLoadBits, ClassicWorstCase) {
  // 11-bit: 47 + 8n + floor((34 + 8n - 1) / 4)
  EXPECT_EQ(bl::classic_frame_bits(0, false), 47 + 8);    // floor(33/4) = 8
  EXPECT_EQ(bl::classic_frame_bits(1, false), 55 + 10);   // floor(41/4) = 10
  EXPECT_EQ(bl::classic_frame_bits(8, false), 111 + 24);  // floor(97/4) = 24 -> 135
  // 29-bit: 67 + 8n + floor((54 + 8n - 1) / 4)
  EXPECT_EQ(bl::classic_frame_bits(0, true), 67 + 13);   // floor(53/4) = 13
  EXPECT_EQ(bl::classic_frame_bits(8, true), 131 + 29);  // floor(117/4) = 29 -> 160
  // No stuffing: the bare 47 + 8n / 67 + 8n.
  EXPECT_EQ(bl::classic_frame_bits(8, false, bl::Stuffing::none), 111);
  EXPECT_EQ(bl::classic_frame_bits(8, true, bl::Stuffing::none), 131);
  EXPECT_THROW(bl::classic_frame_bits(9, false), std::invalid_argument);
}

TEST(BusLoadBits, MatchesLinuxLengthH) {
  // include/linux/can/length.h (2023) table of maxima, intermission included.
  EXPECT_EQ(bl::classic_frame_bits(8, false), 135);
  EXPECT_EQ(bl::classic_frame_bits(8, true), 160);
  EXPECT_EQ(bl::classic_frame_bits(8, false, bl::Stuffing::none), 111);
  EXPECT_EQ(bl::classic_frame_bits(8, true, bl::Stuffing::none), 131);
  EXPECT_EQ(bl::fd_frame_bits(64, false).total(), 712);
  EXPECT_EQ(bl::fd_frame_bits(64, true).total(), 736);
  EXPECT_EQ(bl::fd_frame_bits(64, false, true, bl::Stuffing::none).total(), 579);
  EXPECT_EQ(bl::fd_frame_bits(64, true, true, bl::Stuffing::none).total(), 598);
}

TEST(BusLoadBits, FdPhases) {
  // 11-bit id, 8 bytes: nominal SOF..BRS 17 + floor(16/4) = 4 stuff + 13 tail = 34;
  // data: ESI+DLC 5 + 64 + (floor((22+64-1)/4) = 21) - 4 stuff + stuff count 4 + CRC17 + 6 FSB = 113.
  auto b = bl::fd_frame_bits(8, false);
  EXPECT_EQ(b.nominal, 34);
  EXPECT_EQ(b.data, 113);
  // 0 bytes: data 5 + 0 + (floor(21/4) = 5) - 4 + 4 + 17 + 6 = 33
  b = bl::fd_frame_bits(0, false);
  EXPECT_EQ(b.nominal, 34);
  EXPECT_EQ(b.data, 33);
  // 16 bytes (last CRC17): 5 + 128 + (floor(149/4) = 37) - 4 + 4 + 17 + 6 = 193
  EXPECT_EQ(bl::fd_frame_bits(16, false).data, 193);
  // 20 bytes (first CRC21): 5 + 160 + (floor(181/4) = 45) - 4 + 4 + 21 + 7 = 238
  EXPECT_EQ(bl::fd_frame_bits(20, false).data, 238);
  // 64 bytes: 5 + 512 + (floor(533/4) = 133) - 4 + 4 + 21 + 7 = 678
  EXPECT_EQ(bl::fd_frame_bits(64, false).data, 678);
  // 29-bit id: nominal 36 + floor(35/4) = 8 stuff + 13 = 57; 8 bytes data:
  // 5 + 64 + (floor((41+64-1)/4) = 26) - 8 + 4 + 17 + 6 = 114
  b = bl::fd_frame_bits(8, true);
  EXPECT_EQ(b.nominal, 57);
  EXPECT_EQ(b.data, 114);
  // Without BRS everything is nominal.
  b = bl::fd_frame_bits(8, false, false);
  EXPECT_EQ(b.nominal, 147);
  EXPECT_EQ(b.data, 0);
  // No dynamic stuffing: nominal 17 + 13 = 30, data 5 + 64 + 4 + 17 + 6 = 96 (fixed stuff bits stay).
  b = bl::fd_frame_bits(8, false, true, bl::Stuffing::none);
  EXPECT_EQ(b.nominal, 30);
  EXPECT_EQ(b.data, 96);
  EXPECT_THROW(bl::fd_frame_bits(9, false), std::invalid_argument);
}

TEST(BusLoad, DefaultHilTraffic) {
  const auto rep = bl::compute_load(bl::hil_traffic(), bl::BusRates{1e6, 5e6});
  ASSERT_EQ(rep.rows.size(), 4u);
  // SAMPLE: 10,000 x 135 bits = 1.35 Mbit/s on classic 1 Mbit/s.
  EXPECT_DOUBLE_EQ(rep.rows[0].classic_bps, 1.35e6);
  EXPECT_DOUBLE_EQ(rep.rows[0].classic_load, 1.35);
  // FD 1M/5M: 34 us + 113 / 5 us = 56.6 us per frame -> 56.6 %.
  EXPECT_NEAR(rep.rows[0].fd_time_s, 56.6e-6, 1e-12);
  EXPECT_NEAR(rep.rows[0].fd_load, 0.566, 1e-9);
  // The telemetry that exists: servoctl stream's default, e and u every 20th sample = 500 groups
  // of 3 eight-byte TELEMETRY frames (0x381) a second.
  EXPECT_EQ(rep.rows[3].entry.id, "0x381");
  EXPECT_EQ(rep.rows[3].entry.payload, 8);
  EXPECT_DOUBLE_EQ(rep.rows[3].entry.rate_hz, 1500);
  EXPECT_EQ(rep.rows[3].classic_frames, 1);
  EXPECT_EQ(rep.rows[3].classic_bits, 135);
  EXPECT_NEAR(rep.classic_load, 21510 * 135 / 1e6, 1e-9);
  EXPECT_NEAR(rep.fd_load, 21510 * 56.6e-6, 1e-9);
  EXPECT_NEAR(rep.classic_capacity_8byte(), 1e6 / 135, 1e-9);  // 7,407 frames/s
  // Data rate for 100 %: 21510 x 113 / (1 - 21510 x 34e-6)
  const auto need = rep.required_data_bps(1.0);
  ASSERT_TRUE(need.has_value());
  EXPECT_NEAR(*need, 21510.0 * 113 / (1 - 21510 * 34e-6), 1e-3);
  // At 30 % no data rate is enough: the nominal phases alone take 73 %.
  EXPECT_FALSE(rep.required_data_bps(0.3).has_value());
  // More signals, a finer decimation: 4 signals every 10th sample = 5000 frames/s.
  const auto t = bl::hil_traffic(1, 10000, 10, 4, 10);
  EXPECT_DOUBLE_EQ(t[3].rate_hz, 5000);
  EXPECT_EQ(bl::hil_traffic(1, 10000, 10, 0, 20).size(), 3u);  // no telemetry
  EXPECT_THROW(bl::hil_traffic(1, 10000, 10, 11, 20), std::invalid_argument);
  EXPECT_THROW(bl::hil_traffic(1, 10000, 10, 2, 0), std::invalid_argument);
}

TEST(BusLoad, NodesScaleAndPaddingAndSplitting) {
  const auto one = bl::compute_load(bl::hil_traffic(1, 10000, 10, 0, 20), bl::BusRates{});
  const auto two = bl::compute_load(bl::hil_traffic(2, 10000, 10, 0, 20), bl::BusRates{});
  EXPECT_EQ(one.rows.size(), 3u);  // no telemetry
  EXPECT_NEAR(two.fd_load, 2 * one.fd_load, 1e-12);
  // 40 bytes: FD pads to 48; classic takes 5 frames.
  const auto r = bl::compute_load({{"X", "", 40, 100, false}}, bl::BusRates{});
  EXPECT_EQ(r.rows[0].fd_length, 48);
  EXPECT_EQ(r.rows[0].classic_frames, 5);
  EXPECT_EQ(r.rows[0].fd_bits.data, bl::fd_frame_bits(48, false).data);
  // 100 bytes: FD 64 + 48 (padded 36); classic 12 x 8 + 4.
  const auto big = bl::compute_load({{"Y", "", 100, 1, false}}, bl::BusRates{});
  EXPECT_EQ(big.rows[0].fd_frames, 2);
  EXPECT_EQ(big.rows[0].fd_bits.total(), bl::fd_frame_bits(64, false).total() + bl::fd_frame_bits(48, false).total());
  EXPECT_EQ(big.rows[0].classic_frames, 13);
  EXPECT_EQ(big.rows[0].classic_bits, 12 * 135 + bl::classic_frame_bits(4, false));
}

TEST(BusLoad, ReportSaysWhatDoesNotFit) {
  const auto rep = bl::compute_load(bl::hil_traffic(), bl::BusRates{});
  const std::string text = bl::render_report(rep, false);
  EXPECT_NE(text.find("Classic CAN at 1 Mbit/s: 290 % - does NOT fit"), std::string::npos) << text;
  EXPECT_NE(text.find("7,407 8-byte frames/s"), std::string::npos) << text;
  EXPECT_NE(text.find("CAN FD at 1 Mbit/s + 5 Mbit/s: 122 % - does NOT fit"), std::string::npos) << text;
  EXPECT_NE(text.find("For 100 % load CAN FD needs a data phase of 9.05 Mbit/s"), std::string::npos) << text;
  const std::string md = bl::render_report(rep, true);
  EXPECT_NE(md.find("| frame | id |"), std::string::npos) << md;
  EXPECT_NE(md.find("| SAMPLE (plant->fw) | 0x101 | 8 | 10,000 | 135 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| TELEMETRY (stream) | 0x381 | 8 | 1,500 | 135 |"), std::string::npos) << md;
}

TEST(BusLoad, ParseRate) {
  EXPECT_DOUBLE_EQ(bl::parse_rate("1M"), 1e6);
  EXPECT_DOUBLE_EQ(bl::parse_rate("500k"), 5e5);
  EXPECT_DOUBLE_EQ(bl::parse_rate("2000000"), 2e6);
  EXPECT_DOUBLE_EQ(bl::parse_rate("2.5M"), 2.5e6);
  EXPECT_THROW(bl::parse_rate("fast"), std::invalid_argument);
  EXPECT_THROW(bl::parse_rate("5G"), std::invalid_argument);
  EXPECT_THROW(bl::parse_rate("0"), std::invalid_argument);
}
