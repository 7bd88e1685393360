#pragma once
// A campaign expanded into runs: every matrix member of every group, dependent groups once per member of
// their source, in an order where each run comes after the run whose state it starts from. Each run's scene
// is resolved (overrides applied, validated) when the plan is made, before anything is written.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "campaign/spec.hpp"

namespace gs::campaign {

struct PlannedRun {
  std::string name;
  std::string group;
  std::string scene;                          // the scene file (absolute)
  std::vector<std::string> overrides;         // group `set`, matrix values, sample.from of a dependent run
  std::map<std::string, std::string> coords;  // matrix key -> value (TOML text), inherited from the source too
  int source = -1;                            // index of the run whose final state this one starts from
  int priority = 0;                           // the group's, raised to the highest of the runs started from it
  std::string scene_text;                     // the resolved scene (Scene::source_text)
  std::string hash;                           // of scene_text and the source's hash (hex)
  std::string dir;                            // OUT/runs/NAME (absolute)
};

struct Plan {
  CampaignSpec spec;
  std::string out;  // absolute
  std::vector<PlannedRun> runs;
};

// Throws CampaignError naming the run or key: an unknown dependency, a cycle, a bad override, a bad scene.
Plan make_plan(const CampaignSpec& spec, const std::string& out_dir);

// FNV-1a 64 of text, as 16 hex digits.
std::string text_hash(const std::string& text);

}  // namespace gs::campaign
