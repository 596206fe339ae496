#include "unlock/unlock_host.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "security/unlock_frames.hpp"

namespace hddservo::unlock {

namespace {
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
void set(std::string* error, const std::string& what) {
  if (error) *error = what;
}
}  // namespace

// Errors name the line and what is wrong with it, never its text: a near-miss key line is most of
// the secret, and error messages end up in logs and bug reports.
std::optional<DeviceKey> parse_key_text(std::string_view text, std::string* error) {
  std::string_view digits;
  std::size_t key_line = 0;
  std::size_t line_number = 0;
  std::size_t pos = 0;
  while (pos <= text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_number;
    while (!line.empty() && is_space(line.front())) line.remove_prefix(1);
    while (!line.empty() && is_space(line.back())) line.remove_suffix(1);
    if (line.empty() || line.front() == '#') continue;
    if (key_line != 0) {
      set(error, "line " + std::to_string(line_number) + ": a second key line (the key is on line " +
                     std::to_string(key_line) + "; one key per file)");
      return std::nullopt;
    }
    digits = line;
    key_line = line_number;
  }
  if (key_line == 0) {
    set(error, "no key in the file");
    return std::nullopt;
  }
  auto key = security::parse_key_hex(digits);
  if (!key) {
    const std::string where = "line " + std::to_string(key_line) + ": ";
    std::size_t bad = 0;
    while (bad < digits.size() && security::hex_digit(digits[bad])) ++bad;
    if (bad < digits.size())
      set(error,
          where + "character " + std::to_string(bad + 1) + " is not a hex digit (the key is 32 hex digits, 128 bits)");
    else
      set(error,
          where + "the key must be exactly 32 hex digits (128 bits), this line has " + std::to_string(digits.size()));
  }
  return key;
}

std::optional<DeviceKey> read_key_file(const std::string& path, std::string* error) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    set(error, "cannot open key file " + path);
    return std::nullopt;
  }
  std::ostringstream text;
  text << in.rdbuf();
  std::string why;
  auto key = parse_key_text(text.str(), &why);
  if (!key) set(error, path + ": " + why);
  return key;
}

std::optional<Challenge> parse_challenge_hex(std::string_view text) {
  if (const auto hash = text.find('#'); hash != std::string_view::npos) text.remove_prefix(hash + 1);
  Challenge c{};
  std::size_t n = 0;
  int high = -1;
  for (char ch : text) {
    if (is_space(ch) || ch == ':' || ch == '.' || ch == '-') {
      if (high >= 0) return std::nullopt;  // a separator inside a byte
      continue;
    }
    const auto d = security::hex_digit(ch);
    if (!d) return std::nullopt;
    if (high < 0) {
      high = *d;
      continue;
    }
    if (n == c.size()) return std::nullopt;
    c[n++] = static_cast<std::uint8_t>((high << 4) | *d);
    high = -1;
  }
  if (high >= 0 || n != c.size()) return std::nullopt;
  return c;
}

std::string to_hex(const Tag& bytes) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s;
  for (std::uint8_t b : bytes) {
    s.push_back(kDigits[b >> 4]);
    s.push_back(kDigits[b & 0xF]);
  }
  return s;
}

std::string cansend_frame(std::uint8_t node, const Tag& response) {
  char id[8];
  std::snprintf(id, sizeof id, "%03X", static_cast<unsigned>(security::kUnlockResponseBase + node));
  return std::string(id) + "#" + to_hex(response);
}

}  // namespace hddservo::unlock
