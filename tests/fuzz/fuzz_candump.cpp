// libFuzzer target: the candump log parser (hal/socketcan/candump_log.hpp) on arbitrary text.
//
// Input: the bytes as a log, one record per line.
// Invariants (a violation aborts with a message; the sanitizers catch the rest):
//  - parse_candump_line either accepts a line or says why in a short message (<= 200 characters:
//    the message names what is wrong, it does not repeat a huge line);
//  - an accepted record is representable: timestamp >= 0, a valid frame (11/29-bit id in range,
//    classic <= 8 bytes, FD one of the DLC lengths), and writing it and reading that back gives the
//    same text again (format is a fixed point after one pass: the writer keeps microseconds);
//  - read_candump_log over the whole input either returns as many records as accepted lines or
//    throws CandumpParseError (no other exception) naming a line number within the input.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>
#include <string_view>

#include "hal/socketcan/can_socket.hpp"
#include "hal/socketcan/candump_log.hpp"

namespace {
namespace sc = hddservo::hal::socketcan;

[[noreturn]] void broken(const char* what, std::string_view line) {
  std::fprintf(stderr, "fuzz_candump: invariant broken: %s on line '%.*s'\n", what,
               static_cast<int>(line.size() > 200 ? 200 : line.size()), line.data());
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  std::size_t accepted = 0, lines = 0, pos = 0;
  bool any_refused = false;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = text.substr(pos, end - pos);
    const bool last = end == text.size();
    pos = end + 1;
    if (last && line.empty()) break;
    ++lines;
    // The reader's rules (CandumpLogReader::next): trailing CR / blanks off; blank, '#' and
    // DROPCOUNT lines skipped.
    std::string_view trimmed = line;
    while (!trimmed.empty() && (trimmed.back() == '\r' || trimmed.back() == ' ' || trimmed.back() == '\t'))
      trimmed.remove_suffix(1);
    if (trimmed.empty() || trimmed.front() == '#' || trimmed.starts_with("DROPCOUNT:")) continue;
    sc::LogRecord r;
    std::string error;
    if (!sc::parse_candump_line(trimmed, r, error)) {
      if (error.empty() || error.size() > 200) broken("refusal without a short reason", line);
      any_refused = true;
      continue;
    }
    ++accepted;
    if (r.timestamp_ns < 0) broken("negative timestamp", line);
    if (r.kind == sc::LogFrameKind::data && !sc::valid_frame(r.frame)) broken("invalid frame accepted", line);
    const std::string once = sc::format_candump_line(r);
    sc::LogRecord again;
    if (!sc::parse_candump_line(once, again, error)) broken("the writer's own line is refused", once);
    if (sc::format_candump_line(again) != once) broken("write / read / write is not a fixed point", once);
  }
  std::istringstream in{std::string(text)};
  try {
    const auto records = sc::read_candump_log(in, "fuzz.log");
    if (any_refused) broken("read_candump_log accepted what parse_candump_line refused", text.substr(0, 200));
    if (records.size() != accepted) broken("read_candump_log record count", text.substr(0, 200));
  } catch (const sc::CandumpParseError& e) {
    if (!any_refused) broken("read_candump_log refused an accepted log", e.what());
    if (e.line() == 0 || e.line() > lines) broken("CandumpParseError line outside the input", e.what());
  }
  return 0;
}
