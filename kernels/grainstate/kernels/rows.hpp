#pragma once
// Kernel-side access to the rows of a View<T*[W]> through its pointer, with the row stride W known at
// compile time. (A rank-2 LayoutRight View keeps its stride at run time, to allow padding: every v(i, c)
// is then an integer multiply, and the hot loops hold the strides in registers they need for data.) The
// Views own the memory and are allocated unpadded; rows_of() checks that on the host. Columns<W> is the same
// for the column-major (LayoutLeft) Views of per-slot data that only the pair loop reads.
#include <stdexcept>
#include <string>
#include <type_traits>

#include "grainstate/kernels/compat.hpp"

namespace gs {

template <int W, class T = double>
struct Rows {
  using const_type = Rows<W, const T>;
  T* data = nullptr;
  KOKKOS_INLINE_FUNCTION T& operator()(int i, int c) const { return data[W * i + c]; }
  // Rows<W, T> -> Rows<W, const T> (not declared for rows that are const already: it would convert to itself).
  template <class U = T, std::enable_if_t<!std::is_const<U>::value, int> = 0>
  KOKKOS_INLINE_FUNCTION operator Rows<W, const U>() const {
    return {data};
  }
  // A hint that row i is read soon (host: a software prefetch into cache; devices: nothing).
  KOKKOS_INLINE_FUNCTION void prefetch(int i) const {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__) && !defined(__HIP_DEVICE_COMPILE__)
    __builtin_prefetch(data + W * i, 0, 3);
#else
    (void)i;
#endif
  }
  // The same for a row that is about to be updated (read, then written).
  KOKKOS_INLINE_FUNCTION void prefetch_for_update(int i) const {
#if (defined(__GNUC__) || defined(__clang__)) && !defined(__CUDA_ARCH__) && !defined(__HIP_DEVICE_COMPILE__)
    __builtin_prefetch(data + W * i, 1, 3);
#else
    (void)i;
#endif
  }
};

// The columns of a LayoutLeft View<T*[W]>: element (k, c) at data[k + stride c]. Consecutive slots of one
// column are adjacent, so the host pair loop moves a column's lanes with one vector load or store.
template <int W, class T = double>
struct Columns {
  T* data = nullptr;
  int stride = 0;
  KOKKOS_INLINE_FUNCTION T& operator()(int k, int c) const { return data[k + stride * c]; }
  KOKKOS_INLINE_FUNCTION T& operator()(int k) const { return data[k]; }
  KOKKOS_INLINE_FUNCTION T* column(int c) const { return data + stride * c; }
};

template <int W, class View>
Columns<W, typename View::value_type> columns_of(const View& v) {
  static_assert(View::rank == 1 || View::rank == 2, "columns_of: a LayoutLeft View<T*[W]> or a View<T*>");
  if constexpr (View::rank == 2) {
    static_assert(std::is_same<typename View::array_layout, Kokkos::LayoutLeft>::value, "columns_of: LayoutLeft");
    if (v.extent(1) != static_cast<std::size_t>(W))
      throw std::logic_error("columns_of: View '" + std::string(v.label()) + "' has not " + std::to_string(W) +
                             " columns");
    return {v.data(), static_cast<int>(v.stride(1))};
  } else {
    return {v.data(), 0};
  }
}

template <int W, class View>
Rows<W, typename View::value_type> rows_of(const View& v) {
  static_assert(View::rank == 2, "rows_of: a View<T*[W]>");
  if (v.extent(0) > 0 && (v.extent(1) != static_cast<std::size_t>(W) || v.stride(0) != static_cast<std::size_t>(W)))
    throw std::logic_error("rows_of: View '" + std::string(v.label()) + "' is not unpadded rows of " +
                           std::to_string(W));
  return {v.data()};
}

}  // namespace gs
