// A strict DBC decoder for the tests: reads firmware/protocol/hddservo.dbc (the subset it uses:
// BO_ and SG_ lines, little-endian signals, one multiplexor per message) and decodes a frame the
// way a strict tool does (cantools' decode without allow_truncated, and more):
//   - the id is a message of the file (node n = 1..15 at base + n decodes as node 1's message:
//     the DBC describes node 1, the same layouts at base + n; bases are multiples of 0x80);
//   - a classic frame with exactly the message's DLC (no FD, no 29-bit id, no remote frame);
//   - a multiplexed message's multiplexor value is one the file declares;
//   - every signal of the frame (unmultiplexed and of that multiplexor value) is within its
//     declared [min|max] after scaling.
// Header-only, no dependencies beyond the standard library.
#pragma once

#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace testing_support::dbc {

struct Signal {
  std::string name;
  int start_bit = 0, length = 0;
  bool is_signed = false;
  double factor = 1, offset = 0, min = 0, max = 0;
  bool multiplexor = false;
  std::optional<std::uint32_t> mux_value;  // set: present only for that multiplexor value
};

struct Message {
  std::uint32_t id = 0;
  std::string name;
  int dlc = 0;
  std::vector<Signal> signals;
  const Signal* multiplexor() const {
    for (const auto& s : signals)
      if (s.multiplexor) return &s;
    return nullptr;
  }
};

inline std::uint64_t raw_bits(const std::uint8_t* data, int start, int length) {
  std::uint64_t v = 0;
  for (int i = 0; i < length; ++i) {
    const int bit = start + i;
    if (data[bit / 8] & (1u << (bit % 8))) v |= std::uint64_t{1} << i;
  }
  return v;
}

class Database {
 public:
  static Database load(const std::string& path) {
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open DBC " + path);
    std::stringstream text;
    text << in.rdbuf();
    return parse(text.str());
  }
  static Database parse(const std::string& text) {
    static const std::regex bo(R"(^BO_ (\d+) (\w+): (\d+) \w+\s*$)");
    static const std::regex sg(
        R"(^ SG_ (\w+)(?: (M|m\d+))? : (\d+)\|(\d+)@([01])([+-]) \(([^,]+),([^)]+)\) \[([^|]+)\|([^\]]+)\] .*$)");
    Database db;
    Message* current = nullptr;
    std::istringstream lines(text);
    std::string line;
    int number = 0;
    while (std::getline(lines, line)) {
      ++number;
      std::smatch m;
      if (std::regex_match(line, m, bo)) {
        Message msg;
        msg.id = static_cast<std::uint32_t>(std::stoul(m[1]));
        msg.name = m[2];
        msg.dlc = std::stoi(m[3]);
        current = &(db.messages_[msg.id] = msg);
      } else if (line.rfind(" SG_ ", 0) == 0) {
        if (!current || !std::regex_match(line, m, sg))
          throw std::runtime_error("DBC line " + std::to_string(number) + ": not understood");
        if (m[5] != "1")
          throw std::runtime_error("DBC line " + std::to_string(number) + ": big-endian signals are not supported");
        Signal s;
        s.name = m[1];
        if (m[2] == "M")
          s.multiplexor = true;
        else if (m[2].matched)
          s.mux_value = static_cast<std::uint32_t>(std::stoul(std::string(m[2]).substr(1)));
        s.start_bit = std::stoi(m[3]);
        s.length = std::stoi(m[4]);
        s.is_signed = m[6] == "-";
        s.factor = std::stod(m[7]);
        s.offset = std::stod(m[8]);
        s.min = std::stod(m[9]);
        s.max = std::stod(m[10]);
        if (s.start_bit + s.length > 8 * current->dlc)
          throw std::runtime_error("DBC line " + std::to_string(number) + ": signal beyond the message's DLC");
        current->signals.push_back(s);
      } else if (line.empty()) {
        current = nullptr;  // a message's signals follow its BO_ line without a blank line
      }
    }
    if (db.messages_.empty()) throw std::runtime_error("DBC: no messages");
    return db;
  }

  const std::map<std::uint32_t, Message>& messages() const { return messages_; }

  // The message a frame id decodes as: its own, or node 1's at the same base (nodes 1..15).
  const Message* find(std::uint32_t id) const {
    if (auto it = messages_.find(id); it != messages_.end()) return &it->second;
    if ((id & 0x7Fu) == 0 || (id & 0x7Fu) > 15) return nullptr;
    if (auto it = messages_.find((id & ~0x7Fu) + 1); it != messages_.end()) return &it->second;
    return nullptr;
  }

  // Empty when the frame decodes strictly; else what is wrong.
  std::string check(std::uint32_t id, bool extended, bool fd, bool remote, const std::uint8_t* data, int length) const {
    std::ostringstream why;
    const Message* m = extended ? nullptr : find(id);
    if (!m) {
      why << "id 0x" << std::hex << id << " is not a message of the DBC";
      return why.str();
    }
    if (fd || remote)
      return m->name + ": " + (fd ? "a CAN FD frame" : "a remote frame") + ", the DBC declares a classic data frame";
    if (length != m->dlc) {
      why << m->name << ": DLC " << length << ", the DBC declares " << m->dlc;
      return why.str();
    }
    std::optional<std::uint32_t> mux;
    if (const Signal* sel = m->multiplexor()) {
      mux = static_cast<std::uint32_t>(raw_bits(data, sel->start_bit, sel->length));
      bool declared = false;
      for (const auto& s : m->signals) declared = declared || s.mux_value == mux;
      if (!declared) return m->name + ": multiplexor " + sel->name + " = " + std::to_string(*mux) + " is not declared";
    }
    for (const auto& s : m->signals) {
      if (s.mux_value && s.mux_value != mux) continue;
      std::uint64_t raw = raw_bits(data, s.start_bit, s.length);
      double value = 0;
      if (s.is_signed && s.length < 64 && (raw >> (s.length - 1)) & 1u) {
        value = static_cast<double>(static_cast<std::int64_t>(raw | (~std::uint64_t{0} << s.length)));
      } else if (s.is_signed && s.length == 64) {
        value = static_cast<double>(static_cast<std::int64_t>(raw));
      } else {
        value = static_cast<double>(raw);
      }
      value = value * s.factor + s.offset;
      const double slack = 1e-9 * std::max({1.0, std::fabs(s.min), std::fabs(s.max)});
      if (value < s.min - slack || value > s.max + slack) {
        why << m->name << ": " << s.name << " = " << value << " outside [" << s.min << ", " << s.max << "]";
        return why.str();
      }
    }
    return {};
  }

 private:
  std::map<std::uint32_t, Message> messages_;
};

}  // namespace testing_support::dbc
