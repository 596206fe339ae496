// servoctl's cache of the drive's parameter table (the DESCRIBE answers: hundreds of requests),
// keyed by the hash the drive reports with STATE which = 2 (params::kDescribeHash). A call then
// costs a few frames instead of the whole table; a firmware with another table reports another
// hash and is read afresh.
//
// Where: $HDDSERVO_CACHE_DIR, else $XDG_CACHE_HOME/hddservo, else $HOME/.cache/hddservo, a file
// servoctl/table-HHHHHHHH.json per hash. A cached file is used only if it parses, has the count the
// drive reports and its entries hash to the drive's hash again (a corrupted or edited file is read
// afresh and rewritten, with a note on stderr). Written atomically (hostlib/output_file.hpp); a
// cache that cannot be written is a note, never an error.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace servoctl {

// One parameter as the drive describes it.
struct ParamMeta {
  std::uint8_t id;
  std::int8_t frac_bits;
  std::uint8_t flags;
  std::string name, unit;
  std::int32_t min, max, def;
};

// The describe hash of a table as the host holds it (the drive's kDescribeHash for its own table).
std::uint32_t describe_hash(const std::vector<ParamMeta>& table);

// The cache folder, or nothing when no environment variable names one.
std::optional<std::filesystem::path> table_cache_dir();
std::filesystem::path table_cache_file(const std::filesystem::path& dir, std::uint32_t hash);

// The cached table for (hash, count), or nothing; `why_not` says why a file that exists was not
// usable (empty when there was no file).
std::optional<std::vector<ParamMeta>> load_cached_table(const std::filesystem::path& dir, std::uint32_t hash,
                                                        std::size_t count, std::string& why_not);
// Writes the table under its hash; throws hddservo::hostlib::OutputError when it cannot.
void store_cached_table(const std::filesystem::path& dir, std::uint32_t hash, const std::vector<ParamMeta>& table);

}  // namespace servoctl
