// libFuzzer target: parameter files (hostlib/param_file.hpp: TOML in user units) on arbitrary
// text, as servo-fw --params, servo-replay and hddsim read them.
//
// Invariants (a violation aborts; the sanitizers catch the rest):
//  - parse_param_text either returns a set or throws ParamFileError (no other exception);
//  - a returned set passes the table's ranges and derives (the firmware would accept it);
//  - format_param_file of that set reads back as the same set (the writer's output is a file).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "app/loop_config.hpp"
#include "hostlib/param_file.hpp"
#include "params/param_table.hpp"

namespace {
[[noreturn]] void broken(const char* what) {
  std::fprintf(stderr, "fuzz_param_toml: invariant broken: %s\n", what);
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hddservo;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const params::ParamSet base = params::default_params();
  params::ParamSet set;
  try {
    set = hostlib::parse_param_text(text, "fuzz.toml", base);
  } catch (const hostlib::ParamFileError& e) {
    if (std::string_view(e.what()).find("fuzz.toml") == std::string_view::npos)
      broken("an error that does not name the file");
    return 0;
  }
  if (!params::check_ranges(set).ok()) broken("a set out of the table's ranges");
  app::LoopConfig config{};
  if (!app::derive_loop_config(set, config).ok()) broken("a set the firmware would refuse");
  params::ParamSet back;
  try {
    back = hostlib::parse_param_text(hostlib::format_param_file(set), "formatted.toml", base);
  } catch (const hostlib::ParamFileError&) {
    broken("format_param_file wrote a file that does not read back");
  }
  if (!(back == set)) broken("format / parse changed the set");
  return 0;
}
