#include "grainstate/analysis/coordination.hpp"

#include <deque>

namespace gs::analysis {

Backbone find_backbone(int n, const std::vector<Contact>& contacts, int min_contacts) {
  Backbone b;
  b.rattler.assign(n, 0);
  b.coordination.assign(n, 0);
  b.active_contact.assign(contacts.size(), 0);
  std::vector<std::vector<int>> touching(n);  // contact indices per particle
  for (std::size_t c = 0; c < contacts.size(); ++c) {
    if (!(contacts[c].normal_force > 0)) continue;
    b.active_contact[c] = 1;
    touching[contacts[c].i].push_back(static_cast<int>(c));
    touching[contacts[c].j].push_back(static_cast<int>(c));
    ++b.coordination[contacts[c].i];
    ++b.coordination[contacts[c].j];
  }
  std::deque<int> queue;
  for (int i = 0; i < n; ++i)
    if (b.coordination[i] < min_contacts) {
      b.rattler[i] = 1;
      queue.push_back(i);
    }
  while (!queue.empty()) {
    const int i = queue.front();
    queue.pop_front();
    for (int c : touching[i]) {
      if (!b.active_contact[c]) continue;
      b.active_contact[c] = 0;
      const int other = contacts[c].i == i ? contacts[c].j : contacts[c].i;
      --b.coordination[i];
      --b.coordination[other];
      if (!b.rattler[other] && b.coordination[other] < min_contacts) {
        b.rattler[other] = 1;
        queue.push_back(other);
      }
    }
  }
  for (int i = 0; i < n; ++i) b.rattlers += b.rattler[i];
  for (char a : b.active_contact) b.backbone_contacts += a;
  b.rattler_fraction = n > 0 ? static_cast<double>(b.rattlers) / n : 0.0;
  b.z = n > 0 ? 2.0 * b.backbone_contacts / n : 0.0;
  b.z_star = b.rattlers < n ? 2.0 * b.backbone_contacts / (n - b.rattlers) : 0.0;
  return b;
}

}  // namespace gs::analysis
