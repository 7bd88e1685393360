#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <fcntl.h>
#include <unistd.h>

#include "grainstate/io.hpp"

namespace gs {

void write_file_atomically(const std::string& path, const void* data, std::size_t size) {
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(fmt::format("cannot create '{}': {}", tmp, std::strerror(errno)));
  std::size_t done = 0;
  int err = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, static_cast<const char*>(data) + done, size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      err = n < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (err == 0 && ::fsync(fd) != 0) err = errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  std::error_code ec;
  if (err == 0) std::filesystem::rename(tmp, path, ec);
  if (err != 0 || ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw IoError(fmt::format("writing '{}' failed: {}", path, err != 0 ? std::strerror(err) : ec.message()));
  }
}

void write_text_file(const std::string& path, const std::string& text) {
  write_file_atomically(path, text.data(), text.size());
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
