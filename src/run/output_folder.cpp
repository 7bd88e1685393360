#include "run/output_folder.hpp"

#include <regex>

namespace gs::run {
namespace fs = std::filesystem;

namespace {
bool is_output_file(const std::string& file) {
  static const std::regex known(
      R"((state\.h5|checkpoint\.h5|summary\.json|log\.csv|triaxial\.csv|particles\.pvd|contacts\.pvd|)"
      R"(particles_[0-9]+\.vtu|particles_contacts_[0-9]+\.vtp)(\.tmp)?)");
  return std::regex_match(file, known);
}
bool is_saved_state(const std::string& file) {
  static const std::regex state(R"([A-Za-z0-9_+\-][A-Za-z0-9_+\-.]*\.h5(\.tmp)?)");
  return std::regex_match(file, state);
}
}  // namespace

bool is_run_output(const fs::path& name) {
  const auto parts = std::vector<fs::path>(name.begin(), name.end());
  if (parts.size() == 1) return parts[0] == "states" || is_output_file(parts[0].string());
  return parts.size() == 2 && parts[0] == "states" && is_saved_state(parts[1].string());
}

std::vector<fs::path> run_outputs_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const fs::path name = e.path().filename();
    if (name == "states" && e.is_directory() && !e.is_symlink()) {  // never into a linked folder
      for (const auto& s : fs::directory_iterator(e.path()))
        if (is_run_output(name / s.path().filename()) && !s.is_directory()) out.push_back(name / s.path().filename());
    } else if (is_run_output(name) && !e.is_directory()) {
      out.push_back(name);
    }
  }
  return out;
}

void clear_run_outputs(const fs::path& dir) {
  for (const auto& f : run_outputs_in(dir)) fs::remove(dir / f);
  std::error_code ec;
  if (fs::is_directory(dir / "states", ec) && fs::is_empty(dir / "states", ec)) fs::remove(dir / "states");
}

}  // namespace gs::run
