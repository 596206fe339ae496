// A decimal number as a user types it on a command line or a file holds it: what std::from_chars
// reads (no locale, no leading spaces, "inf" and "nan" included: callers that need a finite value
// check it), plus the leading '+' that spreadsheets write. One reading for every tool (servoctl's
// values and triggers, can-bus-load's bit rates, CSV fields, parameter values).
#pragma once

#include <cstddef>
#include <optional>
#include <string_view>

namespace hddservo::hostlib {

struct LeadingNumber {
  double value;
  std::size_t length;  // characters of the text the number took
};

// The number at the start of text (e.g. "500k" -> 500, 3), or nullopt when text does not start
// with one.
std::optional<LeadingNumber> parse_leading_number(std::string_view text);

// The number that is the whole text, or nullopt (empty text, trailing characters, no number).
std::optional<double> parse_number(std::string_view text);

}  // namespace hddservo::hostlib
