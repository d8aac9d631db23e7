#include "text_file.hpp"

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "collide/error.hpp"

namespace collide::detail {

std::size_t regular_file_size(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return 0;
  const auto size = std::filesystem::file_size(path, ec);
  return ec ? 0 : std::size_t(size);
}

std::string read_text_file(const std::string& path, TextLimits limits) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  std::string text;
  if (const std::size_t size = regular_file_size(path)) text.reserve(size);
  std::size_t line = 1, token = 0, line_length = 0;
  char chunk[1 << 16];
  // Checked a chunk at a time, so that a device that never ends (/dev/zero) stops at its first bytes.
  while (in.read(chunk, sizeof chunk) || in.gcount() > 0) {
    const std::size_t n = std::size_t(in.gcount());
    for (std::size_t k = 0; k < n; ++k) {
      const auto c = static_cast<unsigned char>(chunk[k]);
      if (c == '\n') {
        ++line;
        token = line_length = 0;
        continue;
      }
      const bool space = c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
      if (!space && (c < 0x20 || c == 0x7F)) {
        char code[8];
        std::snprintf(code, sizeof code, "0x%02X", c);
        throw InputError(path + ":" + std::to_string(line) + ": byte " + code + " is not text (a binary file?)");
      }
      token = space ? 0 : token + 1;
      ++line_length;
      if (limits.max_token && token > limits.max_token)
        throw InputError(path + ":" + std::to_string(line) + ": a token longer than " +
                         std::to_string(limits.max_token) + " characters");
      if (limits.max_line && line_length > limits.max_line)
        throw InputError(path + ":" + std::to_string(line) + ": a line longer than " + std::to_string(limits.max_line) +
                         " characters");
    }
    text.append(chunk, n);
  }
  if (in.bad()) throw InputError(path + ": read error");
  return text;
}

}  // namespace collide::detail
