#pragma once
// TOML text -> document, a syntax error thrown as `Error` naming the origin, line and column (scenes and
// campaign files alike).
#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <toml++/toml.h>

namespace gs {

template <class Error>
toml::table parse_toml(const std::string& text, const std::string& origin) {
  try {
    return toml::parse(text, origin);
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    throw Error(fmt::format("{}:{}:{}: {}", origin, b.line, b.column, e.description()));
  }
}

// The text of a TOML input file (`what`: "scene file", "campaign file"): a regular file of at most 4 MiB, else
// `Error` naming it (a folder, a FIFO or a device is refused before anything is read from it).
template <class Error>
std::string read_toml_file(const std::string& path, const std::string& what) {
  constexpr std::uintmax_t kMaxBytes = 4u << 20;
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(fmt::format("{} '{}' does not exist", what, path));
  if (!std::filesystem::is_regular_file(path, ec))
    throw Error(fmt::format("{} '{}' is not a regular file (a folder or a device?)", what, path));
  if (std::filesystem::file_size(path, ec) > kMaxBytes)
    throw Error(fmt::format("{} '{}' is larger than {} MiB: not a {}", what, path, kMaxBytes >> 20, what));
  std::ifstream in(path);
  if (!in) throw Error(fmt::format("cannot open {} '{}'", what, path));
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace gs
