// The host side of telemetry and capture (docs/telemetry.md): reassembling TELEMETRY groups from
// frames with gap detection, collecting CAPTURE uploads, and CSV in user units. No CAN here: the
// frames come from servoctl's socket or from a test's in-memory bus.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "protocol/telemetry_frames.hpp"

namespace hddservo::hil {

// "e,u,sigma_hat" -> mask; throws std::invalid_argument naming an unknown signal. `capture`
// refuses w_hat_max (formed in the background, not per sample). k is implicit and not accepted.
inline std::uint16_t signal_mask(const std::string& list, bool capture) {
  std::uint16_t mask = 0;
  std::stringstream ss(list);
  std::string known;
  for (std::uint8_t i = 1; i < protocol::kSignalCount; ++i)
    if (!capture || (protocol::kCapturableMask & (1u << i)))
      known += fmt::format("{}{}", known.empty() ? "" : ", ", protocol::kSignalInfo[i].name);
  for (std::string name; std::getline(ss, name, ',');) {
    bool found = false;
    for (std::uint8_t i = 1; i < protocol::kSignalCount; ++i) {
      if (protocol::kSignalInfo[i].name == name) {
        if (capture && !(protocol::kCapturableMask & (1u << i)))
          throw std::invalid_argument(fmt::format(
              "signal '{}' cannot be captured at 10 kHz (it is formed in the background; stream it)", name));
        mask = static_cast<std::uint16_t>(mask | (1u << i));
        found = true;
      }
    }
    if (!found) throw std::invalid_argument(fmt::format("unknown signal '{}' (signals: {})", name, known));
  }
  if (mask == 0) throw std::invalid_argument("no signals given");
  return mask;
}

inline std::vector<protocol::Signal> signals_of(std::uint16_t mask) {
  std::vector<protocol::Signal> out;
  for (std::uint8_t i = 1; i < protocol::kSignalCount; ++i)
    if (mask & (1u << i)) out.push_back(static_cast<protocol::Signal>(i));
  return out;
}

// raw -> user units (exact in a double: 32 significant bits).
inline double user_value(protocol::Signal s, std::int32_t raw) {
  const auto& info = protocol::kSignalInfo[static_cast<std::uint8_t>(s)];
  const double v = info.is_signed ? static_cast<double>(raw) : static_cast<double>(static_cast<std::uint32_t>(raw));
  return std::ldexp(v, -info.frac_bits);
}
inline std::int32_t raw_value(protocol::Signal s, double user) {
  const double r = std::round(std::ldexp(user, protocol::kSignalInfo[static_cast<std::uint8_t>(s)].frac_bits));
  if (!(r >= -2147483648.0 && r <= 2147483647.0))
    throw std::invalid_argument(
        fmt::format("{} is outside the range of {}", user, protocol::kSignalInfo[static_cast<std::uint8_t>(s)].name));
  return static_cast<std::int32_t>(r);
}
inline std::string column_name(protocol::Signal s) {
  const auto& info = protocol::kSignalInfo[static_cast<std::uint8_t>(s)];
  std::string name(info.name);
  if (!info.unit.empty()) {
    name += '_';
    name += info.unit;
  }
  return name;
}
inline std::string format_value(protocol::Signal s, std::int32_t raw) {
  const auto& info = protocol::kSignalInfo[static_cast<std::uint8_t>(s)];
  if (info.frac_bits == 0)
    return info.is_signed ? fmt::format("{}", raw) : fmt::format("{}", static_cast<std::uint32_t>(raw));
  return fmt::format("{:.17g}", user_value(s, raw));
}

struct TelemetryRow {
  std::uint32_t k = 0;
  bool have_k = false;
  std::array<std::int32_t, protocol::kSignalCount> raw{};
  std::array<bool, protocol::kSignalCount> have{};
  bool complete(std::uint16_t mask) const {
    for (std::uint8_t i = 1; i < protocol::kSignalCount; ++i)
      if ((mask & (1u << i)) && !have[i]) return false;
    return have_k;
  }
};

// Header then one row per sample; a missing value is an empty field.
inline std::string telemetry_csv(const std::vector<TelemetryRow>& rows, std::uint16_t mask) {
  const auto sig = signals_of(mask);
  std::string out = "k,t_s";
  for (auto s : sig) {
    out += ',';
    out += column_name(s);
  }
  out += "\n";
  for (const auto& r : rows) {
    out += r.have_k ? fmt::format("{},{:.4f}", r.k, r.k * 1e-4) : std::string(",");
    for (auto s : sig) {
      out += ',';
      if (r.have[static_cast<std::uint8_t>(s)]) out += format_value(s, r.raw[static_cast<std::uint8_t>(s)]);
    }
    out += "\n";
  }
  return out;
}

// The rows a stream of `duration_s` at every `decimation`-th sample can hold: ten times the
// nominal 10 kHz (a lockstep HIL may run faster than real time) over the duration plus 5 s for
// the START and STOP exchanges. StreamAssembler::limit_rows takes it.
inline std::uint64_t stream_row_limit(double duration_s, std::uint16_t decimation) {
  const double rows = 10.0 * 1e4 * (duration_s + 5.0) / (decimation == 0 ? 1 : decimation);
  return rows >= 1e15 ? std::uint64_t{1} << 50 : static_cast<std::uint64_t>(rows) + 1;
}

// TELEMETRY frames -> rows. The frame sequence (16 bits, unwrapped here) says which frame of
// which group every frame is: group = seq / F, slot = seq % F (F = 1 + signals). A frame that
// does not fit its slot (wrong signal, wrong index byte) is an inconsistency.
class StreamAssembler {
 public:
  // max_rows_beyond_received: see finish() (a test or the fuzzer passes a small one to reach the
  // limit cheaply; servoctl keeps the default).
  StreamAssembler(std::uint16_t mask, std::uint16_t decimation,
                  std::uint64_t max_rows_beyond_received = kMaxRowsBeyondReceived)
      : mask_(mask), decimation_(decimation), max_rows_beyond_(max_rows_beyond_received), slots_(signals_of(mask)) {}

  // At most `rows` rows in all: a frame of a later group is an inconsistency and is dropped. Every
  // frame may move the sequence up to 2^15 ahead, so a drive that lies (or a corrupted bus) could
  // otherwise make the host allocate a row for each group it skips, gigabytes per second. servoctl
  // stream sets it from the stream's duration (stream_row_limit).
  void limit_rows(std::uint64_t rows) { max_rows_ = rows; }

  void add(const protocol::ValueFrame& f) {
    std::uint64_t u = 0;
    if (!started_) {
      u = f.seq;  // the stream starts at seq 0: anything before the first frame received is lost
      started_ = true;
    } else {
      const auto delta = static_cast<std::uint16_t>(f.seq - static_cast<std::uint16_t>(last_));
      if (delta == 0 || delta > 0x8000u) {  // a repeat or an old frame: not expected from the drive
        ++inconsistent_;
        return;
      }
      u = last_ + delta;
    }
    if (u / frames_per_group() >= max_rows_) {
      ++inconsistent_;
      return;
    }
    lost_ += u - (received_ == 0 ? 0 : last_ + 1);
    last_ = u;
    ++received_;
    const std::uint64_t group = u / frames_per_group(), slot = u % frames_per_group();
    const auto expected = slot == 0 ? protocol::Signal::k : slots_[slot - 1];
    if (f.signal != expected) {
      ++inconsistent_;
      return;
    }
    TelemetryRow& row = row_for(group);
    if (slot == 0) {
      row.k = static_cast<std::uint32_t>(f.value);
      row.have_k = true;
      if (!k0_) k0_ = static_cast<std::uint32_t>(row.k - group * decimation_);
    } else {
      row.raw[static_cast<std::uint8_t>(f.signal)] = f.value;
      row.have[static_cast<std::uint8_t>(f.signal)] = true;
    }
    tags_.push_back({group, f.tag});
  }

  // Rows materialised for groups after the last frame received (all their frames lost): a STOP
  // count far beyond the frames seen (a drive's bug, a corrupted answer: up to 2^32) must not
  // allocate gigabytes. 2^18 rows (16 MiB) is over 8 minutes of the default stream.
  static constexpr std::uint64_t kMaxRowsBeyondReceived = std::uint64_t{1} << 18;

  // `produced`: the frame count the drive reports at STOP. Frames after the last one received
  // and before `produced` are lost too; a trailing group cut by STOP is dropped. Rows for groups
  // lost entirely stop kMaxRowsBeyondReceived after the last group received (counted as one
  // inconsistency: the count is not believable); their frames still count as lost.
  // (kMaxRowsBeyondReceived is the default of the constructor's max_rows_beyond_received.)
  void finish(std::optional<std::uint64_t> produced) {
    if (produced && *produced > (received_ ? last_ + 1 : 0)) lost_ += *produced - (received_ ? last_ + 1 : 0);
    std::uint64_t groups = produced ? *produced / frames_per_group() : rows_.size();
    const std::uint64_t limit = std::min(static_cast<std::uint64_t>(rows_.size()) + max_rows_beyond_, max_rows_);
    if (groups > limit) {
      groups = limit;
      ++inconsistent_;
    }
    if (rows_.size() > groups) rows_.resize(static_cast<std::size_t>(groups));
    while (rows_.size() < groups) rows_.emplace_back();
    // Index of groups whose k frame was lost: every group is `decimation` samples after the last.
    for (std::size_t g = 0; g < rows_.size(); ++g) {
      if (!rows_[g].have_k && k0_) {
        rows_[g].k = static_cast<std::uint32_t>(*k0_ + g * decimation_);
        rows_[g].have_k = true;
      }
    }
    for (const auto& [group, tag] : tags_)
      if (group < rows_.size() && static_cast<std::uint8_t>(rows_[group].k) != tag) ++inconsistent_;
    tags_.clear();
  }

  std::uint8_t frames_per_group() const { return static_cast<std::uint8_t>(1 + slots_.size()); }
  std::uint64_t received() const { return received_; }
  std::uint64_t lost() const { return lost_; }
  std::uint64_t inconsistent() const { return inconsistent_; }
  const std::vector<TelemetryRow>& rows() const { return rows_; }
  std::uint16_t mask() const { return mask_; }

 private:
  TelemetryRow& row_for(std::uint64_t group) {
    while (rows_.size() <= group) rows_.emplace_back();
    return rows_[static_cast<std::size_t>(group)];
  }
  std::uint16_t mask_;
  std::uint16_t decimation_;
  std::uint64_t max_rows_beyond_;
  std::uint64_t max_rows_ = ~std::uint64_t{0};
  std::vector<protocol::Signal> slots_;
  bool started_ = false;
  std::uint64_t last_ = 0, received_ = 0, lost_ = 0, inconsistent_ = 0;
  std::optional<std::uint32_t> k0_;
  std::vector<TelemetryRow> rows_;
  std::vector<std::pair<std::uint64_t, std::uint8_t>> tags_;
};

// CAPTURE frames of an upload -> the samples; every (sample, signal) pair is accounted for.
class CaptureAssembler {
 public:
  CaptureAssembler(std::uint16_t mask, std::uint32_t samples)
      : slots_(signals_of(mask)), samples_(samples), raw_(samples * slots_.size()), have_(raw_.size()) {}

  // False for a frame outside the capture or of a signal not captured (counted).
  bool add(const protocol::ValueFrame& f) {
    const std::uint32_t i = f.seq;
    std::size_t slot = slots_.size();
    for (std::size_t s = 0; s < slots_.size(); ++s)
      if (slots_[s] == f.signal) slot = s;
    if (i >= samples_ || slot == slots_.size() || f.tag != 0) {
      ++inconsistent_;
      return false;
    }
    const std::size_t at = i * slots_.size() + slot;
    raw_[at] = f.value;
    have_[at] = true;
    return true;
  }
  // Samples in [first, first + count) still missing a signal.
  std::uint32_t missing_in(std::uint32_t first, std::uint32_t count) const {
    std::uint32_t n = 0;
    for (std::uint32_t i = first; i < first + count && i < samples_; ++i) {
      bool ok = true;
      for (std::size_t s = 0; s < slots_.size(); ++s) ok = ok && have_[i * slots_.size() + s];
      n += ok ? 0 : 1;
    }
    return n;
  }
  std::int32_t raw(std::uint32_t i, std::size_t slot) const { return raw_[i * slots_.size() + slot]; }
  bool have(std::uint32_t i, std::size_t slot) const { return have_[i * slots_.size() + slot]; }
  const std::vector<protocol::Signal>& signals() const { return slots_; }
  std::uint32_t samples() const { return samples_; }
  std::uint64_t inconsistent() const { return inconsistent_; }

  // k = first_index + i.
  std::string csv(std::uint32_t first_index) const {
    std::string out = "k,t_s";
    for (auto s : slots_) {
      out += ',';
      out += column_name(s);
    }
    out += "\n";
    for (std::uint32_t i = 0; i < samples_; ++i) {
      const std::uint32_t k = first_index + i;
      out += fmt::format("{},{:.4f}", k, k * 1e-4);
      for (std::size_t s = 0; s < slots_.size(); ++s) {
        out += ',';
        if (have(i, s)) out += format_value(slots_[s], raw(i, s));
      }
      out += "\n";
    }
    return out;
  }

 private:
  std::vector<protocol::Signal> slots_;
  std::uint32_t samples_;
  std::vector<std::int32_t> raw_;
  std::vector<bool> have_;
  std::uint64_t inconsistent_ = 0;
};

}  // namespace hddservo::hil
