#pragma once
// Reports of a campaign: OUT/table.md and OUT/table.csv (mean +- sample s.d. of summary keys over the
// matrix members of each run group, rows split by the other matrix keys, the letter's values beside), and
// figures (vis/plot_campaign.py with /usr/bin/python3: sweeps and triaxial loading).
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gs::campaign {

struct Stat {
  int n = 0;
  double mean = 0;
  double sd = 0;  // sample standard deviation (n - 1); NaN when n < 2
};
Stat mean_sd(const std::vector<double>& values);

struct Row {
  std::string group, label, letter;  // label: the group and the matrix values that split it
  int runs = 0;                      // summaries aggregated
  std::map<std::string, Stat> stats;
};

// Rows from campaign.json's content and the summaries of its finished runs (run name -> summary.json).
// Pure: reads no files.
std::vector<Row> aggregate(const nlohmann::json& campaign, const std::map<std::string, nlohmann::json>& summaries);
std::string table_markdown(const std::vector<Row>& rows, const std::vector<std::string>& keys);
std::string table_csv(const std::vector<Row>& rows, const std::vector<std::string>& keys);

// Rebuilds OUT/table.md, OUT/table.csv and OUT/figures/ from OUT/campaign.json and the runs' files.
// Throws CampaignError when campaign.json is missing or unreadable.
void write_reports(const std::string& out_dir, bool quiet);

}  // namespace gs::campaign
