#include "table_cache.hpp"

#include <fmt/format.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hostlib/output_file.hpp"
#include "params/table_hash.hpp"

namespace servoctl {
namespace {
constexpr int kCacheFormat = 1;

std::optional<std::filesystem::path> env_path(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return std::nullopt;
  return std::filesystem::path(v);
}
}  // namespace

std::uint32_t describe_hash(const std::vector<ParamMeta>& table) {
  hddservo::params::Fnv1a f;
  f.add_u16(static_cast<std::uint16_t>(table.size()));
  for (const ParamMeta& p : table)
    hddservo::params::add_described(f, {p.id, p.frac_bits, p.flags, p.name, p.unit, p.min, p.max, p.def});
  return f.h;
}

std::optional<std::filesystem::path> table_cache_dir() {
  if (auto d = env_path("HDDSERVO_CACHE_DIR")) return d;
  if (auto d = env_path("XDG_CACHE_HOME")) return *d / "hddservo";
  if (auto d = env_path("HOME")) return *d / ".cache" / "hddservo";
  return std::nullopt;
}

std::filesystem::path table_cache_file(const std::filesystem::path& dir, std::uint32_t hash) {
  return dir / "servoctl" / fmt::format("table-{:08x}.json", hash);
}

std::optional<std::vector<ParamMeta>> load_cached_table(const std::filesystem::path& dir, std::uint32_t hash,
                                                        std::size_t count, std::string& why_not) {
  why_not.clear();
  const auto path = table_cache_file(dir, hash);
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::vector<ParamMeta> table;
  try {
    const nlohmann::json j = nlohmann::json::parse(in);
    if (j.at("format").get<int>() != kCacheFormat) {
      why_not =
          fmt::format("{}: format {} (this servoctl writes {})", path.string(), j.at("format").dump(), kCacheFormat);
      return std::nullopt;
    }
    for (const auto& e : j.at("params")) {
      table.push_back({e.at("id").get<std::uint8_t>(), e.at("frac_bits").get<std::int8_t>(),
                       e.at("flags").get<std::uint8_t>(), e.at("name").get<std::string>(),
                       e.at("unit").get<std::string>(), e.at("min").get<std::int32_t>(),
                       e.at("max").get<std::int32_t>(), e.at("default").get<std::int32_t>()});
    }
  } catch (const nlohmann::json::exception& e) {
    why_not = fmt::format("{}: {}", path.string(), e.what());
    return std::nullopt;
  }
  if (table.size() != count) {
    why_not = fmt::format("{}: {} parameters, the drive has {}", path.string(), table.size(), count);
    return std::nullopt;
  }
  if (const std::uint32_t h = describe_hash(table); h != hash) {
    why_not = fmt::format("{}: its entries hash to {:08x}, not the drive's {:08x}", path.string(), h, hash);
    return std::nullopt;
  }
  return table;
}

void store_cached_table(const std::filesystem::path& dir, std::uint32_t hash, const std::vector<ParamMeta>& table) {
  nlohmann::json params = nlohmann::json::array();
  for (const ParamMeta& p : table)
    params.push_back({{"id", p.id},
                      {"frac_bits", p.frac_bits},
                      {"flags", p.flags},
                      {"name", p.name},
                      {"unit", p.unit},
                      {"min", p.min},
                      {"max", p.max},
                      {"default", p.def}});
  const nlohmann::json j = {
      {"format", kCacheFormat}, {"describe_hash", fmt::format("{:08x}", hash)}, {"params", params}};
  const auto path = table_cache_file(dir, hash);
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (ec)
    throw hddservo::hostlib::OutputError(
        fmt::format("{}: cannot create the cache folder: {}", path.parent_path().string(), ec.message()));
  hddservo::hostlib::write_file_atomically(path, j.dump(1) + "\n");
}

}  // namespace servoctl
