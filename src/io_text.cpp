#include <fmt/format.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "grainstate/io.hpp"

namespace gs {

void write_text_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError(fmt::format("cannot write '{}'", tmp));
    out << text;
    if (!out) throw IoError(fmt::format("write to '{}' failed", tmp));
  }
  std::filesystem::rename(tmp, path);
}

CsvLog::CsvLog(const std::string& path, const std::vector<std::string>& columns, bool append) {
  const bool header = !append || !std::filesystem::exists(path);
  f_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (!f_) throw IoError(fmt::format("cannot write '{}'", path));
  if (!header) return;
  for (std::size_t k = 0; k < columns.size(); ++k) std::fprintf(f_, "%s%s", k ? "," : "", columns[k].c_str());
  std::fprintf(f_, "\n");
}
CsvLog::~CsvLog() {
  if (f_) std::fclose(f_);
}
void CsvLog::row(const std::vector<double>& values) {
  if (!f_) return;
  for (std::size_t k = 0; k < values.size(); ++k) std::fprintf(f_, "%s%.10g", k ? "," : "", values[k]);
  std::fprintf(f_, "\n");
}
void CsvLog::flush() {
  if (f_) std::fflush(f_);
}

}  // namespace gs
