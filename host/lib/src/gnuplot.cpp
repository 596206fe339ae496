#include "hostlib/gnuplot.hpp"

#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace hddservo::hostlib {
std::string gnuplot_quote(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    if (c == '\'')
      out += "''";
    else
      out += c;
  }
  return out + "'";
}

void run_gnuplot(const std::string& script) {
  // The script goes through a temporary file; gnuplot's exit status is checked.
  char path[] = "/tmp/hddsim-gnuplot-XXXXXX";
  const int fd = ::mkstemp(path);
  if (fd < 0) throw std::runtime_error("gnuplot: cannot create a temporary script");
  {
    std::ofstream out(path);
    out << script;
  }
  ::close(fd);
  char program[] = "gnuplot";
  char* argv[] = {program, path, nullptr};
  pid_t pid = 0;
  const int spawned = ::posix_spawnp(&pid, "gnuplot", nullptr, nullptr, argv, environ);
  int status = 0;
  if (spawned == 0) ::waitpid(pid, &status, 0);
  ::unlink(path);
  if (spawned != 0)
    throw std::runtime_error("gnuplot not found (install gnuplot-nox) - the CSV was written, the PNG was not");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("gnuplot failed (exit status " + std::to_string(WEXITSTATUS(status)) + ")");
}

}  // namespace hddservo::hostlib
