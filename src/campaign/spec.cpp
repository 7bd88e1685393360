#include "campaign/spec.hpp"

#include "scene/toml_text.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <toml++/toml.h>

namespace gs::campaign {
namespace {

namespace fs = std::filesystem;

// The keys of one TOML table, each read at most once; finish() rejects the rest by name.
class Keys {
 public:
  Keys(const toml::table& t, std::string where, std::string origin)
      : t_(t), where_(std::move(where)), origin_(std::move(origin)) {}

  const toml::node* take(const char* key) {
    used_.insert(key);
    return t_.get(key);
  }
  std::string string(const char* key, bool required = false) {
    const toml::node* n = take(key);
    if (!n) {
      if (required) fail(key, "is required");
      return "";
    }
    if (!n->is_string()) fail(key, "must be a string");
    return n->as_string()->get();
  }
  std::vector<std::string> strings(const char* key) {
    std::vector<std::string> out;
    const toml::node* n = take(key);
    if (!n) return out;
    if (!n->is_array()) fail(key, "must be an array of strings");
    for (const auto& e : *n->as_array()) {
      if (!e.is_string()) fail(key, "must be an array of strings");
      out.push_back(e.as_string()->get());
    }
    return out;
  }
  void finish() const {
    for (const auto& [k, v] : t_)
      if (!used_.count(std::string(k.str()))) {
        std::string known;
        for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
        throw CampaignError(fmt::format("{}: unknown key '{}{}' (known keys here: {})", origin_, prefix(), k.str(), known));
      }
  }
  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw CampaignError(fmt::format("{}: key '{}{}' {}", origin_, prefix(), key, what));
  }

 private:
  std::string prefix() const { return where_.empty() ? "" : where_ + "."; }
  const toml::table& t_;
  std::string where_, origin_;
  std::set<std::string> used_;
};

// A value as TOML text, and as a label for run names: "sample.seed" = 3 -> "seed3". A float is written in the
// fewest digits that read back as the same double (0.2, not 0.20000000000000001), and stays a TOML float.
std::string toml_text(const toml::node& n) {
  if (const auto* f = n.as_floating_point(); f && std::isfinite(f->get())) {
    std::string text = fmt::format("{}", f->get());
    if (text.find_first_of(".e") == std::string::npos) text += ".0";
    return text;
  }
  std::ostringstream os;
  n.visit([&](const auto& v) { os << v; });
  return os.str();
}
std::string label_of(const std::string& key, const toml::node& n) {
  const std::string last = key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
  std::string value = n.is_string() ? n.as_string()->get() : toml_text(n);
  std::string clean;
  for (char c : value)
    if (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '+') clean += c;
  return last + clean;
}

std::vector<MatrixAxis> parse_matrix(const toml::node* n, Keys& k, const std::string& where) {
  std::vector<MatrixAxis> axes;
  if (!n) return axes;
  if (!n->is_table()) k.fail("matrix", "must be a table of arrays, e.g. \"sample.seed\" = [1, 2, 3]");
  for (const auto& [key, values] : *n->as_table()) {
    const std::string name(key.str());
    const auto* a = values.as_array();
    if (!a || a->empty())
      throw CampaignError(fmt::format("{}: key 'matrix.{}' must be a non-empty array of values", where, name));
    MatrixAxis axis{name, {}, {}};
    for (const auto& v : *a) {
      if (v.is_array() || v.is_table())
        throw CampaignError(fmt::format("{}: key 'matrix.{}' holds an array or table; give plain values", where, name));
      axis.values.push_back(toml_text(v));
      axis.labels.push_back(label_of(name, v));
    }
    axes.push_back(axis);
  }
  return axes;
}

GroupSpec parse_group(const toml::table& t, std::size_t index, const std::string& origin, const fs::path& base) {
  GroupSpec g;
  g.name = Keys(t, "", fmt::format("{}: runs[{}]", origin, index)).string("name", true);
  Keys kg(t, "", fmt::format("{}: runs '{}'", origin, g.name));  // errors name the group from here on
  kg.take("name");
  static const std::regex kName("[A-Za-z0-9][A-Za-z0-9_.-]*");
  if (!std::regex_match(g.name, kName)) kg.fail("name", "must be letters, digits, '_', '.', '-'");
  const std::string scene = kg.string("scene", true);
  g.scene = fs::absolute(base / scene).lexically_normal().string();
  g.set = kg.strings("set");
  g.matrix = parse_matrix(kg.take("matrix"), kg, fmt::format("{}: runs '{}'", origin, g.name));
  g.from = kg.string("from");
  g.letter = kg.string("letter");
  if (!g.letter.empty() && g.letter.find_first_not_of("ABCD") != std::string::npos)
    kg.fail("letter", "must be one of the letter's procedures A, B, C, D");
  g.plot = kg.string("plot");
  if (!g.plot.empty() && g.plot != "sweep" && g.plot != "triaxial") kg.fail("plot", "must be \"sweep\" or \"triaxial\"");
  if (const toml::node* n = kg.take("table")) {
    if (!n->is_boolean()) kg.fail("table", "must be true or false");
    g.table = n->as_boolean()->get();
  }
  if (const toml::node* n = kg.take("priority")) {
    if (!n->is_integer()) kg.fail("priority", "must be an integer (higher starts first; default 0)");
    g.priority = static_cast<int>(n->as_integer()->get());
  }
  kg.finish();
  return g;
}

ReportSpec parse_report(const toml::node* n, const std::string& origin) {
  ReportSpec r;
  if (!n) return r;
  if (!n->is_table()) throw CampaignError(fmt::format("{}: 'report' must be a table", origin));
  Keys k(*n->as_table(), "report", origin);
  if (k.take("keys")) r.keys = k.strings("keys");
  if (k.take("over")) r.over = k.strings("over");
  k.finish();
  return r;
}

}  // namespace

CampaignSpec parse_campaign_text(const std::string& text, const std::string& origin, const std::string& base_dir) {
  toml::table doc = parse_toml<CampaignError>(text, origin);
  CampaignSpec c;
  c.path = origin;
  Keys k(doc, "", origin);
  if (const toml::node* n = k.take("name")) {
    if (!n->is_string()) k.fail("name", "must be a string");
    c.name = n->as_string()->get();
  }
  c.report = parse_report(k.take("report"), origin);
  const toml::node* runs = k.take("runs");
  k.finish();
  if (!runs || !runs->is_array_of_tables() || runs->as_array()->empty())
    throw CampaignError(fmt::format("{}: key 'runs' is required: one [[runs]] table per run group", origin));
  std::set<std::string> names;
  std::size_t index = 0;
  for (const auto& r : *runs->as_array()) {
    c.groups.push_back(parse_group(*r.as_table(), index++, origin, base_dir));
    if (!names.insert(c.groups.back().name).second)
      throw CampaignError(fmt::format("{}: two run groups are named '{}'", origin, c.groups.back().name));
  }
  return c;
}

CampaignSpec parse_campaign(const std::string& path) {
  return parse_campaign_text(read_toml_file<CampaignError>(path, "campaign file"), path,
                             fs::absolute(path).parent_path().string());
}

}  // namespace gs::campaign
