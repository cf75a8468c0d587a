#include "dexphase/control/spec/text_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace dexphase::control {

namespace fs = std::filesystem;

std::string describe_bytes(std::uintmax_t bytes) {
  std::string out;
  if (bytes >= (std::uintmax_t{1} << 20) && bytes % (std::uintmax_t{1} << 20) == 0)
    out = std::to_string(bytes >> 20) + " MiB (";
  return out + std::to_string(bytes) + (out.empty() ? " bytes" : " bytes)");
}

std::string read_text_file(const std::string& path, std::string& text, std::uintmax_t max_bytes) {
  text.clear();
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found) return "no such file";
  if (ec) return "it cannot be read: " + ec.message();
  if (st.type() == fs::file_type::directory) return "it is a directory, not a file";
  if (st.type() != fs::file_type::regular) return "it is not a regular file";
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) return "it cannot be read: " + ec.message();
  if (size > max_bytes)
    return "it is " + std::to_string(size) + " bytes, more than the limit of " + describe_bytes(max_bytes);
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::string("it cannot be opened: ") + std::strerror(errno);
  // in pieces, stopping one piece past the limit: a file that grows while it is read stays bounded
  text.reserve(static_cast<std::size_t>(size));
  char piece[1 << 16];
  while (in.read(piece, sizeof piece) || in.gcount() > 0) {
    text.append(piece, static_cast<std::size_t>(in.gcount()));
    if (text.size() > max_bytes) {
      text.clear();
      return "it grew past the limit of " + describe_bytes(max_bytes) + " while it was read";
    }
  }
  if (in.bad()) return "it cannot be read";
  return {};
}

}  // namespace dexphase::control
