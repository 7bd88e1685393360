#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "grainstate/io.hpp"

namespace gs {

void write_text_file(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  std::error_code ec;
  {
    std::ofstream out(tmp, std::ios::binary);
    if (!out) throw IoError(fmt::format("cannot write '{}'", tmp));
    out << text;
    out.close();  // the last buffer goes out here: a full disk shows now
    if (!out) {
      std::filesystem::remove(tmp, ec);
      throw IoError(fmt::format("writing '{}' failed (disk full or file size limit?)", path));
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp);
    throw IoError(fmt::format("cannot write '{}': {}", path, ec.message()));
  }
}

namespace {
void write_header(std::FILE* f, const std::vector<std::string>& columns) {
  for (std::size_t k = 0; k < columns.size(); ++k) std::fprintf(f, "%s%s", k ? "," : "", columns[k].c_str());
  std::fprintf(f, "\n");
}

// The bytes of `text` (a CSV log) to keep: the header line, then the whole rows of `fields` fields whose
// first one is at most `last_step`, up to the first that is not; 0 when the header itself is incomplete.
std::size_t rows_to_keep(const std::string& text, std::size_t fields, std::int64_t last_step) {
  std::size_t end = text.find('\n');
  if (end == std::string::npos) return 0;
  std::size_t keep = end + 1;
  while (keep < text.size()) {
    end = text.find('\n', keep);
    if (end == std::string::npos) break;  // cut short
    const std::string row = text.substr(keep, end - keep);
    if (static_cast<std::size_t>(std::count(row.begin(), row.end(), ',')) + 1 != fields) break;
    char* stop = nullptr;
    const double step = std::strtod(row.c_str(), &stop);
    if (stop == row.c_str() || *stop != ',' || step > static_cast<double>(last_step)) break;
    keep = end + 1;
  }
  return keep;
}
}  // namespace

CsvLog::CsvLog(const std::string& path, const std::vector<std::string>& columns, bool append) : path_(path) {
  const bool header = !append || !std::filesystem::exists(path);
  f_ = std::fopen(path.c_str(), append ? "a" : "w");
  if (!f_) throw IoError(fmt::format("cannot write '{}'", path));
  if (header) write_header(f_, columns);
}
CsvLog::CsvLog(const std::string& path, const std::vector<std::string>& columns, std::int64_t last_step)
    : path_(path) {
  std::size_t keep = 0;
  if (std::ifstream in{path, std::ios::binary}) {
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    keep = rows_to_keep(text, columns.size(), last_step);
  }
  if (keep > 0) std::filesystem::resize_file(path, keep);
  f_ = std::fopen(path.c_str(), keep > 0 ? "a" : "w");
  if (!f_) throw IoError(fmt::format("cannot write '{}'", path));
  if (keep == 0) write_header(f_, columns);
}
CsvLog::~CsvLog() {
  if (f_) std::fclose(f_);
}
void CsvLog::row(const std::vector<double>& values) {
  if (!f_) return;
  for (std::size_t k = 0; k < values.size(); ++k) std::fprintf(f_, "%s%.10g", k ? "," : "", values[k]);
  std::fprintf(f_, "\n");
  check();
}
void CsvLog::flush() {
  if (!f_) return;
  std::fflush(f_);
  check();
}
void CsvLog::check() {
  if (!std::ferror(f_)) return;
  std::fclose(f_);  // nothing more is written: a resume cuts the log back to its checkpoint's last whole row
  f_ = nullptr;
  throw IoError(fmt::format("writing '{}' failed (disk full or file size limit?)", path_));
}

}  // namespace gs
