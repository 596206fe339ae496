// dbc_check DBC LOG...: strict-decodes every data frame of candump logs against the DBC
// (strict_dbc.hpp); prints each kind of refusal with its count and first line, exit 1 if any.
// The VM gain-change test runs it on the demo's candump log (tests/hil/vm_gain_change.sh).
#include <cstdio>
#include <map>
#include <string>

#include "hal/socketcan/candump_log.hpp"
#include "strict_dbc.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: dbc_check DBC LOG...\n");
    return 2;
  }
  try {
    const auto db = testing_support::dbc::Database::load(argv[1]);
    std::size_t frames = 0, refused = 0;
    std::map<std::string, std::pair<std::size_t, std::string>> reasons;  // reason -> count, first line
    for (int a = 2; a < argc; ++a) {
      const auto log = hddservo::hal::socketcan::read_candump_log(argv[a]);
      for (const auto& r : log) {
        if (r.kind == hddservo::hal::socketcan::LogFrameKind::error) continue;
        ++frames;
        const auto& f = r.frame;
        const std::string why = db.check(
            f.id, f.extended, f.fd, r.kind == hddservo::hal::socketcan::LogFrameKind::remote, f.data.data(), f.length);
        if (why.empty()) continue;
        ++refused;
        auto& slot = reasons[why];
        if (slot.first++ == 0) slot.second = hddservo::hal::socketcan::format_candump_line(r);
      }
    }
    for (const auto& [why, seen] : reasons)
      std::printf("refused %zu x: %s (first: %s)\n", seen.first, why.c_str(), seen.second.c_str());
    std::printf("dbc_check: %zu frames, %zu refused\n", frames, refused);
    return refused == 0 && frames > 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dbc_check: %s\n", e.what());
    return 2;
  }
}
