#pragma once
// Rattlers and the force-carrying backbone.
#include <vector>

#include "grainstate/kernels/state.hpp"

namespace gs::analysis {

struct Backbone {
  std::vector<char> rattler;        // per particle
  std::vector<int> coordination;    // force-carrying contacts per particle (0 for rattlers)
  std::vector<char> active_contact; // per contact: both ends in the backbone and a positive force
  int backbone_contacts = 0;
  int rattlers = 0;
  double rattler_fraction = 0;  // x0
  double z = 0;                 // 2 Nc / N  (= z* (1 - x0))
  double z_star = 0;            // 2 Nc / (N (1 - x0))
};

// A contact carries force when its normal force is positive. A backbone particle needs at least
// `min_contacts` force-carrying contacts with other backbone particles (4 frictionless, 2 frictional);
// particles that fail are removed recursively.
Backbone find_backbone(int particles, const std::vector<Contact>& contacts, int min_contacts);

}  // namespace gs::analysis
