#include "cli_checks.hpp"

#include <cerrno>
#include <cstdlib>

namespace dexphase::apps {

CLI::Validator whole_number_in(long long lo, long long hi) {
  const std::string range = std::to_string(lo) + ".." + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(text.c_str(), &end, 10);
        if (text.empty() || end == text.c_str() || *end != '\0' || errno == ERANGE)
          return "`" + text + "` is not a whole number in " + range;
        if (v < lo || v > hi) return text + " is not in " + range;
        return {};
      },
      range, "WHOLE_NUMBER_IN");
}

namespace {
std::string hex_byte(unsigned char c) {
  static const char* hex = "0123456789abcdef";
  return {hex[c >> 4], hex[c & 15]};
}
}  // namespace

std::string printable(const std::string& text) {
  std::string out;
  for (char ch : text) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c >= 0x7f) out += "\\x" + hex_byte(c);
    else out += ch;
  }
  return out;
}

std::string unsafe_name_reason(const std::string& name) {
  if (name.empty()) return "it is empty";
  if (name.size() > 128) return "it has " + std::to_string(name.size()) + " characters, more than 128";
  auto ok = [](unsigned char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
           c == '+' || c == '-';
  };
  for (std::size_t i = 0; i < name.size(); ++i) {
    const auto c = static_cast<unsigned char>(name[i]);
    if (!ok(c)) {
      std::string shown;
      if (c < 0x20 || c >= 0x7f) {
        shown = "byte 0x" + hex_byte(c);
      } else {
        shown = std::string("`") + static_cast<char>(c) + "`";
      }
      return "it holds " + shown + " at position " + std::to_string(i + 1);
    }
  }
  if (name[0] == '.' || name[0] == '+' || name[0] == '-') return std::string("it starts with `") + name[0] + "`";
  return {};
}

}  // namespace dexphase::apps
