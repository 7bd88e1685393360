#pragma once
// The contact law an engine runs, built from the material: one overload per compiled law.
#include "grainstate/kernels/contact_law.hpp"

namespace gs {

template <class Law>
Law make_law(const MaterialParams& m);

template <>
inline FrictionlessHertz make_law<FrictionlessHertz>(const MaterialParams& m) {
  return FrictionlessHertz{HertzNormal{contact::effective_young(m)}, ViscousDamping{m.damping_ratio}, NoFriction{}};
}

template <>
inline FrictionalHertzMindlin make_law<FrictionalHertzMindlin>(const MaterialParams& m) {
  return FrictionalHertzMindlin{HertzNormal{contact::effective_young(m)}, ViscousDamping{m.damping_ratio},
                                MindlinTangential{contact::effective_shear(m), m.friction}};
}

}  // namespace gs
