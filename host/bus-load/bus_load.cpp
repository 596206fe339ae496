// Formulas and their sources: bus_load.hpp.
#include "bus_load.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "hostlib/number.hpp"

namespace hddservo::busload {

namespace {

bool valid_fd_length(int n) {
  if (n < 0 || n > 64) return false;
  if (n <= 8) return true;
  for (int s : {12, 16, 20, 24, 32, 48, 64})
    if (n == s) return true;
  return false;
}

int fd_pad(int n) {
  if (n <= 8) return n;
  for (int s : {12, 16, 20, 24, 32, 48, 64})
    if (n <= s) return s;
  return 64;
}

// Worst-case dynamic stuff bits in a stream of `bits` bits (the first after 5, then every 4).
int worst_stuff(int bits) { return bits > 0 ? (bits - 1) / 4 : 0; }

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string rate_text(double bps) {
  if (bps >= 1e6) return fmt("%.3g Mbit/s", bps / 1e6);
  if (bps >= 1e3) return fmt("%.3g kbit/s", bps / 1e3);
  return fmt("%.3g bit/s", bps);
}

std::string thousands(double v) {
  const auto n = static_cast<long long>(std::llround(v));
  const std::string digits = std::to_string(n < 0 ? -n : n);
  std::string out;  // built by appending: GCC 12 -O3 warns (-Wrestrict) on insert()/operator+ here
  out.reserve(digits.size() + digits.size() / 3 + 1);
  if (n < 0) out.push_back('-');
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out.push_back(',');
    out.push_back(digits[i]);
  }
  return out;
}

}  // namespace

int classic_frame_bits(int payload, bool extended, Stuffing stuffing) {
  if (payload < 0 || payload > 8) throw std::invalid_argument("classic CAN payload must be 0..8 bytes");
  const int overhead = extended ? 67 : 47;                 // incl. 3-bit intermission
  const int stuffed = (extended ? 54 : 34) + 8 * payload;  // SOF .. end of CRC
  return overhead + 8 * payload + (stuffing == Stuffing::worst_case ? worst_stuff(stuffed) : 0);
}

FdBits fd_frame_bits(int payload, bool extended, bool brs, Stuffing stuffing) {
  if (!valid_fd_length(payload))
    throw std::invalid_argument("CAN FD payload must be 0..8, 12, 16, 20, 24, 32, 48 or 64 bytes");
  const int arbitration = extended ? 36 : 17;  // SOF .. BRS
  const int header = arbitration + 5;          // + ESI + DLC
  const int crc = payload <= 16 ? 17 : 21;
  const int fixed_stuff = 1 + (4 + crc) / 4;  // 6 or 7
  const int tail = 1 + 1 + 1 + 7 + 3;         // CRC delimiter, ACK, ACK delimiter, EOF, intermission
  const bool worst = stuffing == Stuffing::worst_case;
  const int stuff_all = worst ? worst_stuff(header + 8 * payload) : 0;
  const int stuff_arb = worst ? worst_stuff(arbitration) : 0;

  FdBits b;
  b.nominal = arbitration + stuff_arb + tail;
  b.data = 5 + 8 * payload + (stuff_all - stuff_arb) + 4 + crc + fixed_stuff;
  if (!brs) {
    b.nominal += b.data;
    b.data = 0;
  }
  return b;
}

LoadReport compute_load(const std::vector<TrafficEntry>& traffic, const BusRates& rates, Stuffing stuffing) {
  if (!(rates.nominal_bps > 0) || !(rates.data_bps > 0)) throw std::invalid_argument("bit rates must be positive");
  LoadReport rep;
  rep.rates = rates;
  rep.stuffing = stuffing;
  for (const TrafficEntry& e : traffic) {
    if (e.payload < 0) throw std::invalid_argument(e.name + ": negative payload");
    if (!(e.rate_hz >= 0)) throw std::invalid_argument(e.name + ": negative rate");
    LoadRow r;
    r.entry = e;
    // classic: full 8-byte frames and a remainder
    const int full = e.payload / 8, rest = e.payload % 8;
    r.classic_frames = full + (rest != 0 || e.payload == 0 ? 1 : 0);
    r.classic_bits = full * classic_frame_bits(8, e.extended, stuffing) +
                     (rest != 0 || e.payload == 0 ? classic_frame_bits(rest, e.extended, stuffing) : 0);
    r.classic_bps = r.classic_bits * e.rate_hz;
    r.classic_load = r.classic_bps / rates.nominal_bps;
    // FD: full 64-byte frames and a padded remainder
    const int ffull = e.payload / 64, frest = e.payload % 64;
    r.fd_frames = ffull + (frest != 0 || e.payload == 0 ? 1 : 0);
    r.fd_length = (frest != 0 || e.payload == 0) ? fd_pad(frest) : 64;
    const FdBits b64 = fd_frame_bits(64, e.extended, true, stuffing);
    const FdBits brest = fd_frame_bits(fd_pad(frest), e.extended, true, stuffing);
    r.fd_bits.nominal = ffull * b64.nominal + ((frest != 0 || e.payload == 0) ? brest.nominal : 0);
    r.fd_bits.data = ffull * b64.data + ((frest != 0 || e.payload == 0) ? brest.data : 0);
    r.fd_time_s = r.fd_bits.nominal / rates.nominal_bps + r.fd_bits.data / rates.data_bps;
    r.fd_bps = r.fd_bits.total() * e.rate_hz;
    r.fd_load = r.fd_time_s * e.rate_hz;

    rep.classic_load += r.classic_load;
    rep.classic_frames_per_s += r.classic_frames * e.rate_hz;
    rep.fd_load += r.fd_load;
    rep.fd_frames_per_s += r.fd_frames * e.rate_hz;
    rep.fd_nominal_load += r.fd_bits.nominal * e.rate_hz / rates.nominal_bps;
    rep.fd_data_bits_per_s += r.fd_bits.data * e.rate_hz;
    rep.rows.push_back(r);
  }
  return rep;
}

std::optional<double> LoadReport::required_data_bps(double target_load) const {
  const double left = target_load - fd_nominal_load;
  if (left <= 0) return std::nullopt;
  return fd_data_bits_per_s / left;
}

double LoadReport::classic_capacity_8byte() const { return rates.nominal_bps / classic_frame_bits(8, false, stuffing); }

std::vector<TrafficEntry> hil_traffic(int nodes, double sample_rate, double heartbeat_rate, int telemetry_signals,
                                      int telemetry_decimation) {
  if (nodes < 1 || nodes > 15) throw std::invalid_argument("nodes must be 1..15 (frames.hpp kMaxNodeId)");
  if (telemetry_signals < 0 || telemetry_signals > 10)
    throw std::invalid_argument("telemetry signals must be 0..10 (docs/telemetry.md)");
  if (telemetry_decimation < 1 || telemetry_decimation > 65535)
    throw std::invalid_argument("telemetry decimation must be 1..65535");
  const std::string ids = nodes == 1 ? "" : "..+" + std::to_string(nodes);
  std::vector<TrafficEntry> t{
      {"SAMPLE (plant->fw)", "0x101" + ids, 8, sample_rate * nodes, false},
      {"COMMAND (fw->plant)", "0x181" + ids, 8, sample_rate * nodes, false},
      {"HEARTBEAT", "0x701" + ids, 8, heartbeat_rate * nodes, false},
  };
  // A telemetry group: the k frame and one frame per signal, every decimation-th sample.
  if (telemetry_signals > 0)
    t.push_back({"TELEMETRY (stream)", "0x381" + ids, 8,
                 sample_rate / telemetry_decimation * (1 + telemetry_signals) * nodes, false});
  return t;
}

double parse_rate(const std::string& text) {
  if (text.empty()) throw std::invalid_argument("empty bit rate");
  const auto number = hostlib::parse_leading_number(text);
  if (!number) throw std::invalid_argument("bad bit rate '" + text + "'");
  const double v = number->value;
  std::string unit = text.substr(number->length);
  double scale = 1;
  if (unit == "k" || unit == "K")
    scale = 1e3;
  else if (unit == "M" || unit == "m")
    scale = 1e6;
  else if (!unit.empty())
    throw std::invalid_argument("bad bit rate unit in '" + text + "' (use k or M)");
  if (!(v > 0)) throw std::invalid_argument("bit rate must be positive: '" + text + "'");
  return v * scale;
}

std::string render_report(const LoadReport& rep, bool md, double target_load) {
  const std::string nom = rate_text(rep.rates.nominal_bps), dat = rate_text(rep.rates.data_bps);
  std::string out;
  const char* stuff = rep.stuffing == Stuffing::worst_case ? "worst-case bit stuffing" : "no dynamic bit stuffing";
  const std::vector<std::string> head{
      "frame",     "id",     "bytes", "msgs/s", "classic bits", "classic bit/s", "classic load", "FD bits (nom+data)",
      "FD us/msg", "FD load"};
  std::vector<std::vector<std::string>> cells;
  for (const LoadRow& r : rep.rows) {
    std::string cb = std::to_string(r.classic_bits);
    if (r.classic_frames > 1) cb += " (" + std::to_string(r.classic_frames) + " frames)";
    std::string fb = std::to_string(r.fd_bits.nominal) + "+" + std::to_string(r.fd_bits.data);
    if (r.fd_frames > 1) fb += " (" + std::to_string(r.fd_frames) + " frames)";
    if (r.fd_length != r.entry.payload && r.fd_frames == 1) fb += " (padded to " + std::to_string(r.fd_length) + ")";
    cells.push_back({r.entry.name, r.entry.id, std::to_string(r.entry.payload), thousands(r.entry.rate_hz), cb,
                     thousands(r.classic_bps), fmt("%.1f %%", 100 * r.classic_load), fb, fmt("%.2f", r.fd_time_s * 1e6),
                     fmt("%.1f %%", 100 * r.fd_load)});
  }
  double msgs = 0, classic_bps = 0;
  for (const LoadRow& r : rep.rows) {
    msgs += r.entry.rate_hz;
    classic_bps += r.classic_bps;
  }
  cells.push_back({"total", "", "", thousands(msgs), "", thousands(classic_bps), fmt("%.1f %%", 100 * rep.classic_load),
                   "", "", fmt("%.1f %%", 100 * rep.fd_load)});

  if (md) {
    out += "Bus load, " + std::string(stuff) + "; classic CAN at " + nom + ", CAN FD at " + nom + " + " + dat +
           " (BRS):\n\n|";
    for (const auto& h : head) out += " " + h + " |";
    out += "\n|";
    for (std::size_t i = 0; i < head.size(); ++i) out += i < 2 ? " --- |" : " ---: |";
    out += "\n";
    for (const auto& row : cells) {
      out += "|";
      for (const auto& c : row) out += " " + c + " |";
      out += "\n";
    }
    out += "\n";
  } else {
    out += "Bus load, " + std::string(stuff) + "; classic CAN at " + nom + ", CAN FD at " + nom + " + " + dat +
           " (BRS)\n\n";
    std::vector<std::size_t> w(head.size());
    for (std::size_t i = 0; i < head.size(); ++i) w[i] = head[i].size();
    for (const auto& row : cells)
      for (std::size_t i = 0; i < row.size(); ++i) w[i] = std::max(w[i], row[i].size());
    auto line = [&](const std::vector<std::string>& row) {
      std::string l;
      for (std::size_t i = 0; i < row.size(); ++i) {
        const std::string pad(w[i] - row[i].size(), ' ');
        l += (i < 2 ? row[i] + pad : pad + row[i]) + (i + 1 < row.size() ? "  " : "");
      }
      while (!l.empty() && l.back() == ' ') l.pop_back();
      return l + "\n";
    };
    out += line(head);
    std::vector<std::string> rule;
    for (std::size_t x : w) rule.push_back(std::string(x, '-'));
    out += line(rule);
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i + 1 == cells.size()) out += line(rule);
      out += line(cells[i]);
    }
    out += "\n";
  }

  const std::string bullet = md ? "- " : "";
  const double cap = rep.classic_capacity_8byte();
  out += bullet + "Classic CAN at " + nom + ": " + fmt("%.0f %%", 100 * rep.classic_load) +
         (rep.classic_load <= 1 ? " - fits" : " - does NOT fit") + " (" + thousands(rep.classic_frames_per_s) +
         " classic frames/s offered; " + nom + " carries at most " + thousands(cap) + " 8-byte frames/s of " +
         std::to_string(classic_frame_bits(8, false, rep.stuffing)) + " bits).\n";
  out +=
      bullet + "CAN FD at " + nom + " + " + dat + ": " + fmt("%.0f %%", 100 * rep.fd_load) +
      (rep.fd_load <= target_load ? " - fits" : (rep.fd_load <= 1 ? " - fits, above the target" : " - does NOT fit")) +
      " (" + thousands(rep.fd_frames_per_s) +
      " FD frames/s); the nominal-rate phases (arbitration, ACK, EOF, intermission) alone take " +
      fmt("%.0f %%", 100 * rep.fd_nominal_load) + ".\n";
  for (double target : {target_load, 1.0}) {
    const auto need = rep.required_data_bps(target);
    out += bullet + "For " + fmt("%.0f %%", 100 * target) + " load CAN FD needs ";
    if (need)
      out += "a data phase of " + rate_text(*need) +
             (*need > 8e6 ? " (above the 8 Mbit/s CAN FD transceivers reach)" : "") + " at " + nom + " nominal.\n";
    else
      out += "more than any data rate gives: at " + nom + " nominal the arbitration phases alone exceed it.\n";
    if (target == 1.0) break;
  }
  return out;
}

}  // namespace hddservo::busload
