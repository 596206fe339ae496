// servo-unlock-response: the answer to a drive's unlock challenge, for plain cansend.
//
//   candump vcan0,281:7FF                     # CHALLENGE from node 1, e.g. 281#1F2E3D4C5B6A7988
//   cansend vcan0 601#5001                    # CHALLENGE_REQUEST, purpose 1 (configure)
//   servo-unlock-response --key-file drive.key --challenge 1F2E3D4C5B6A7988 --device-id 1
//   cansend vcan0 681#<the 16 digits printed>  # UNLOCK_RESPONSE; the ACK comes on 0x581
//
// The key file holds 32 hex digits ('#' comment lines allowed); the key never leaves this host.
// Exit status: hostlib/cli.hpp (0 ok, 2 bad arguments or key file).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <sys/stat.h>

#include "hostlib/cli.hpp"
#include "unlock/unlock_host.hpp"

namespace un = hddservo::unlock;

int main(int argc, char** argv) {
  CLI::App app{
      "Response to a drive's unlock challenge: SipHash-2-4(key, \"HDDSUNLK\" || challenge || device id || purpose)"};
  hddservo::hostlib::setup_cli(app);
  std::string key_file, challenge_hex;
  std::uint32_t device_id = 0;
  unsigned purpose = 1;
  unsigned node = 0;
  app.add_option("--key-file", key_file, "file with the drive's 128-bit key as 32 hex digits")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--challenge", challenge_hex, "the CHALLENGE payload, 16 hex digits in frame order (as candump shows)")
      ->required();
  app.add_option("--device-id", device_id, "the drive's 32-bit device id (its node id on the bench)")->required();
  app.add_option("--purpose", purpose, "1 = configure (parameter writes, commits, mode changes)")
      ->check(CLI::IsMember({1u}));
  app.add_option(
         "--cansend-node", node,
         "print the whole UNLOCK_RESPONSE frame for this node (1..15), e.g. 681#... (default 0: only the response)")
      ->check(CLI::Range(1u, 15u));
  if (const auto status = hddservo::hostlib::parse_cli(app, argc, argv)) return *status;

  struct stat st {};
  if (::stat(key_file.c_str(), &st) == 0 && (st.st_mode & 077) != 0)
    fmt::print(stderr, "servo-unlock-response: warning: {} is readable by group or others (chmod 600 it)\n", key_file);
  std::string error;
  const auto key = un::read_key_file(key_file, &error);
  if (!key) {
    fmt::print(stderr, "servo-unlock-response: {}\n", error);
    return hddservo::hostlib::code(hddservo::hostlib::Exit::bad_input);
  }
  const auto challenge = un::parse_challenge_hex(challenge_hex);
  if (!challenge) {
    fmt::print(stderr, "servo-unlock-response: the challenge must be 8 bytes as 16 hex digits\n");
    return hddservo::hostlib::code(hddservo::hostlib::Exit::bad_input);
  }
  const un::Tag response = un::compute_response(*key, *challenge, device_id, static_cast<un::Purpose>(purpose));
  if (node != 0)
    fmt::print("{}\n", un::cansend_frame(static_cast<std::uint8_t>(node), response));
  else
    fmt::print("{}\n", un::to_hex(response));
  return 0;
}
