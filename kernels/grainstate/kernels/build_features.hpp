#pragma once
// The host fast path's build-time choices, and what a time step moves through memory.
//
// Three choices shape the host pair loop; CMake makes them per CPU from what the compiler reports for the
// kernels' flags (-march=native with GRAINSTATE_NATIVE) and passes them to the kernels' translation units:
//  - GS_LANES: list slots per SIMD pack (simd.hpp): 8 where the compiler has AVX-512F, 4 with AVX, 1 (one
//    slot at a time) otherwise; CMake option GRAINSTATE_LANES;
//  - GS_ROW_TRANSPOSE: rows move between memory and lanes by transposition (lane_memory.hpp), 1 with eight
//    lanes and AVX-512VL; CMake option GRAINSTATE_TRANSPOSE;
//  - GS_PREFETCH_SLOTS: how many slots ahead the pair loop prefetches partner rows (pair_loop.hpp); 0: none;
//    CMake option GRAINSTATE_PREFETCH.
// A translation unit compiled without them (outside the kernels library) takes what its own compiler flags
// allow, with the same rules. Device passes (CUDA, HIP) and compilers without GCC vector extensions evaluate
// one slot at a time whatever is asked. build_features() reports the choices the kernels library was
// compiled with: it is compiled with the kernels' flags (kernels/build_features.cpp).
#include <cstddef>
#include <string>

#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__) && !defined(__HIP_DEVICE_COMPILE__) && \
    !defined(__NVCC__) && defined(__x86_64__) && defined(__AVX__)
#define GS_LANES_POSSIBLE 1
#else
#define GS_LANES_POSSIBLE 0
#endif

#if !defined(GS_LANES)
#if GS_LANES_POSSIBLE && defined(__AVX512F__)
#define GS_LANES 8
#elif GS_LANES_POSSIBLE
#define GS_LANES 4
#else
#define GS_LANES 1
#endif
#endif
#if GS_LANES != 1 && GS_LANES != 4 && GS_LANES != 8
#error "GS_LANES must be 1, 4 or 8"
#endif
#if GS_LANES == 8 && GS_LANES_POSSIBLE && !defined(__AVX512F__)
#error "GS_LANES = 8 needs AVX-512F in the kernels' compiler flags (GRAINSTATE_NATIVE on an AVX-512 CPU)"
#endif

// the lane count this translation unit runs: 1 where lanes are not possible (device passes)
#if GS_LANES_POSSIBLE && GS_LANES > 1
#define GS_SIMD_LANES GS_LANES
#else
#define GS_SIMD_LANES 1
#endif

#if !defined(GS_ROW_TRANSPOSE)
#if GS_SIMD_LANES == 8 && defined(__AVX512VL__)
#define GS_ROW_TRANSPOSE 1
#else
#define GS_ROW_TRANSPOSE 0
#endif
#endif
#if GS_ROW_TRANSPOSE && GS_SIMD_LANES == 8 && !defined(__AVX512VL__)
#error "GS_ROW_TRANSPOSE with eight lanes needs AVX-512VL (masked 256-bit loads)"
#endif
// transposition is written for eight lanes; fewer lanes move rows lane by lane
#if GS_ROW_TRANSPOSE && GS_SIMD_LANES == 8
#define GS_LANES_TRANSPOSED 1
#else
#define GS_LANES_TRANSPOSED 0
#endif

#if !defined(GS_PREFETCH_SLOTS)
#define GS_PREFETCH_SLOTS 64
#endif
#if GS_PREFETCH_SLOTS < 0
#error "GS_PREFETCH_SLOTS must be >= 0"
#endif

namespace gs {

class Engine;

// What the kernels library was compiled for and with.
struct BuildFeatures {
  std::string cpu;     // the CPU this process runs on (CPUID brand string; "unknown" where there is none)
  std::string isa;     // the widest vector instruction sets the kernels were compiled with, e.g. "AVX-512F/VL"
  int lanes = 1;       // list slots per SIMD pack in the host pair loop (1: one slot at a time)
  bool transposed = false;  // rows moved between memory and lanes by transposition
  int prefetch_slots = 0;   // partner rows prefetched this many slots ahead (0: none)
  // One line: "CPU ...; kernels: ISA, N lanes, transposition on|off, prefetch P slots ahead".
  std::string summary() const;
};
BuildFeatures build_features();

// Bytes a time step moves per phase, counted from the Views' row sizes (STREAM's convention: each array a
// phase reads counts once, each it writes once more; a row read twice in one phase, or a store's
// write-allocate, is not counted): the lower bound of the memory traffic when nothing stays in cache between
// phases. Per bead: x | radius and v | mass rows, f, and (frictional) omega and torque rows, radius, mass, the
// reduced positions at the last list build, the list's offsets. Per list slot: owner and partner, the slot's
// force row ([F] or [F C]) and incoming index where the forces are gathered, and (frictional) the
// tangential history (F_T and h, read and written).
//  - integrate: the first half kick + drift (x, v, f, mass, reference positions; frictional: omega, torque,
//    radius; with the one-thread scatter, clearing f and torque);
//  - forces: the pair loop (owner, partner, history, slot rows written; every bead's x and v rows, and
//    omega, read once; with the scatter, f and torque read and written in place of slot rows);
//  - gather: the gather and second half kick (offsets, incoming index, slot rows read once, f and torque
//    written, v and omega read and written, mass, radius).
struct StepTraffic {
  double integrate = 0, forces = 0, gather = 0;  // bytes per step
  double total() const { return integrate + forces + gather; }
};
// The traffic of `engine`'s layout (its backend and contact model) with `beads` particles and `slots` list slots.
StepTraffic step_traffic(const Engine& engine, std::size_t beads, std::size_t slots);

}  // namespace gs
