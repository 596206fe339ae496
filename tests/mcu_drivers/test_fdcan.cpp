// FDCAN driver against a register block and message RAM in host memory.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>

#include "stm32_common/fdcan.hpp"
#include "stm32g4/chip.hpp"

namespace s = hddservo::stm32;
namespace f = hddservo::stm32::fdcan;
using hddservo::hal::CanErrorState;
using hddservo::hal::CanFilter;
using hddservo::hal::CanFrame;
using hddservo::hal::CanSendStatus;

namespace {

struct FdcanFixture : ::testing::Test {
  s::FdcanRegs regs{};
  std::array<std::uint32_t, f::kRamWords> ram{};
  s::FdcanConfigRegs config{};
  s::Fdcan can{{&regs, ram.data(), &config, hddservo::stm32g4::G474::kCanTiming, true}};

  std::uint32_t* tx_element(std::uint32_t index) { return &ram[f::kTxBufferWord + index * f::kElementWords]; }
  std::uint32_t* rx_element(std::uint32_t index) { return &ram[f::kRxFifo0Word + index * f::kElementWords]; }
};

CanFrame frame(std::uint32_t id, std::uint8_t length, bool fd = false, bool brs = false, bool extended = false) {
  CanFrame fr;
  fr.id = id;
  fr.length = length;
  fr.fd = fd;
  fr.bit_rate_switch = brs;
  fr.extended = extended;
  for (std::uint8_t i = 0; i < length && i < fr.data.size(); ++i) fr.data[i] = static_cast<std::uint8_t>(0x10 + i);
  return fr;
}

}  // namespace

TEST_F(FdcanFixture, InitProgramsTimingFiltersFifosAndTheLostMessageInterrupt) {
  ram.fill(0xDEADBEEFu);
  config.CKDIV = 5;
  ASSERT_TRUE(can.init());
  EXPECT_EQ(regs.NBTP, 0x20004210u);
  EXPECT_EQ(regs.DBTP, 0x00800C22u);
  EXPECT_EQ(regs.TDCR, 14u << 8);
  EXPECT_EQ(config.CKDIV, 0u);
  EXPECT_EQ(regs.CCCR & f::kCccrInit, 0u) << "left INIT: on the bus";
  EXPECT_NE(regs.CCCR & f::kCccrFdoe, 0u);
  EXPECT_NE(regs.CCCR & f::kCccrBrse, 0u);
  EXPECT_EQ(regs.CCCR & f::kCccrDar, 0u) << "automatic retransmission stays on";
  EXPECT_EQ(regs.RXGFC, f::kRxgfcRrfs | f::kRxgfcRrfe) << "accept all data frames into FIFO 0, blocking";
  EXPECT_EQ(regs.RXGFC & f::kRxgfcF0om, 0u);
  EXPECT_EQ(regs.TXBC & f::kTxbcTfqm, 0u) << "TX FIFO mode";
  EXPECT_EQ(regs.IE, f::kIrRf0l);
  EXPECT_EQ(regs.ILS, 0u);
  EXPECT_EQ(regs.ILE, f::kIleEint0);
  for (std::uint32_t w : ram) EXPECT_EQ(w, 0u);
}

TEST(FdcanEncoding, FilterElements) {
  EXPECT_EQ(f::std_filter_element({0x101, 0x7F0, false}), (2u << 30) | (1u << 27) | (0x101u << 16) | 0x7F0u);
  const f::ExtFilterWords e = f::ext_filter_element({0x18DAF110u, 0x1FFFFF00u, true});
  EXPECT_EQ(e.f0, (1u << 29) | 0x18DAF110u);
  EXPECT_EQ(e.f1, (2u << 30) | 0x1FFFFF00u);
}

TEST_F(FdcanFixture, SetFiltersWritesElementsAndRejectsTheRest) {
  ASSERT_TRUE(can.init());
  const CanFilter filters[] = {{0x100, 0x780, false}, {0x12345678u, 0x1FFFFFFFu, true}, {0x701, 0x7FF, false}};
  ASSERT_TRUE(can.set_filters(filters, 3));
  EXPECT_EQ(ram[f::kStdFilterWord + 0], f::std_filter_element(filters[0]));
  EXPECT_EQ(ram[f::kStdFilterWord + 1], f::std_filter_element(filters[2]));
  EXPECT_EQ(ram[f::kExtFilterWord + 0], f::ext_filter_element(filters[1]).f0);
  EXPECT_EQ(ram[f::kExtFilterWord + 1], f::ext_filter_element(filters[1]).f1);
  EXPECT_EQ(regs.RXGFC, (1u << 24) | (2u << 16) | (2u << 4) | (2u << 2) | 3u);
  EXPECT_EQ(regs.CCCR & f::kCccrInit, 0u);

  ASSERT_TRUE(can.set_filters(nullptr, 0));
  EXPECT_EQ(regs.RXGFC, (2u << 4) | (2u << 2) | 3u) << "no filters: nothing accepted";

  CanFilter many[29];
  for (std::uint32_t i = 0; i < 29; ++i) many[i] = {i, 0x7FF, false};
  const std::uint32_t before = regs.RXGFC;
  EXPECT_FALSE(can.set_filters(many, 29));
  EXPECT_EQ(regs.RXGFC, before);
  EXPECT_TRUE(can.set_filters(many, 28));
}

TEST_F(FdcanFixture, TxClassicFrameElement) {
  regs.TXFQS = 2u << f::kTxfqsPutPos;
  ASSERT_EQ(can.send(frame(0x123, 8)), CanSendStatus::ok);
  const std::uint32_t* e = tx_element(2);
  EXPECT_EQ(e[0], 0x123u << 18);
  EXPECT_EQ(e[1], 8u << 16) << "classic: no FDF/BRS, DLC 8";
  EXPECT_EQ(e[2], 0x13121110u);
  EXPECT_EQ(e[3], 0x17161514u);
  EXPECT_EQ(regs.TXBAR, 1u << 2);
  EXPECT_EQ(can.counters().tx_frames, 1u);

  regs.TXFQS = 0;
  ASSERT_EQ(can.send(frame(0x1ABCDEF0u, 3, false, false, true)), CanSendStatus::ok);
  EXPECT_EQ(tx_element(0)[0], (1u << 30) | 0x1ABCDEF0u);
  EXPECT_EQ(tx_element(0)[1], 3u << 16);
  EXPECT_EQ(tx_element(0)[2], 0x00121110u);
}

TEST_F(FdcanFixture, TxFdFrameDlcCodesBrsFdfAndPadding) {
  const std::uint8_t lengths[] = {12, 16, 20, 24, 32, 48, 64};
  for (std::uint8_t i = 0; i < 7; ++i) {
    regs.TXFQS = 1u << f::kTxfqsPutPos;
    ASSERT_EQ(can.send(frame(0x181, lengths[i], true, true)), CanSendStatus::ok);
    EXPECT_EQ(tx_element(1)[1], f::kFdf | f::kBrs | (std::uint32_t{9u + i} << 16)) << int(lengths[i]);
    EXPECT_EQ(f::dlc_for_length(lengths[i]), 9 + i);
    EXPECT_EQ(f::length_for_dlc(static_cast<std::uint8_t>(9 + i), true), lengths[i]);
  }
  // FD without bit-rate switch; 10 bytes go out as 12 with zero padding.
  ram.fill(0xFFFFFFFFu);
  regs.TXFQS = 0;
  ASSERT_EQ(can.send(frame(0x181, 10, true, false)), CanSendStatus::ok);
  EXPECT_EQ(tx_element(0)[1], f::kFdf | (9u << 16));
  EXPECT_EQ(tx_element(0)[2], 0x13121110u);
  EXPECT_EQ(tx_element(0)[3], 0x17161514u);
  EXPECT_EQ(tx_element(0)[4], 0x00001918u);
  EXPECT_EQ(tx_element(0)[5], 0xFFFFFFFFu) << "nothing written past the padded length";
}

TEST_F(FdcanFixture, TxRefusals) {
  EXPECT_EQ(can.send(frame(0x800, 1)), CanSendStatus::invalid_frame) << "11-bit id out of range";
  EXPECT_EQ(can.send(frame(0x20000000u, 1, false, false, true)), CanSendStatus::invalid_frame);
  EXPECT_EQ(can.send(frame(0x100, 9)), CanSendStatus::invalid_frame) << "classic > 8 bytes";
  EXPECT_EQ(can.send(frame(0x100, 8, false, true)), CanSendStatus::invalid_frame) << "BRS without FD";
  EXPECT_EQ(can.send(frame(0x100, 65, true)), CanSendStatus::invalid_frame);
  regs.TXFQS = f::kTxfqsFull;
  EXPECT_EQ(can.send(frame(0x100, 8)), CanSendStatus::queue_full);
  EXPECT_EQ(can.counters().tx_dropped, 1u);
  EXPECT_EQ(regs.TXBAR, 0u);
  regs.TXFQS = 0;
  regs.PSR = f::kPsrBo;
  EXPECT_EQ(can.send(frame(0x100, 8)), CanSendStatus::bus_off);
  EXPECT_EQ(can.counters().tx_frames, 0u);

  s::FdcanRegs r2{};
  std::array<std::uint32_t, f::kRamWords> ram2{};
  s::Fdcan classic({&r2, ram2.data(), nullptr, hddservo::stm32g4::G474::kCanTiming, false});
  EXPECT_EQ(classic.send(frame(0x100, 8, true)), CanSendStatus::invalid_frame) << "FD frame on a classic controller";
}

TEST_F(FdcanFixture, RxElementDecoding) {
  CanFrame out;
  EXPECT_FALSE(can.receive(out)) << "empty FIFO";

  std::uint32_t* e = rx_element(1);
  e[0] = 0x7A5u << 18;
  e[1] = (8u << 16) | 0x1234u;  // timestamp ignored
  e[2] = 0x44332211u;
  e[3] = 0x88776655u;
  regs.RXF0S = (1u << f::kRxf0sGetPos) | 1u;
  ASSERT_TRUE(can.receive(out));
  EXPECT_EQ(out.id, 0x7A5u);
  EXPECT_FALSE(out.extended);
  EXPECT_FALSE(out.fd);
  EXPECT_EQ(out.length, 8);
  EXPECT_EQ(out.data[0], 0x11);
  EXPECT_EQ(out.data[7], 0x88);
  EXPECT_EQ(regs.RXF0A, 1u) << "acknowledged the element it read";
  EXPECT_EQ(can.counters().rx_frames, 1u);

  // Extended FD frame with BRS, DLC 13 = 32 bytes.
  e = rx_element(2);
  e[0] = (1u << 30) | 0x1F00BEEFu;
  e[1] = f::kFdf | f::kBrs | (13u << 16);
  for (std::uint32_t w = 0; w < 8; ++w) e[2 + w] = 0x01010101u * w;
  regs.RXF0S = (2u << f::kRxf0sGetPos) | 1u;
  ASSERT_TRUE(can.receive(out));
  EXPECT_TRUE(out.extended);
  EXPECT_EQ(out.id, 0x1F00BEEFu);
  EXPECT_TRUE(out.fd);
  EXPECT_TRUE(out.bit_rate_switch);
  EXPECT_EQ(out.length, 32);
  EXPECT_EQ(out.data[31], 7);
  EXPECT_EQ(out.data[32], 0) << "bytes past the length are zero";
  EXPECT_EQ(regs.RXF0A, 2u);

  // Classic DLC 9..15 means 8 bytes.
  e = rx_element(0);
  e[0] = 0x10u << 18;
  e[1] = 12u << 16;
  regs.RXF0S = 1u;
  ASSERT_TRUE(can.receive(out));
  EXPECT_EQ(out.length, 8);
  EXPECT_FALSE(out.fd);
}

// The G4/G0 FDCAN has 3 TX buffers and 3 FIFO 0 elements, but the index fields are 2 bits: a
// put index of 3 would be written past the instance's message RAM (into the next instance's), a
// get index of 3 would read FIFO 1's first element. A correct controller never reports either;
// the driver refuses them, touches nothing and counts them.
TEST_F(FdcanFixture, IndicesOutsideTheThreeElementsAreRefusedAndCounted) {
  ram.fill(0x5A5A5A5Au);
  const auto before = ram;
  regs.TXFQS = 3u << f::kTxfqsPutPos;
  EXPECT_EQ(can.send(frame(0x123, 8)), CanSendStatus::queue_full);
  EXPECT_EQ(regs.TXBAR, 0u) << "nothing requested";
  EXPECT_EQ(ram, before) << "nothing written";
  EXPECT_EQ(can.counters().tx_dropped, 1u);
  EXPECT_EQ(can.index_faults(), 1u);

  regs.RXF0S = (3u << f::kRxf0sGetPos) | 1u;
  regs.RXF0A = 0xFFFFFFFFu;
  CanFrame out;
  EXPECT_FALSE(can.receive(out));
  EXPECT_EQ(regs.RXF0A, 0xFFFFFFFFu) << "nothing acknowledged";
  EXPECT_EQ(can.counters().rx_frames, 0u);
  EXPECT_EQ(can.index_faults(), 2u);

  regs.TXFQS = 2u << f::kTxfqsPutPos;
  EXPECT_EQ(can.send(frame(0x123, 8)), CanSendStatus::ok) << "a valid index after a fault works";
  EXPECT_EQ(can.index_faults(), 2u);
}

TEST_F(FdcanFixture, FullRxFifoLostMessagesAreCounted) {
  ASSERT_TRUE(can.init());
  regs.IR = 0;
  can.on_interrupt();
  EXPECT_EQ(can.counters().rx_overruns, 0u);
  // FIFO full (3 elements) and a fourth frame lost: the hardware sets RF0L.
  regs.RXF0S = f::kRxf0sFull | f::kRxf0sLost | 3u;
  regs.IR = f::kIrRf0l | f::kIrRf0f;
  can.on_interrupt();
  EXPECT_EQ(can.counters().rx_overruns, 1u);
  EXPECT_EQ(regs.IR, f::kIrRf0l) << "write-1-to-clear of RF0L only";
  regs.IR = f::kIrRf0l;
  can.on_interrupt();
  EXPECT_EQ(can.counters().rx_overruns, 2u);
  // The three stored frames are still read (blocking mode: nothing overwritten).
  for (std::uint32_t i = 0; i < 3; ++i) rx_element(i)[1] = 1u << 16;
  CanFrame out;
  for (std::uint32_t i = 0; i < 3; ++i) {
    regs.RXF0S = (i << f::kRxf0sGetPos) | (3u - i);
    ASSERT_TRUE(can.receive(out));
  }
  EXPECT_EQ(can.counters().rx_frames, 3u);
}

TEST(FdcanErrors, StateFromPsr) {
  EXPECT_EQ(f::error_state_from_psr(0x00000707u), CanErrorState::active);  // LEC/DLEC "no change"
  EXPECT_EQ(f::error_state_from_psr(f::kPsrEw), CanErrorState::warning);
  EXPECT_EQ(f::error_state_from_psr(f::kPsrEw | f::kPsrEp), CanErrorState::passive);
  EXPECT_EQ(f::error_state_from_psr(f::kPsrEw | f::kPsrEp | f::kPsrBo), CanErrorState::bus_off);
  EXPECT_EQ(f::error_state_from_psr(f::kPsrBo), CanErrorState::bus_off);
}

TEST(FdcanErrors, CountersFromEcr) {
  const f::ErrorCounters c = f::decode_ecr((5u << 16) | f::kEcrRp | (127u << 8) | 200u);
  EXPECT_EQ(c.tec, 200u);
  EXPECT_EQ(c.rec, 127u);
  EXPECT_TRUE(c.receive_passive);
  EXPECT_EQ(c.logged, 5u);
}

TEST_F(FdcanFixture, ErrorStateCountersAndBusOffRecovery) {
  regs.PSR = f::kPsrEw | f::kPsrEp;
  EXPECT_EQ(can.error_state(), CanErrorState::passive);
  regs.ECR = (3u << 16) | 130u;
  EXPECT_EQ(can.error_counters().tec, 130u);
  CanFrame out;
  EXPECT_FALSE(can.receive(out));
  EXPECT_EQ(can.counters().error_frames, 3u) << "CEL accumulated";
  regs.ECR = 0;
  // Bus-off: the controller set INIT; receive() clears it to start the recovery sequence.
  regs.PSR = f::kPsrBo;
  regs.CCCR = f::kCccrInit | f::kCccrFdoe;
  EXPECT_EQ(can.error_state(), CanErrorState::bus_off);
  EXPECT_FALSE(can.receive(out));
  EXPECT_EQ(regs.CCCR & f::kCccrInit, 0u);
  EXPECT_NE(regs.CCCR & f::kCccrFdoe, 0u);
}
