#include "campaign/plan.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include "grainstate/scene.hpp"

namespace gs::campaign {
namespace {

namespace fs = std::filesystem;
constexpr std::size_t kMaxRunName = 200;

// The group a `from` names: a group by its name, or the group whose runs' names start with "GROUP_".
int source_group(const CampaignSpec& c, const GroupSpec& g) {
  int best = -1;
  for (std::size_t k = 0; k < c.groups.size(); ++k) {
    const auto& name = c.groups[k].name;
    if (g.from == name) return static_cast<int>(k);
    if (g.from.rfind(name + "_", 0) == 0 && (best < 0 || name.size() > c.groups[best].name.size()))
      best = static_cast<int>(k);
  }
  if (best < 0)
    throw CampaignError(fmt::format("{}: runs '{}': from = '{}' names no run of this campaign", c.path, g.name, g.from));
  return best;
}

// Groups in an order where every source comes before its dependents; a cycle is an error naming it.
std::vector<int> group_order(const CampaignSpec& c) {
  std::vector<int> source(c.groups.size(), -1), state(c.groups.size(), 0), order;
  for (std::size_t k = 0; k < c.groups.size(); ++k)
    if (!c.groups[k].from.empty()) source[k] = source_group(c, c.groups[k]);
  for (std::size_t k = 0; k < c.groups.size(); ++k) {
    std::vector<int> chain;
    for (int g = static_cast<int>(k); g >= 0 && state[g] != 2; g = source[g]) {
      if (state[g] == 1) {
        std::string cycle;
        for (int x : chain) cycle += c.groups[x].name + " -> ";
        throw CampaignError(fmt::format("{}: dependency cycle: {}{}", c.path, cycle, c.groups[g].name));
      }
      state[g] = 1;
      chain.push_back(g);
    }
    for (auto it = chain.rbegin(); it != chain.rend(); ++it) {
      state[*it] = 2;
      order.push_back(*it);
    }
  }
  return order;
}

// The matrix members of one group: name suffixes, overrides and coordinates, in file order.
struct Member {
  std::string suffix;
  std::vector<std::string> overrides;
  std::map<std::string, std::string> coords;
};
std::vector<Member> members(const GroupSpec& g) {
  std::vector<Member> out(1);
  for (const auto& axis : g.matrix) {
    std::vector<Member> next;
    for (const auto& m : out)
      for (std::size_t v = 0; v < axis.values.size(); ++v) {
        Member x = m;
        x.suffix += "_" + axis.labels[v];
        x.overrides.push_back(axis.key + "=" + axis.values[v]);
        x.coords[axis.key] = axis.values[v];
        next.push_back(x);
      }
    out = next;
  }
  return out;
}

std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
  return q + "\"";
}

void resolve(PlannedRun& r, const std::vector<PlannedRun>& done, const std::string& path) {
  try {
    r.scene_text = load_scene(r.scene, r.overrides).source_text;
  } catch (const SceneError& e) {
    throw CampaignError(fmt::format("{}: run '{}': {}", path, r.name, e.what()));
  }
  r.hash = text_hash(r.scene_text + (r.source >= 0 ? done[r.source].hash : std::string()));
}

// The runs of one group, appended to `runs` (sources already there).
void expand_group(const Plan& p, const GroupSpec& g, std::vector<PlannedRun>& runs) {
  std::vector<int> sources = {-1};
  if (!g.from.empty()) {
    sources.clear();
    for (std::size_t k = 0; k < runs.size(); ++k)
      if (runs[k].group == g.from || runs[k].name == g.from) sources.push_back(static_cast<int>(k));
    if (sources.empty())
      throw CampaignError(fmt::format("{}: runs '{}': from = '{}' names no run of this campaign", p.spec.path, g.name, g.from));
  }
  for (int s : sources) {
    const std::string from_suffix = s < 0 ? "" : runs[s].name.substr(runs[s].group.size());
    for (const auto& m : members(g)) {
      PlannedRun r;
      r.name = g.name + from_suffix + m.suffix;
      r.group = g.name;
      r.scene = g.scene;
      r.overrides = g.set;
      r.overrides.insert(r.overrides.end(), m.overrides.begin(), m.overrides.end());
      r.source = s;
      r.priority = g.priority;
      if (s >= 0) {
        r.coords = runs[s].coords;
        r.overrides.push_back("sample.from=" + quoted(runs[s].dir + "/state.h5"));
      }
      for (const auto& [k, v] : m.coords) r.coords[k] = v;
      r.dir = (fs::path(p.out) / "runs" / r.name).string();
      resolve(r, runs, p.spec.path);
      runs.push_back(r);
    }
  }
}

}  // namespace

std::string text_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return fmt::format("{:016x}", h);
}

Plan make_plan(const CampaignSpec& spec, const std::string& out_dir) {
  Plan p;
  p.spec = spec;
  p.out = fs::absolute(out_dir).lexically_normal().string();
  while (p.out.size() > 1 && p.out.back() == '/') p.out.pop_back();
  for (int g : group_order(spec)) expand_group(p, spec.groups[g], p.runs);
  std::set<std::string> names;
  for (const auto& r : p.runs) {
    if (!names.insert(r.name).second)
      throw CampaignError(fmt::format("{}: two runs are named '{}' (rename a group)", spec.path, r.name));
    if (r.name.size() > kMaxRunName)  // a folder name, with room for the files a run writes beside it
      throw CampaignError(fmt::format("{}: the run name '{}...' has {} characters, more than {} (shorten the group "
                                      "name or the matrix keys)",
                                      spec.path, r.name.substr(0, 40), r.name.size(), kMaxRunName));
  }
  // Dependents come after their sources: one backward pass gives each source its dependents' priority.
  for (std::size_t k = p.runs.size(); k-- > 0;)
    if (const int s = p.runs[k].source; s >= 0) p.runs[s].priority = std::max(p.runs[s].priority, p.runs[k].priority);
  return p;
}

}  // namespace gs::campaign
