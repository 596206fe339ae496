// servoctl unlock / lock / status: the drive's write lock (docs/security.md). The key stays on
// this host: servoctl asks the drive for a challenge, computes the SipHash-2-4 response from the
// key file and sends only the response.
#include <sys/stat.h>

#include <chrono>
#include <fmt/format.h>

#include "commands.hpp"
#include "persist/param_store.hpp"
#include "security/unlock_service.hpp"
#include "unlock/unlock_host.hpp"

namespace servoctl {
namespace {
using security::SecurityAck;
using security::SecurityCommand;

std::string hex(const std::uint8_t* b, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += fmt::format("{:02x}", b[i]);
  return s;
}

std::string describe(const SecurityAck& a) {
  if (a.unlock_left_100ms == security::kNoWriteLock) return "no write lock fitted (bench drive: writes are open)";
  std::string s = a.unlock_left_100ms
                      ? fmt::format("unlocked, {:.1f} s left before the idle timeout", a.unlock_left_100ms / 10.0)
                      : "locked";
  if (a.failures) s += fmt::format(", {} consecutive wrong response(s)", a.failures);
  if (a.backoff_left_100ms) s += fmt::format(", backing off for {:.1f} s", a.backoff_left_100ms / 10.0);
  return s;
}

void refused_if(const SecurityAck& a, const char* what) {
  if (a.status != params::ParamStatus::ok)
    throw Refused(fmt::format("{}: refused: {}: {}", what, params::to_string(a.status), security::to_string(a.detail)));
}
}  // namespace

void SecurityCommands::add(CLI::App& app) {
  unlock = app.add_subcommand(
      "unlock", "unlock parameter writes: challenge-response with the drive's key (the key never goes on the bus)");
  unlock->add_option("--key-file", key_file, "the drive's key: 32 hex digits ('#' comment lines allowed)")
      ->required()
      ->check(CLI::ExistingFile);
  unlock->add_option("--device-id", device_id, "the drive's device id (default: its node id)")
      ->check(CLI::Range(0LL, 0xFFFFFFFFLL));
  lock = app.add_subcommand("lock", "end the unlock now");
  status = app.add_subcommand("status", "write lock, staged changes, generation, what the drive booted from");
}

bool SecurityCommands::run(Drive& drive) {
  if (unlock->parsed()) {
    struct stat st {};
    if (::stat(key_file.c_str(), &st) == 0 && (st.st_mode & 077) != 0)
      fmt::print(stderr, "servoctl: warning: {} is readable by group or others (chmod 600 it)\n", key_file);
    std::string error;
    const auto key = hddservo::unlock::read_key_file(key_file, &error);
    if (!key) throw std::invalid_argument(error);
    const auto id = device_id >= 0 ? static_cast<std::uint32_t>(device_id) : static_cast<std::uint32_t>(drive.node());
    const auto t0 = std::chrono::steady_clock::now();
    const auto c = drive.ask_security(
        {SecurityCommand::challenge_request, static_cast<std::uint8_t>(security::Purpose::configure)});
    if (!c.is_challenge) {
      refused_if(c.ack, "unlock");
      fmt::print("unlock: {}\n", describe(c.ack));
      return true;
    }
    const security::Tag r = hddservo::unlock::compute_response(*key, c.challenge, id);
    const auto a = drive.send_response(r);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    refused_if(a.ack, "unlock");
    fmt::print("unlocked: {} (challenge {}, response {}, round trip {:.2f} ms)\n", describe(a.ack),
               hex(c.challenge.data(), c.challenge.size()), hex(r.data(), r.size()), ms);
    return true;
  }
  if (lock->parsed()) {
    const auto a = drive.ask_security({SecurityCommand::lock, 0});
    refused_if(a.ack, "lock");
    fmt::print("lock: {}\n", describe(a.ack));
    return true;
  }
  if (status->parsed()) {
    const auto a = drive.ask_security({SecurityCommand::status, 0});
    refused_if(a.ack, "status");
    fmt::print("write lock: {}\n", describe(a.ack));
    const auto g = drive.ask({ParamCommand::state, 0, protocol::kStateGeneral, 0, 0});
    if (g.status != params::ParamStatus::ok) return true;  // a drive without STATE
    if (g.arg & protocol::kStateWriteLock)
      fmt::print("key: {}\n",
                 (g.arg & protocol::kStateDevelopmentKey)
                     ? "the published DEVELOPMENT key (bench only: anyone on the bus can unlock this drive)"
                     : "the drive's own key");
    else
      fmt::print("key: none (no write lock: writes are open to anyone on the bus)\n");
    fmt::print("generation: {}{}\n", g.data, (g.arg & protocol::kStateCommitPending) ? " (a commit is pending)" : "");
    fmt::print("staged changes: {}\n",
               (g.arg & protocol::kStateStagedChanges) ? "yes (commit or discard them)" : "none");
    const auto b = drive.ask({ParamCommand::state, 0, protocol::kStateBoot, 0, 0});
    if (!(g.arg & protocol::kStateStorage) || b.arg == protocol::kNoStorage) {
      fmt::print("storage: none\n");
    } else if (b.arg <= 1) {
      fmt::print("storage: booted from slot {}, generation {}\n", b.arg == 0 ? "A" : "B", b.data);
    } else if (b.arg <= static_cast<std::uint8_t>(persist::LoadStatus::defaults_flash_error)) {
      fmt::print("storage: booted with the table {}\n",
                 persist::to_string(static_cast<persist::LoadStatus>(b.arg)).data());
    }
    return true;
  }
  return false;
}

}  // namespace servoctl
