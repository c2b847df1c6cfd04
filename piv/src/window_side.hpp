#pragma once
// Internal to piv/src: the window side as a compile-time constant for the common windows, so
// their loops unroll into a few vector instructions instead of generic loops with run-time trip
// counts (and, for the peak search, branches on random data).

#include <type_traits>

namespace chutelab::piv::detail {

template <class F>
auto with_window_side(int m, F&& f) {
  switch (m) {
    case 16:
      return f(std::integral_constant<int, 16>{});
    case 32:
      return f(std::integral_constant<int, 32>{});
    default:
      return f(std::integral_constant<int, 0>{});
  }
}

}  // namespace chutelab::piv::detail
