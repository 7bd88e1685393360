// Backend dispatch: which execution spaces this Kokkos build enables, and make_engine's choice of space and
// contact law. Every EngineImpl (engine_impl.hpp) is instantiated here.
#include <Kokkos_Core.hpp>
#include <stdexcept>

#include "grainstate/kernels/engine.hpp"
#include "grainstate/kernels/engine_impl.hpp"

namespace gs {

std::vector<std::string> available_backends() {
  std::vector<std::string> b;
#ifdef KOKKOS_ENABLE_SERIAL
  b.push_back("serial");
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  b.push_back("openmp");
#endif
#ifdef KOKKOS_ENABLE_CUDA
  b.push_back("cuda");
#endif
  return b;
}

namespace detail {

// The contact law of `c` on execution space Space; Source: a State and its contact history, or a checkpoint.
template <class Space, class... Source>
std::unique_ptr<Engine> make_for_space(const EngineConfig& c, const std::string& name, const Source&... s) {
  const bool frictional = c.model == ContactModel::Frictional ||
                          (c.model == ContactModel::Auto && c.material.friction > 0.0);
  if (!frictional && c.material.friction > 0.0)
    throw std::runtime_error("friction > 0 requested with the frictionless contact model");
  if (frictional) return std::make_unique<EngineImpl<Space, FrictionalHertzMindlin>>(s..., c, name);
  return std::make_unique<EngineImpl<Space, FrictionlessHertz>>(s..., c, name);
}

template <class... Source>
std::unique_ptr<Engine> make_engine_from(const EngineConfig& c, const Source&... s) {
  if (!(c.time_step > 0)) throw std::runtime_error("time step must be positive");
  std::string b = c.backend;
  if (b == "default") b = available_backends().back();
#ifdef KOKKOS_ENABLE_SERIAL
  if (b == "serial") return make_for_space<Kokkos::Serial>(c, b, s...);
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  if (b == "openmp") return make_for_space<Kokkos::OpenMP>(c, b, s...);
#endif
#ifdef KOKKOS_ENABLE_CUDA
  if (b == "cuda") return make_for_space<Kokkos::Cuda>(c, b, s...);
#endif
  std::string list;
  for (const auto& n : available_backends()) list += " " + n;
  throw std::runtime_error("backend '" + c.backend + "' is not available in this Kokkos build (available:" + list +
                           ")");
}

}  // namespace detail

std::unique_ptr<Engine> make_engine(const State& s, const EngineConfig& c) {
  if (s.particles.size() == 0) throw std::runtime_error("the sample has no particles");
  return detail::make_engine_from(c, s, static_cast<const std::vector<Contact>*>(nullptr));
}

std::unique_ptr<Engine> make_engine(const State& s, const EngineConfig& c, const std::vector<Contact>& history) {
  if (s.particles.size() == 0) throw std::runtime_error("the sample has no particles");
  return detail::make_engine_from(c, s, &history);
}

std::unique_ptr<Engine> make_engine(const EngineCheckpoint& ck, const EngineConfig& c) {
  if (ck.state.particles.size() == 0) throw std::runtime_error("the checkpoint has no particles");
  EngineConfig cc = c;
  cc.model = ck.frictional() ? ContactModel::Frictional : ContactModel::Frictionless;
  if (cc.model == ContactModel::Frictionless && cc.material.friction > 0)
    throw std::runtime_error("the checkpoint was written by a frictionless engine; it cannot continue with friction");
  return detail::make_engine_from(cc, ck);
}

}  // namespace gs
