#pragma once
// TOML text -> document, a syntax error thrown as `Error` naming the origin, line and column (scenes and
// campaign files alike).
#include <fmt/format.h>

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

}  // namespace gs
