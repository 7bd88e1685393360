// build_features() and step_traffic() (build_features.hpp). Compiled with the kernels' flags and
// definitions, so that what it reports is what the pair loop's translation unit was compiled with.
#include "grainstate/kernels/build_features.hpp"

#include <Kokkos_Core.hpp>
#include <cstring>
#include <type_traits>

#include "grainstate/kernels/contact_history.hpp"
#include "grainstate/kernels/engine.hpp"
#include "grainstate/kernels/force_sinks.hpp"
#include "grainstate/kernels/neighbor_list.hpp"
#include "grainstate/kernels/pair_loop.hpp"
#include "grainstate/kernels/particles.hpp"

#if (defined(__GNUC__) || defined(__clang__)) && defined(__x86_64__) && !defined(__CUDA_ARCH__)
#include <cpuid.h>
#define GS_HAVE_CPUID 1
#else
#define GS_HAVE_CPUID 0
#endif

namespace gs {
namespace {

std::string cpu_brand() {
#if GS_HAVE_CPUID
  unsigned regs[12] = {};
  if (__get_cpuid_max(0x80000000u, nullptr) < 0x80000004u) return "unknown";
  for (unsigned leaf = 0; leaf < 3; ++leaf)
    __get_cpuid(0x80000002u + leaf, &regs[4 * leaf], &regs[4 * leaf + 1], &regs[4 * leaf + 2], &regs[4 * leaf + 3]);
  char text[sizeof regs + 1] = {};
  std::memcpy(text, regs, sizeof regs);
  std::string s(text);
  const auto first = s.find_first_not_of(' ');
  const auto last = s.find_last_not_of(' ');
  return first == std::string::npos ? "unknown" : s.substr(first, last - first + 1);
#else
  return "unknown";
#endif
}

constexpr const char* compiled_isa() {
#if defined(__AVX512F__) && defined(__AVX512VL__)
  return "AVX-512F/VL";
#elif defined(__AVX512F__)
  return "AVX-512F";
#elif defined(__AVX2__)
  return "AVX2";
#elif defined(__AVX__)
  return "AVX";
#elif defined(__x86_64__)
  return "x86-64 (SSE2)";
#else
  return "no x86 vector extensions";
#endif
}

// Bytes of one row of a View<T*[W]> (W T's) or one entry of a View<T*>.
template <class View>
constexpr double row_bytes() {
  return static_cast<double>(sizeof(std::remove_pointer_t<typename View::data_type>));
}

// What force_sum_for() asks of a contact law.
template <bool Frictional>
struct LawTag {
  static constexpr bool frictional = Frictional;
};

// The traffic of one engine layout: execution space Space, frictional or not (step_traffic's accounting).
template <class Space, bool Frictional>
StepTraffic traffic_of(double n, double s) {
  using Particles = ParticleViews<Space>;
  using Int = typename NeighborList<Space>::IntView;
  using History = TangentialHistory<typename Space::memory_space>;
  const double P = row_bytes<typename Particles::Padded>(), V = row_bytes<typename Particles::Vectors>(),
               S = row_bytes<typename Particles::Scalars>(), I = row_bytes<Int>();
  const double slot_row = SlotOutput<typename Space::memory_space, Frictional>::kWidth * S;
  const double history = row_bytes<typename History::Force>() + row_bytes<typename History::Overlap>();
  const bool scatter = force_sum_for<Space, LawTag<Frictional>>() == ForceSum::Scatter;
  StepTraffic t;
  // kick + drift: x, v read and written; f, mass, reference positions read
  t.integrate = n * (4 * P + 2 * V + S);
  if (Frictional) t.integrate += n * (3 * V + S);  // omega read and written, torque and radius read
  if (scatter) t.integrate += n * (Frictional ? 2 * V : V);  // f (and torque) cleared
  // pair loop: owner and partner per slot, every bead's x and v (omega) rows once
  t.forces = s * 2 * I + n * (2 * P + (Frictional ? V : 0));
  if (Frictional) t.forces += s * 2 * history;  // F_T and h read and written
  t.forces += scatter ? n * 2 * (Frictional ? 2 * V : V) : s * slot_row;
  // gather + second kick: v read and written, mass read, f written (scatter: read), omega read and written,
  // torque written (scatter: read and written), radius read
  t.gather = n * (2 * P + V + S);
  if (Frictional) t.gather += n * (2 * V + V + S) + (scatter ? n * V : 0);
  if (!scatter) t.gather += n * 2 * I + s * (I + slot_row);  // offsets, in_offsets; incoming index, slot rows
  return t;
}

template <class Space>
StepTraffic traffic_on(bool frictional, double n, double s) {
  return frictional ? traffic_of<Space, true>(n, s) : traffic_of<Space, false>(n, s);
}

}  // namespace

std::string BuildFeatures::summary() const {
  return "CPU " + cpu + "; kernels: " + isa + ", " + std::to_string(lanes) + (lanes == 1 ? " lane" : " lanes") +
         ", transposition " + (transposed ? "on" : "off") + ", prefetch " +
         (prefetch_slots > 0 ? std::to_string(prefetch_slots) + " slots ahead" : std::string("off"));
}

BuildFeatures build_features() {
  BuildFeatures b;
  b.cpu = cpu_brand();
  b.isa = compiled_isa();
#if GS_HAVE_LANES
  b.lanes = kLanes;
  b.transposed = GS_LANES_TRANSPOSED != 0;
  b.prefetch_slots = kPrefetchSlots;
#endif
  return b;
}

StepTraffic step_traffic(const Engine& engine, std::size_t beads, std::size_t slots) {
  const double n = static_cast<double>(beads), s = static_cast<double>(slots);
  const std::string b = engine.backend();
#ifdef KOKKOS_ENABLE_SERIAL
  if (b == "serial") return traffic_on<Kokkos::Serial>(engine.frictional(), n, s);
#endif
#ifdef KOKKOS_ENABLE_OPENMP
  if (b == "openmp") return traffic_on<Kokkos::OpenMP>(engine.frictional(), n, s);
#endif
  return traffic_on<Kokkos::DefaultExecutionSpace>(engine.frictional(), n, s);
}

}  // namespace gs
