// The one send-and-wait of servoctl (parameter, security and telemetry requests alike): send a
// request, then hand every frame that arrives to `accept` until it takes one as the answer, or
// throw NoAnswer when the timeout passes.
#pragma once

#include <fmt/format.h>

#include <chrono>
#include <cstdint>

#include "hal/socketcan/can_socket.hpp"
#include "hostlib/cli.hpp"

namespace servoctl {

template <class Accept>
void send_and_wait(hddservo::hal::socketcan::CanSocket& can, const hddservo::hal::CanFrame& request, std::uint8_t node,
                   std::chrono::milliseconds timeout, Accept&& accept) {
  using hddservo::hostlib::NoAnswer;
  if (can.send(request) != hddservo::hal::CanSendStatus::ok)
    throw NoAnswer(fmt::format("{}: could not send the request", can.interface_name()));
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = deadline - std::chrono::steady_clock::now();
    hddservo::hal::CanFrame in;
    if (left <= std::chrono::nanoseconds::zero() ||
        !can.receive_wait(in, std::chrono::duration_cast<std::chrono::nanoseconds>(left)))
      throw NoAnswer(fmt::format("no answer from node {} on {} within {} ms: is the drive (servo-fw) running?", node,
                                 can.interface_name(), timeout.count()));
    if (accept(in)) return;
  }
}

}  // namespace servoctl
