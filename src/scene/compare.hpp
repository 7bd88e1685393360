#pragma once
// Two resolved scenes compared key by key (every key of the schema's table, defaults filled in, each stage's
// keys named by its [[stages]] entry): what a resumed run checks against the scene its checkpoint was written
// with.
#include <string>
#include <vector>

#include "grainstate/scene.hpp"

namespace gs {

struct SceneDifference {
  std::string key;     // e.g. "material.young_modulus", "stages.1.pressure", "stages" (their number)
  std::string before;  // the value in the first scene
  std::string after;   // the value in the second
};

// Every key whose value differs between `a` and `b`, in the order of the schema's table.
std::vector<SceneDifference> scene_differences(const Scene& a, const Scene& b);

// Keys a resumed run may change: they alter neither the trajectory nor what is written, only when
// (output.progress_seconds, output.checkpoint_interval) or where it runs (numerics.backend).
bool may_differ_on_resume(const std::string& key);

}  // namespace gs
