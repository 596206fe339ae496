#include "cortex_m/semihosting.hpp"

namespace cortex_m::semihosting {
namespace {
constexpr std::uint32_t adp_stopped_application_exit = 0x20026;

std::size_t length(const char* s) {
  std::size_t n = 0;
  while (s[n] != '\0') ++n;
  return n;
}
}  // namespace

void write0(const char* text) { call(Op::write0, text); }

int open(const char* path, Mode mode) {
  const std::uint32_t block[3] = {reinterpret_cast<std::uintptr_t>(path), static_cast<std::uint32_t>(mode),
                                  static_cast<std::uint32_t>(length(path))};
  return static_cast<int>(call(Op::open, block));
}

int close(int handle) {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  return static_cast<int>(call(Op::close, block));
}

std::size_t write(int handle, const void* data, std::size_t size) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), reinterpret_cast<std::uintptr_t>(data),
                                  static_cast<std::uint32_t>(size)};
  return call(Op::write, block);
}

std::size_t read(int handle, void* data, std::size_t size) {
  const std::uint32_t block[3] = {static_cast<std::uint32_t>(handle), reinterpret_cast<std::uintptr_t>(data),
                                  static_cast<std::uint32_t>(size)};
  return call(Op::read, block);
}

long flen(int handle) {
  const std::uint32_t block[1] = {static_cast<std::uint32_t>(handle)};
  return static_cast<long>(static_cast<std::int32_t>(call(Op::flen, block)));
}

bool get_cmdline(char* buffer, std::size_t size) {
  std::uint32_t block[2] = {reinterpret_cast<std::uintptr_t>(buffer), static_cast<std::uint32_t>(size)};
  return call(Op::get_cmdline, block) == 0;
}

void exit(int status) {
  const std::uint32_t block[2] = {adp_stopped_application_exit, static_cast<std::uint32_t>(status)};
  for (;;) call(Op::exit_extended, block);
}

}  // namespace cortex_m::semihosting
