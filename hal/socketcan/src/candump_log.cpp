// candump log writer and reader. The line format is can-utils' lib.c sprint_canframe() behind
// candump.c's "(%010lu.%06lu) %*s %s%s\n"; the parser accepts what lib.c's parse_canframe()
// accepts for the frame types a hal::CanFrame can carry (plus remote and error frames as records).
#include "hal/socketcan/candump_log.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <utility>

#include "hal/socketcan/can_socket.hpp"  // SocketCanError

namespace hddservo::hal::socketcan {

namespace {

constexpr std::uint32_t kErrFlag = 0x20000000u;  // CAN_ERR_FLAG
constexpr std::uint32_t kSffMask = 0x7FFu;
constexpr std::uint32_t kEffMask = 0x1FFFFFFFu;
constexpr std::uint8_t kBrs = 0x01, kEsi = 0x02, kFdf = 0x04;
constexpr char kHex[] = "0123456789ABCDEF";

char* put_hex(char* p, std::uint32_t v, int digits) {
  for (int i = digits - 1; i >= 0; --i) *p++ = kHex[(v >> (4 * i)) & 0xF];
  return p;
}

char* put_dec(char* p, std::uint64_t v, int min_digits) {
  char tmp[24];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0);
  while (n < min_digits) tmp[n++] = '0';
  while (n > 0) *p++ = tmp[--n];
  return p;
}

bool valid_interface(std::string_view s) {
  if (s.empty() || s.size() > 15) return false;
  for (char c : s)
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '#' || c == '(' || c == ')') return false;
  return true;
}

bool valid_data_frame(const CanFrame& f) {
  if (f.id > (f.extended ? kEffMask : kSffMask)) return false;
  if (!f.fd) return f.length <= 8 && !f.bit_rate_switch;
  return f.length <= 64 && fd_padded_length(f.length) == f.length;
}

std::size_t format_impl(char* out, std::int64_t ts_ns, std::string_view iface, const CanFrame& f, LogFrameKind kind,
                        std::uint8_t fd_flags, char direction) {
  if (!valid_interface(iface)) return 0;
  switch (kind) {
    case LogFrameKind::data:
      if (!valid_data_frame(f)) return 0;
      break;
    case LogFrameKind::remote:
      if (f.fd || f.length > 8 || f.id > (f.extended ? kEffMask : kSffMask)) return 0;
      break;
    case LogFrameKind::error:
      if (f.fd || f.length > 8 || f.id > kEffMask) return 0;
      break;
  }
  if (ts_ns < 0) ts_ns = 0;
  const auto ts = static_cast<std::uint64_t>(ts_ns);
  char* p = out;
  *p++ = '(';
  p = put_dec(p, ts / 1'000'000'000u, 10);
  *p++ = '.';
  p = put_dec(p, (ts % 1'000'000'000u) / 1000u, 6);
  *p++ = ')';
  *p++ = ' ';
  std::memcpy(p, iface.data(), iface.size());
  p += iface.size();
  *p++ = ' ';
  if (kind == LogFrameKind::error) {
    p = put_hex(p, (f.id & kEffMask) | kErrFlag, 8);
  } else if (f.extended) {
    p = put_hex(p, f.id, 8);
  } else {
    p = put_hex(p, f.id, 3);
  }
  *p++ = '#';
  if (kind == LogFrameKind::remote) {
    *p++ = 'R';
    if (f.length > 0) *p++ = kHex[f.length];
  } else {
    if (f.fd) {
      *p++ = '#';
      *p++ = kHex[static_cast<std::uint8_t>((fd_flags & kEsi) | kFdf | (f.bit_rate_switch ? kBrs : 0))];
    }
    for (std::size_t i = 0; i < f.length; ++i) {
      *p++ = kHex[f.data[i] >> 4];
      *p++ = kHex[f.data[i] & 0xF];
    }
  }
  if (direction == 'T' || direction == 'R') {
    *p++ = ' ';
    *p++ = direction;
  }
  *p++ = '\n';
  return static_cast<std::size_t>(p - out);
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

bool all_digits(std::string_view s) {
  if (s.empty()) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  return true;
}

bool fail(std::string& error, std::string msg) {
  error = std::move(msg);
  return false;
}

// A piece of the line for an error message, cut at 32 characters: the message names what is
// wrong without repeating a whole (possibly huge) line.
std::string excerpt(std::string_view text) {
  constexpr std::size_t kMax = 32;
  return text.size() <= kMax ? std::string(text) : std::string(text.substr(0, kMax)) + "...";
}

}  // namespace

std::size_t format_candump_line(char* out, std::int64_t timestamp_ns, std::string_view interface,
                                const CanFrame& frame) {
  return format_impl(out, timestamp_ns, interface, frame, LogFrameKind::data, 0, 0);
}

std::size_t format_candump_line(char* out, const LogRecord& r) {
  return format_impl(out, r.timestamp_ns, r.interface, r.frame, r.kind, r.fd_flags, r.direction);
}

std::string format_candump_line(const LogRecord& r) {
  char buf[kCandumpMaxLine];
  return std::string(buf, format_candump_line(buf, r));
}

bool parse_candump_line(std::string_view line, LogRecord& rec, std::string& error) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  LogRecord r;

  // (seconds.fraction)
  if (line.empty() || line.front() != '(') return fail(error, "expected '(' and a timestamp");
  const std::size_t close = line.find(')');
  if (close == std::string_view::npos) return fail(error, "timestamp without ')'");
  const std::string_view stamp = line.substr(1, close - 1);
  const std::size_t dot = stamp.find('.');
  if (dot == std::string_view::npos) return fail(error, "timestamp without '.'");
  const std::string_view sec = stamp.substr(0, dot), frac = stamp.substr(dot + 1);
  if (!all_digits(sec) || sec.empty()) return fail(error, "bad timestamp seconds '" + excerpt(sec) + "'");
  if (!all_digits(frac) || frac.size() > 9) return fail(error, "bad timestamp fraction '" + excerpt(frac) + "'");
  // The time is kept as int64 nanoseconds: at most 9223372036.854775807 s (year 2262).
  constexpr std::int64_t kMaxSeconds = INT64_MAX / 1'000'000'000;
  std::int64_t s = 0, ns = 0;
  for (char c : sec) {
    s = s * 10 + (c - '0');
    if (s > kMaxSeconds) break;
  }
  for (std::size_t i = 0; i < 9; ++i) ns = ns * 10 + (i < frac.size() ? frac[i] - '0' : 0);
  if (s > kMaxSeconds || (s == kMaxSeconds && ns > INT64_MAX % 1'000'000'000))
    return fail(error, "timestamp " + excerpt(stamp) +
                           " s is out of range: the log's time is int64 nanoseconds, at most 9223372036.854775807 s");
  r.timestamp_ns = s * 1'000'000'000 + ns;

  // " <interface> <frame>[ T|R]"; candump pads the interface name on the left with spaces.
  std::string_view rest = line.substr(close + 1);
  if (rest.empty() || rest.front() != ' ') return fail(error, "expected a space after the timestamp");
  while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
  const std::size_t sp = rest.find(' ');
  const std::string_view iface = rest.substr(0, sp);
  if (!valid_interface(iface)) return fail(error, "bad interface name '" + excerpt(iface) + "'");
  r.interface = std::string(iface);
  if (sp == std::string_view::npos) return fail(error, "no frame after the interface name");
  rest = rest.substr(sp + 1);
  std::string_view frame = rest.substr(0, rest.find(' '));
  std::string_view tail = frame.size() < rest.size() ? rest.substr(frame.size()) : std::string_view{};
  if (!tail.empty()) {
    if (tail == " T" || tail == " R")
      r.direction = tail[1];
    else
      return fail(error, "unexpected text after the frame: '" + excerpt(tail) + "'");
  }

  // <id>#...
  const std::size_t hash = frame.find('#');
  if (hash == std::string_view::npos) return fail(error, "frame without '#'");
  const std::string_view id = frame.substr(0, hash);
  if (id.size() != 3 && id.size() != 8)
    return fail(error, "CAN id '" + excerpt(id) + "' must have 3 (11-bit) or 8 (29-bit) hex digits");
  std::uint32_t idv = 0;
  for (char c : id) {
    const int h = hex_value(c);
    if (h < 0) return fail(error, "CAN id '" + excerpt(id) + "' is not hex");
    idv = (idv << 4) | static_cast<std::uint32_t>(h);
  }
  CanFrame& f = r.frame;
  if (id.size() == 3) {
    if (idv > kSffMask) return fail(error, "11-bit CAN id " + excerpt(id) + " is above 7FF");
    f.id = idv;
  } else if (idv & kErrFlag) {
    if (idv & 0xC0000000u) return fail(error, "error frame id " + excerpt(id) + " has EFF/RTR bits set");
    r.kind = LogFrameKind::error;
    f.id = idv & kEffMask;
  } else {
    if (idv > kEffMask) return fail(error, "29-bit CAN id " + excerpt(id) + " is above 1FFFFFFF");
    f.id = idv;
    f.extended = true;
  }

  std::string_view body = frame.substr(hash + 1);
  std::size_t max_len = 8;
  if (!body.empty() && body.front() == '#') {  // CAN FD
    if (r.kind == LogFrameKind::error) return fail(error, "an error frame cannot be CAN FD");
    if (body.size() < 2) return fail(error, "CAN FD frame without its flags nibble");
    const int flags = hex_value(body[1]);
    if (flags < 0) return fail(error, "bad CAN FD flags nibble '" + std::string(1, body[1]) + "'");
    f.fd = true;
    r.fd_flags = static_cast<std::uint8_t>(flags);
    f.bit_rate_switch = (flags & kBrs) != 0;
    body.remove_prefix(2);
    max_len = 64;
  } else if (!body.empty() && (body.front() == 'R' || body.front() == 'r')) {
    if (r.kind == LogFrameKind::error) return fail(error, "an error frame cannot be a remote frame");
    r.kind = LogFrameKind::remote;
    body.remove_prefix(1);
    if (!body.empty()) {
      const int dlc = hex_value(body.front());
      if (body.size() != 1 || dlc < 0 || dlc > 8) return fail(error, "bad remote frame DLC '" + excerpt(body) + "'");
      f.length = static_cast<std::uint8_t>(dlc);
    }
    rec = std::move(r);
    return true;
  }

  // Data bytes: pairs of hex digits, optionally separated by '.'; classic frames may end in
  // "_<dlc>" (a DLC of 9..F on an 8-byte frame, can-utils' len8_dlc), which is accepted and dropped.
  std::size_t n = 0;
  std::size_t i = 0;
  while (i < body.size()) {
    if (body[i] == '.') {
      ++i;
      continue;
    }
    if (body[i] == '_' && !f.fd && n == 8 && i + 2 == body.size() && hex_value(body[i + 1]) > 8) break;
    if (i + 1 >= body.size()) return fail(error, "odd number of hex digits in the data");
    const int hi = hex_value(body[i]), lo = hex_value(body[i + 1]);
    if (hi < 0 || lo < 0) return fail(error, "data '" + excerpt(body) + "' is not hex");
    if (n == max_len)
      return fail(error, std::string(f.fd ? "CAN FD" : "classic CAN") + " data longer than " + std::to_string(max_len) +
                             " bytes");
    f.data[n++] = static_cast<std::uint8_t>(hi << 4 | lo);
    i += 2;
  }
  f.length = static_cast<std::uint8_t>(n);
  if (f.fd && fd_padded_length(f.length) != f.length)
    return fail(error, "CAN FD length " + std::to_string(n) + " is not one a DLC encodes (0..8,12,16,20,24,32,48,64)");
  if (r.kind == LogFrameKind::error && n != 8) return fail(error, "an error frame has 8 data bytes");
  rec = std::move(r);
  return true;
}

CandumpParseError::CandumpParseError(std::string source, std::size_t line, const std::string& reason,
                                     std::string_view text)
    : std::runtime_error(source + ":" + std::to_string(line) + ": " + reason + ": '" +
                         std::string(text.substr(0, 200)) + "'"),
      line_(line),
      reason_(reason) {}

// ---- writer ----

CandumpLog::CandumpLog(int fd, bool owned, std::size_t buffer_bytes, std::string name)
    : fd_(fd), owned_(owned), name_(std::move(name)), buffer_(std::max(buffer_bytes, 4 * kCandumpMaxLine)) {}

CandumpLog::CandumpLog(const std::string& path, std::size_t buffer_bytes) : CandumpLog(-1, true, buffer_bytes, path) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    throw SocketCanError(err, path + ": open: " + std::error_code(err, std::generic_category()).message());
  }
}

CandumpLog CandumpLog::to_fd(int fd, std::size_t buffer_bytes) {
  return CandumpLog(fd, false, buffer_bytes, "fd " + std::to_string(fd));
}

CandumpLog::CandumpLog(CandumpLog&& o) noexcept
    : fd_(std::exchange(o.fd_, -1)),
      owned_(o.owned_),
      name_(std::move(o.name_)),
      buffer_(std::move(o.buffer_)),
      used_(std::exchange(o.used_, 0)),
      lines_(o.lines_),
      syscalls_(o.syscalls_) {}

CandumpLog::~CandumpLog() {
  try {
    close();
  } catch (...) {  // a destructor cannot report; close() explicitly to see the error
  }
}

void CandumpLog::flush() {
  std::size_t done = 0;
  while (done < used_) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, used_ - done);
    ++syscalls_;
    if (n < 0) {
      const int err = errno;
      if (err == EINTR) continue;
      // Keep what was not written, so a later flush can retry.
      std::memmove(buffer_.data(), buffer_.data() + done, used_ - done);
      used_ -= done;
      throw SocketCanError(err, name_ + ": write: " + std::error_code(err, std::generic_category()).message());
    }
    done += static_cast<std::size_t>(n);
  }
  used_ = 0;
}

void CandumpLog::close() {
  if (fd_ < 0) return;
  flush();
  if (owned_) {
    const int fd = std::exchange(fd_, -1);
    if (::close(fd) < 0) {
      const int err = errno;
      throw SocketCanError(err, name_ + ": close: " + std::error_code(err, std::generic_category()).message());
    }
  } else {
    fd_ = -1;
  }
}

char* CandumpLog::reserve_line() {
  if (fd_ < 0) return nullptr;
  if (buffer_.size() - used_ < kCandumpMaxLine) flush();
  return buffer_.data() + used_;
}

bool CandumpLog::write(std::int64_t timestamp_ns, std::string_view interface, const CanFrame& frame) {
  char* p = reserve_line();
  if (p == nullptr) return false;
  const std::size_t n = format_candump_line(p, timestamp_ns, interface, frame);
  used_ += n;
  lines_ += n != 0;
  return n != 0;
}

bool CandumpLog::write(const LogRecord& record) {
  char* p = reserve_line();
  if (p == nullptr) return false;
  const std::size_t n = format_candump_line(p, record);
  used_ += n;
  lines_ += n != 0;
  return n != 0;
}

// ---- reader ----

CandumpLogReader::CandumpLogReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {}

bool CandumpLogReader::next(LogRecord& record) {
  while (std::getline(in_, text_)) {
    ++line_;
    std::string_view t = text_;
    while (!t.empty() && (t.back() == '\r' || t.back() == ' ' || t.back() == '\t')) t.remove_suffix(1);
    if (t.empty() || t.front() == '#' || t.starts_with("DROPCOUNT:")) continue;
    std::string error;
    if (!parse_candump_line(t, record, error)) throw CandumpParseError(source_, line_, error, t);
    return true;
  }
  return false;
}

std::vector<LogRecord> read_candump_log(std::istream& in, const std::string& source) {
  CandumpLogReader reader(in, source);
  std::vector<LogRecord> out;
  LogRecord r;
  while (reader.next(r)) out.push_back(r);
  return out;
}

std::vector<LogRecord> read_candump_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    const int err = errno != 0 ? errno : ENOENT;
    throw SocketCanError(err, path + ": open: " + std::error_code(err, std::generic_category()).message());
  }
  return read_candump_log(in, path);
}

}  // namespace hddservo::hal::socketcan
