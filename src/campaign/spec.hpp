#pragma once
// Campaign files (docs/campaign.md): run groups, each a scene times a matrix of overrides, optionally
// started from the states of another group's runs, and the report to make. Parsing validates every key:
// an unknown key, a wrong type or an empty matrix is a CampaignError naming the key and the group.
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace gs::campaign {

struct CampaignError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// One matrix key: its values as TOML text (for --set) and as name labels ("seed1").
struct MatrixAxis {
  std::string key;
  std::vector<std::string> values;
  std::vector<std::string> labels;
};

struct GroupSpec {
  std::string name;
  std::string scene;             // absolute path (given relative to the campaign file)
  std::vector<std::string> set;  // KEY=VALUE overrides for every run of the group
  std::vector<MatrixAxis> matrix;
  std::string from;              // a group or a run whose final states the runs start from ("" : none)
  std::string letter;            // "A".."D": the letter's values go beside this group's table row
  std::string plot;              // "" | "sweep" | "triaxial"
  std::optional<bool> table;     // in table.md (default: groups without `from`)
  int priority = 0;              // ready runs of higher priority start first (their sources inherit it)
};

struct ReportSpec {
  std::vector<std::string> keys = {"phi", "z_star", "rattler_fraction"};  // summary keys in the table
  std::vector<std::string> over = {"sample.seed"};  // matrix keys averaged over (the others split rows)
};

struct CampaignSpec {
  std::string name = "campaign";
  std::string path;  // the campaign file
  std::vector<GroupSpec> groups;
  ReportSpec report;
};

CampaignSpec parse_campaign(const std::string& path);
// `base_dir`: where relative scene paths start.
CampaignSpec parse_campaign_text(const std::string& text, const std::string& origin, const std::string& base_dir);

}  // namespace gs::campaign
