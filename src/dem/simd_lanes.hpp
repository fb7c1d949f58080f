// The DEM's contact loops on vectors of the build's instruction set (Google Highway, static
// dispatch): the lane type, the operations hertz_mindlin_lanes needs (contact_kernels.hpp),
// and a gather by index. Included only by the DEM's own sources, which are compiled for one
// target (CMakeLists.txt: MILLSIM_NATIVE, HWY_COMPILE_ONLY_STATIC).
#pragma once

#include <cstddef>

#include "hwy/highway.h"

namespace millsim::simd {

namespace hn = hwy::HWY_NAMESPACE;

using D = hn::ScalableTag<double>;
using V = hn::Vec<D>;
using DI = hn::RebindToSigned<D>;  // int64 lanes
using M = hn::Mask<D>;
inline constexpr std::size_t max_lanes = hn::MaxLanes(D());

// The operations of hertz_mindlin_lanes on vectors of the build's instruction set.
struct VectorLanes {
  using M = hn::Mask<D>;
  D d;
  V splat(double x) const { return hn::Set(d, x); }
  static V sqrt(V x) { return hn::Sqrt(x); }
  V rsqrt(V x) const { return hn::Set(d, 1.0) / hn::Sqrt(x); }
  static V abs(V x) { return hn::Abs(x); }
  static V select(M m, V yes, V no) { return hn::IfThenElse(m, yes, no); }
};

// base[idx[0..lanes)] as a vector (single-precision values widened to double). On AMD's cores a
// hardware gather is slower than loading the lanes one by one and inserting them (measured on
// this project's Zen 5: 0.6 against 0.25 ns per element), so x86 targets build the vector from
// scalar loads.
template <typename T, typename Index>
inline V gather(const T* HWY_RESTRICT base, const Index* HWY_RESTRICT idx) {
#if HWY_TARGET == HWY_AVX3 || HWY_TARGET == HWY_AVX3_DL
  return V{_mm512_set_pd(base[idx[7]], base[idx[6]], base[idx[5]], base[idx[4]], base[idx[3]],
                         base[idx[2]], base[idx[1]], base[idx[0]])};
#elif HWY_TARGET == HWY_AVX2
  return V{_mm256_set_pd(base[idx[3]], base[idx[2]], base[idx[1]], base[idx[0]])};
#else
  const D d;
  alignas(64) double lanes[max_lanes];
  for (std::size_t c = 0; c < hn::Lanes(d); ++c) lanes[c] = base[idx[c]];
  return hn::Load(d, lanes);
#endif
}

}  // namespace millsim::simd
