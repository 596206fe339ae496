#include "hostlib/number.hpp"

#include <charconv>
#include <system_error>

namespace hddservo::hostlib {

std::optional<LeadingNumber> parse_leading_number(std::string_view text) {
  // from_chars takes no leading '+'; a sign after it ("+-1", "++1") stays refused.
  const std::size_t plus = text.size() > 1 && text.front() == '+' && text[1] != '-' && text[1] != '+' ? 1 : 0;
  const std::string_view number = text.substr(plus);
  double v = 0;
  const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), v);
  if (number.empty() || ec != std::errc()) return std::nullopt;
  return LeadingNumber{v, plus + static_cast<std::size_t>(end - number.data())};
}

std::optional<double> parse_number(std::string_view text) {
  const auto n = parse_leading_number(text);
  if (!n || n->length != text.size()) return std::nullopt;
  return n->value;
}

}  // namespace hddservo::hostlib
