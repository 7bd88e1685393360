# gs_cpu_choice(<out>): the compile definitions of the host pair loop's fast path (build_features.hpp),
# chosen from what the C++ compiler reports for the kernels' flags (GS_NATIVE: -march=native when
# GRAINSTATE_NATIVE) and from the cache options GRAINSTATE_LANES, GRAINSTATE_TRANSPOSE, GRAINSTATE_PREFETCH.
#  - lanes: 8 where the compiler defines __AVX512F__, 4 with __AVX__, 1 otherwise (and in CUDA builds, whose
#    kernels' translation units go through nvcc);
#  - transposition: with eight lanes and __AVX512VL__;
#  - prefetch distance: 64 list slots (eight groups of eight lanes) on every CPU.
# An explicit option the compiler cannot honour (8 lanes without AVX-512F, transposition without AVX-512VL)
# stops the configuration with the reason.
include(CheckCXXSourceCompiles)

function(gs_compiler_defines macro out)
  unset(GS_CPU_HAS${macro} CACHE)  # probed at every configure: the kernels' flags may have changed
  set(CMAKE_REQUIRED_FLAGS "${GS_NATIVE}")
  set(CMAKE_REQUIRED_QUIET ON)
  check_cxx_source_compiles("
#ifndef ${macro}
#error no ${macro}
#endif
int main() { return 0; }" GS_CPU_HAS${macro})
  if(GS_CPU_HAS${macro})
    set(${out} ON PARENT_SCOPE)
  else()
    set(${out} OFF PARENT_SCOPE)
  endif()
endfunction()

function(gs_cpu_choice out)
  set(avx512f OFF)
  set(avx512vl OFF)
  set(avx OFF)
  if(NOT "CUDA" IN_LIST Kokkos_DEVICES AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    gs_compiler_defines(__AVX512F__ avx512f)
    gs_compiler_defines(__AVX512VL__ avx512vl)
    gs_compiler_defines(__AVX__ avx)
  endif()
  if(DEFINED GRAINSTATE_MAX_LANES AND GRAINSTATE_LANES STREQUAL "auto")
    message(WARNING "GRAINSTATE_MAX_LANES is replaced by GRAINSTATE_LANES; taking GRAINSTATE_LANES=${GRAINSTATE_MAX_LANES}")
    set(GRAINSTATE_LANES ${GRAINSTATE_MAX_LANES})
  endif()

  if(GRAINSTATE_LANES STREQUAL "auto")
    if(avx512f)
      set(lanes 8)
    elseif(avx)
      set(lanes 4)
    else()
      set(lanes 1)
    endif()
  elseif(GRAINSTATE_LANES MATCHES "^(1|4|8)$")
    set(lanes ${GRAINSTATE_LANES})
    if(lanes EQUAL 8 AND NOT avx512f)
      message(FATAL_ERROR "GRAINSTATE_LANES=8 needs AVX-512F, which the compiler does not report for the kernels' "
                          "flags ('${GS_NATIVE}'); use auto, 4 or 1")
    elseif(lanes EQUAL 4 AND NOT avx)
      message(FATAL_ERROR "GRAINSTATE_LANES=4 needs AVX, which the compiler does not report for the kernels' "
                          "flags ('${GS_NATIVE}'); use auto or 1")
    endif()
  else()
    message(FATAL_ERROR "GRAINSTATE_LANES must be auto, 1, 4 or 8, not '${GRAINSTATE_LANES}'")
  endif()

  if(GRAINSTATE_TRANSPOSE STREQUAL "auto")
    if(lanes EQUAL 8 AND avx512vl)
      set(transpose 1)
    else()
      set(transpose 0)
    endif()
  elseif(GRAINSTATE_TRANSPOSE)
    if(NOT (lanes EQUAL 8 AND avx512vl))
      message(FATAL_ERROR "GRAINSTATE_TRANSPOSE=ON needs eight lanes and AVX-512VL (lanes: ${lanes}, AVX-512VL: "
                          "${avx512vl})")
    endif()
    set(transpose 1)
  else()
    set(transpose 0)
  endif()

  if(GRAINSTATE_PREFETCH STREQUAL "auto")
    set(prefetch 64)
  elseif(GRAINSTATE_PREFETCH MATCHES "^[0-9]+$")
    set(prefetch ${GRAINSTATE_PREFETCH})
  else()
    message(FATAL_ERROR "GRAINSTATE_PREFETCH must be auto or a number of list slots, not '${GRAINSTATE_PREFETCH}'")
  endif()

  message(STATUS "grainstate: host pair loop: lanes ${lanes}, transposition ${transpose}, prefetch ${prefetch} slots "
                 "ahead (the compiler with '${GS_NATIVE}': AVX-512F ${avx512f}, AVX-512VL ${avx512vl}, AVX ${avx})")
  set(${out} GS_LANES=${lanes} GS_ROW_TRANSPOSE=${transpose} GS_PREFETCH_SLOTS=${prefetch} PARENT_SCOPE)
endfunction()
