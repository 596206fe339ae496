#include "hostlib/cli.hpp"

#include <fmt/format.h>

#include <cmath>
#include <exception>
#include <iostream>

#include "hostlib/output_file.hpp"

namespace hddservo::hostlib {

std::string exit_codes_help() {
  return "Exit status: 0 ok; 1 refused by the drive; 2 bad input or arguments; 3 no answer (drive or peer silent, no "
         "data);\n"
         "             4 no CAN (interface cannot be opened); 5 data lost (written with gaps). docs/hil.md";
}

void setup_cli(CLI::App& app) {
  app.footer(exit_codes_help());
  app.option_defaults()->always_capture_default();
}

std::optional<int> parse_cli(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int status = app.exit(e);  // prints help, or the message on stderr
    return status == 0 ? code(Exit::ok) : code(Exit::bad_input);
  }
  return std::nullopt;
}

int exit_code_for_current_exception(std::string_view tool) {
  const auto report = [&](const std::exception& e, Exit status) {
    fmt::print(stderr, "{}: {}\n", tool, e.what());
    return code(status);
  };
  try {
    throw;
  } catch (const Refused& e) {
    return report(e, Exit::refused);
  } catch (const NoAnswer& e) {
    return report(e, Exit::no_answer);
  } catch (const NoCan& e) {
    return report(e, Exit::no_can);
  } catch (const DataLost& e) {
    return report(e, Exit::data_lost);
  } catch (const std::exception& e) {
    return report(e, Exit::bad_input);
  } catch (...) {
    fmt::print(stderr, "{}: unknown error\n", tool);
    return code(Exit::bad_input);
  }
}

std::string with_unit(double value, std::string_view unit) {
  return unit.empty() ? fmt::format("{:.6g}", value) : fmt::format("{:.6g} {}", value, unit);
}

namespace {
CLI::Validator check(std::string description, std::function<std::string(double)> why_not) {
  return CLI::Validator(
      [why_not = std::move(why_not)](std::string& input) -> std::string {
        double v = 0;
        if (!CLI::detail::lexical_cast(input, v) || !std::isfinite(v))
          return fmt::format("'{}' is not a finite number", input);
        return why_not(v);
      },
      std::move(description));
}
}  // namespace

CLI::Validator in_range(double min, double max, std::string_view unit) {
  const std::string bounds = fmt::format("[{:.6g}, {:.6g}]{}{}", min, max, unit.empty() ? "" : " ", unit);
  return check(bounds, [=](double v) {
    return v < min || v > max ? fmt::format("{} is outside {}", with_unit(v, {}), bounds) : std::string();
  });
}

CLI::Validator output_file() {
  return CLI::Validator(
      [](std::string& input) -> std::string {
        try {
          check_output_path(input);
        } catch (const OutputError& e) {
          return e.what();
        }
        return {};
      },
      "FILE");
}

}  // namespace hddservo::hostlib
