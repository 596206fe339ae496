// The CAN edge of the parameter service (protocol/param_frames.hpp): one request frame in, one
// response frame out (drive layer: above app/ and the HAL's value types). Used by every drive build - ServoApp::service() on the MCUs and FirmwareNode
// (servo-fw) on Linux - so both answer byte for byte alike. Background context only.
#pragma once

#include <cstdint>

#include "app/param_service.hpp"
#include "hal/can_frame.hpp"
#include "protocol/frames.hpp"
#include "protocol/param_frames.hpp"
#include "security/unlock_service.hpp"

namespace hddservo::drive {

// A request addressed to this node on 0x600 + node (standard id): a parameter request, or a
// security request when byte 0 is 0x50..0x53 (security/unlock_service.hpp).
constexpr bool is_param_request(const hal::CanFrame& f, std::uint8_t node) {
  return !f.extended && f.id == protocol::frame_id(protocol::kParamRequestBase, node);
}

// The response to a request frame. Every request is answered: a frame that does not decode (FD,
// wrong length, bad padding, unknown command) gets status `malformed`, with the command echoed if
// it is a known one and the sequence number.
[[nodiscard]] inline hal::CanFrame param_response(app::ParamService& service, const hal::CanFrame& request,
                                                  std::uint8_t node, std::uint64_t now_ms) {
  protocol::ParamRequest q;
  protocol::ParamResponse r;
  const auto err =
      request.fd ? protocol::DecodeError::wrong_length : protocol::decode(request.data.data(), request.length, q);
  if (err == protocol::DecodeError::none) {
    r = service.handle(q, now_ms);
  } else {
    // Echo a known command (too short, bad padding); anything else, a response code sent back
    // included, is answered as unknown.
    const std::uint8_t command = request.length > 0 ? request.data[0] : 0;
    r = protocol::ParamResponse{
        protocol::known_command(command) ? static_cast<std::uint8_t>(command | protocol::kResponseFlag)
                                         : protocol::kUnknownCommandResponse,
        request.length > 1 ? request.data[1] : std::uint8_t{0}, params::ParamStatus::malformed, 0, 0};
  }
  hal::CanFrame out{};
  out.id = protocol::frame_id(protocol::kParamResponseBase, node);
  out.length = protocol::kParamFrameLength;
  protocol::encode(r, out.data.data());
  return out;
}

// An UNLOCK_RESPONSE for this node (0x680 + node).
constexpr bool is_unlock_response(const hal::CanFrame& f, std::uint8_t node) {
  return !f.extended && f.id == protocol::frame_id(security::kUnlockResponseBase, node);
}

// The answer to a frame on 0x600 + node or 0x680 + node: security requests and unlock responses
// go to the session, the rest to the parameter service - the routing FirmwareNode (servo-fw) does
// as well. kLockFitted false: no session code at all (an image without a nonce store); every
// security request is answered "open", as servo-fw --no-write-lock does.
template <bool kLockFitted>
[[nodiscard]] hal::CanFrame drive_request_response(app::ParamService& service, security::UnlockSession* lock,
                                                   const hal::CanFrame& request, std::uint8_t node,
                                                   std::uint64_t now_ms) {
  security::SecurityOut o;
  const std::uint8_t length = request.fd ? std::uint8_t{0} : request.length;
  if (is_unlock_response(request, node)) {
    if constexpr (kLockFitted) {
      o = security::handle_unlock_response(lock, request.data.data(), length, now_ms);
    } else {
      o = security::handle_unlock_response_open(request.data.data(), length);
    }
  } else if (!request.fd && security::is_security_request(request.data.data(), request.length)) {
    if constexpr (kLockFitted) {
      o = security::handle_security_request(lock, request.data.data(), length, now_ms);
    } else {
      o = security::handle_security_request_open(request.data.data(), length);
    }
  } else {
    return param_response(service, request, node, now_ms);
  }
  hal::CanFrame out{};
  out.id = protocol::frame_id(o.base, node);
  out.length = o.length;
  for (std::uint8_t i = 0; i < o.length; ++i) out.data[i] = o.data[i];
  return out;
}

}  // namespace hddservo::drive
