// Farassat 1A loading noise of compact dipoles, resampled onto each observer's grid: a CPU
// kernel (XLA FFI) computing what qsam_jax.source._farassat._pressure_at_observers computes,
// with the same floating-point operations in the same order (see _fast_farassat.py).
//
// Per observer (threads: OpenMP over blocks of kBlock observers, each source taken for all the
// observers of a block in turn, so that its samples stay in the core's cache), per source, in
// two passes over the source samples k:
//   1. the relative delay, knot index c_k / offset delta_k (`_knot_grid`) and 1 - M_r at every
//      sample (the least 1 - M_r is taken over all of them);
//   2. the pressure (eq 2.19, `_dipole_pressure`) only at the samples whose cubic reaches the
//      grid 0 <= j < n_t, with the neighbours its three-point slopes need (the knots are sorted
//      while M_r < 1, so that is one contiguous range and the result is unchanged);
// then the C^1 cubic Hermite of each interval (`_interval_cubics`) is evaluated at the grid
// points it holds, c_k <= j < c_{k+1} (a sequential merge: each interval writes a fixed kLanes
// values from c_k on and the next one overwrites those past c_{k+1}), and summed over the
// sources in their order. rsqrt is computed as 1 / sqrt (XLA's may differ by an ulp).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#ifdef _OPENMP
#include <omp.h>
#endif

#include "xla/ffi/api/ffi.h"

namespace ffi = xla::ffi;

namespace {

// Observer parameters, one row of 6 per observer (computed by the Python side exactly as the
// XLA path does): floor(start_index), start_index - floor(start_index), the exact split hi + lo
// of the step ratio, c * window_step (ft per step), window_step.
enum { kStartFloor, kStartFraction, kRatioHi, kRatioLo, kSoundSpeedSteps, kWindowStep, kParams };

template <typename T>
inline int32_t to_int32(T x) {
  // XLA's float -> s32 conversion saturates (x >= 2^31 gives INT32_MAX, in float32 and float64
  // alike) and sends NaN to 0; so does this. Below 2^31 the truncation is exact.
  if (!(x == x)) return 0;
  const T two_31 = static_cast<T>(2147483648.0);
  if (x >= two_31) return std::numeric_limits<int32_t>::max();
  return static_cast<int32_t>(std::max(x, -two_31));
}

// Values written per interval at once in the merge (intervals are a few grid steps long).
constexpr int32_t kLanes = 8;

// Observers per block: each source's samples are read once per block of observers, from the
// core's own cache, rather than once per observer from the shared one.
constexpr int64_t kBlock = 8;

template <typename T>
struct Scratch {
  std::vector<T> fraction0, base;  // the knot grid's source-independent part, per observer of the block
  std::vector<T> inverse, doppler, offset, pressure, slope, h, d, quadratic, cubic, spread;
  std::vector<int32_t> index;
  explicit Scratch(int64_t n_tau)
      : fraction0(kBlock * n_tau), base(kBlock * n_tau), inverse(n_tau), doppler(n_tau), offset(n_tau),
        pressure(n_tau), slope(n_tau), h(n_tau), d(n_tau), quadratic(n_tau), cubic(n_tau), index(n_tau) {}
  // Grid points 0 <= j < n_t, and kLanes past the end for the last chunk.
  T* spread_for(int64_t n_t) {
    if (spread.size() < static_cast<size_t>(n_t + kLanes)) spread.resize(n_t + kLanes);
    return spread.data();
  }
};

// One observer's constants (its row of `params`, its distance from its reference point) and
// the source-independent part of its knot grid (`_knot_grid`), fraction0 and base (n_tau each).
template <typename T>
struct Observer {
  T ox, oy, oz, rx, ry, rz, tx, ty, tz, reference_distance, sound_speed_steps, window_step;
  T *fraction0, *base, *row, *min_doppler;
};

template <typename T>
Observer<T> observer_setup(int64_t o, int64_t n_tau, int64_t n_t, const T* __restrict observers,
                           const T* __restrict reference, const T* __restrict params,
                           const T* __restrict residual, T* __restrict fraction0, T* __restrict base,
                           T* __restrict row, T* __restrict min_doppler) {
  Observer<T> v;
  v.ox = observers[3 * o], v.oy = observers[3 * o + 1], v.oz = observers[3 * o + 2];
  v.rx = reference[3 * o], v.ry = reference[3 * o + 1], v.rz = reference[3 * o + 2];
  const T* p = params + kParams * o;
  const T start_floor = p[kStartFloor], start_fraction = p[kStartFraction], hi = p[kRatioHi], lo = p[kRatioLo];
  v.sound_speed_steps = p[kSoundSpeedSteps], v.window_step = p[kWindowStep];
  v.tx = v.ox - v.rx, v.ty = v.oy - v.ry, v.tz = v.oz - v.rz;
  v.reference_distance = std::sqrt(v.tx * v.tx + v.ty * v.ty + v.tz * v.tz);
  for (int64_t k = 0; k < n_tau; ++k) {
    const T kk = static_cast<T>(static_cast<int32_t>(k));
    const T whole = kk * hi;
    const T whole_floor = std::floor(whole);
    fraction0[k] = (((whole - whole_floor) + start_fraction) + kk * lo) + residual[k] / v.window_step;
    base[k] = whole_floor + start_floor;
  }
  std::fill(row, row + n_t, T(0));
  v.fraction0 = fraction0, v.base = base, v.row = row, v.min_doppler = min_doppler;
  return v;
}

// Source s's pressure at observer v, resampled and added to v's row (rows sum the sources in order).
template <typename T>
__attribute__((noinline)) void observer_source(
    const Observer<T>& v, int64_t s, int64_t n_tau, int64_t n_t, const T* __restrict position,
    const T* __restrict mach, const T* __restrict mach_rate, const T* __restrict force,
    const T* __restrict force_rate, const T* __restrict one_minus_m2, const T* __restrict force_mach,
    T sound_speed, Scratch<T>& w) {
  const T four_pi = static_cast<T>(4.0 * M_PI);
  const T ox = v.ox, oy = v.oy, oz = v.oz, rx = v.rx, ry = v.ry, rz = v.rz, tx = v.tx, ty = v.ty, tz = v.tz;
  const T reference_distance = v.reference_distance, sound_speed_steps = v.sound_speed_steps;
  const T* __restrict fraction0 = v.fraction0;
  const T* __restrict base = v.base;
  T* __restrict row = v.row;
  T* __restrict min_doppler = v.min_doppler;
  T* __restrict inverse = w.inverse.data();
  T* __restrict doppler = w.doppler.data();
  T* __restrict offset = w.offset.data();
  int32_t* __restrict index = w.index.data();
  T* __restrict pressure = w.pressure.data();
  T* __restrict h = w.h.data();
  T* __restrict d = w.d.data();
  T* __restrict m = w.slope.data();
  T* __restrict quadratic = w.quadratic.data();
  T* __restrict cubic = w.cubic.data();
  const T *px = position + 3 * s * n_tau, *py = px + n_tau, *pz = py + n_tau;
  const T *mx = mach + 3 * s * n_tau, *my = mx + n_tau, *mz = my + n_tau;
  // Pass 1: delay (`_dipole_pressure`), knot grid (`_knot_grid`), 1 - M_r.
  T least = std::numeric_limits<T>::infinity();
  int nan = 0;  // a NaN 1 - M_r makes the least NaN, as jnp.min does
#pragma omp simd reduction(min : least) reduction(| : nan)
  for (int64_t k = 0; k < n_tau; ++k) {
    const T sx = ox - px[k], sy = oy - py[k], sz = oz - pz[k];
    const T distance_squared = sx * sx + sy * sy + sz * sz;
    const T inv = T(1) / std::sqrt(distance_squared);
    inverse[k] = inv;
    const T dop = T(1) - (mx[k] * (sx * inv) + my[k] * (sy * inv) + mz[k] * (sz * inv));
    doppler[k] = dop;
    least = std::min(least, dop);
    nan |= !(dop == dop);
    const T qx = rx - px[k], qy = ry - py[k], qz = rz - pz[k];
    const T delay =
        (qx * (sx + tx) + qy * (sy + ty) + qz * (sz + tz)) / (distance_squared * inv + reference_distance);
    const T fraction = fraction0[k] + delay / sound_speed_steps;
    const T up = std::ceil(fraction);
    index[k] = to_int32(base[k] + up);
    offset[k] = up - fraction;
  }
  min_doppler[s] = nan ? std::numeric_limits<T>::quiet_NaN() : least;

  // The intervals [c_k, c_{k+1}) reaching the grid: first, k_lo, and last, k_hi.
  int64_t k_lo = 0;
  while (k_lo < n_tau - 1 && index[k_lo + 1] <= 0) ++k_lo;
  int64_t k_hi = n_tau - 2;
  while (k_hi >= 0 && index[k_hi] >= n_t) --k_hi;
  if (k_lo > k_hi) return;
  const int64_t a = std::max<int64_t>(0, k_lo - 1), b = std::min<int64_t>(n_tau - 1, k_hi + 2);

  // Pass 2: the pressure (eq 2.19) at knots a..b.
  const T *ax = mach_rate + 3 * s * n_tau, *ay = ax + n_tau, *az = ay + n_tau;
  const T *fx = force + 3 * s * n_tau, *fy = fx + n_tau, *fz = fy + n_tau;
  const T *gx = force_rate + 3 * s * n_tau, *gy = gx + n_tau, *gz = gy + n_tau;
  const T* om2 = one_minus_m2 + s * n_tau;
  const T* fm = force_mach + s * n_tau;
  for (int64_t k = a; k <= b; ++k) {
    const T inv = inverse[k];
    const T ux = (ox - px[k]) * inv, uy = (oy - py[k]) * inv, uz = (oz - pz[k]) * inv;
    const T amplification = T(1) / doppler[k];
    const T force_r = fx[k] * ux + fy[k] * uy + fz[k] * uz;
    const T far =
        ((gx[k] * ux + gy[k] * uy + gz[k] * uz) + force_r * (ax[k] * ux + ay[k] * uy + az[k] * uz) * amplification) /
        sound_speed;
    const T near = (force_r * om2[k] * amplification - fm[k]) * inv;
    pressure[k] = (far + near) * inv * (amplification * amplification) / four_pi;
  }

  // `_interval_cubics` on intervals a..b-1: lengths h, divided differences d, slopes m, and the
  // cubic's coefficients p + m x + C x^2 + D x^3.
  for (int64_t k = a; k < b; ++k) {
    h[k] = (static_cast<T>(index[k + 1]) - offset[k + 1]) - (static_cast<T>(index[k]) - offset[k]);
    d[k] = (pressure[k + 1] - pressure[k]) / h[k];
  }
  for (int64_t k = a + 1; k < b; ++k) m[k] = (h[k] * d[k - 1] + h[k - 1] * d[k]) / (h[k - 1] + h[k]);
  if (a == 0) m[0] = ((T(2) * h[0] + h[1]) * d[0] - h[0] * d[1]) / (h[0] + h[1]);
  if (b == n_tau - 1) {
    const int64_t l = n_tau - 2;
    m[l + 1] = ((T(2) * h[l] + h[l - 1]) * d[l] - h[l] * d[l - 1]) / (h[l] + h[l - 1]);
  }
  int32_t narrow = 1;  // knots sorted and no interval longer than kLanes steps
#pragma omp simd reduction(& : narrow)
  for (int64_t k = k_lo; k <= k_hi; ++k) {
    quadratic[k] = (T(3) * d[k] - T(2) * m[k] - m[k + 1]) / h[k];
    cubic[k] = (m[k] + m[k + 1] - T(2) * d[k]) / (h[k] * h[k]);
    // 0 <= c_{k+1} - c_k <= kLanes, without signed overflow: a negative gap wraps to a large one.
    const uint32_t gap = static_cast<uint32_t>(index[k + 1]) - static_cast<uint32_t>(index[k]);
    narrow &= gap <= static_cast<uint32_t>(kLanes);
  }
  // The merge: interval k holds the grid points c_k <= j < c_{k+1}; of them, those in the
  // grid, begin <= j < end. Each interval writes its values from begin on in whole chunks of
  // kLanes (fixed-length loops vectorise), in order, so that the next interval overwrites what
  // lies past end: spread[j] ends up the value of the interval holding j.
  const int32_t first = std::max<int32_t>(index[k_lo], 0);
  const int32_t last = std::min<int32_t>(std::max<int32_t>(index[k_hi + 1], 0), n_t);
  T* __restrict spread = w.spread_for(n_t);
  auto general = [&](int64_t k) {
    const int32_t begin = std::max<int32_t>(index[k], 0);
    const int32_t end = std::min<int32_t>(std::max<int32_t>(index[k + 1], 0), n_t);
    if (begin >= end) return;  // no grid point in it
    const T value0 = pressure[k], m0 = m[k], c2 = quadratic[k], c3 = cubic[k], off = offset[k];
    const int32_t skip = static_cast<int32_t>(static_cast<int64_t>(begin) - index[k]);  // j - c_k at begin
    for (int32_t chunk = 0; chunk < end - begin; chunk += kLanes) {
      T* __restrict dst = spread + begin + chunk;
#pragma omp simd
      for (int32_t i = 0; i < kLanes; ++i) {
        const T x = static_cast<T>(skip + chunk + i) + off;
        dst[i] = value0 + x * (m0 + x * (c2 + x * c3));
      }
    }
  };
  if (narrow && k_hi - k_lo >= 2) {
    // The intervals between the first and the last start inside the grid (0 < c_k < n_t) and
    // need one chunk each, written from c_k (empty ones are overwritten by the next).
    general(k_lo);
    for (int64_t k = k_lo + 1; k < k_hi; ++k) {
      const T value0 = pressure[k], m0 = m[k], c2 = quadratic[k], c3 = cubic[k], off = offset[k];
      T* __restrict dst = spread + index[k];
#pragma omp simd
      for (int32_t i = 0; i < kLanes; ++i) {
        const T x = static_cast<T>(i) + off;
        dst[i] = value0 + x * (m0 + x * (c2 + x * c3));
      }
    }
    general(k_hi);
  } else {
    for (int64_t k = k_lo; k <= k_hi; ++k) general(k);
  }
#pragma omp simd
  for (int32_t j = first; j < last; ++j) row[j] += spread[j];
}

template <typename T>
void pressure_at_observers(int64_t n_obs, int64_t n_src, int64_t n_tau, int64_t n_t, const T* observers,
                           const T* reference, const T* params, const T* residual, const T* position,
                           const T* mach, const T* mach_rate, const T* force, const T* force_rate,
                           T sound_speed, T* out, T* min_doppler) {
  // Observer-independent per sample: 1 - M^2 and F . M.
  std::vector<T> one_minus_m2(n_src * n_tau), force_mach(n_src * n_tau);
  for (int64_t s = 0; s < n_src; ++s) {
    const T *mx = mach + 3 * s * n_tau, *my = mx + n_tau, *mz = my + n_tau;
    const T *fx = force + 3 * s * n_tau, *fy = fx + n_tau, *fz = fy + n_tau;
    for (int64_t k = 0; k < n_tau; ++k) {
      one_minus_m2[s * n_tau + k] = T(1) - (mx[k] * mx[k] + my[k] * my[k] + mz[k] * mz[k]);
      force_mach[s * n_tau + k] = fx[k] * mx[k] + fy[k] * my[k] + fz[k] * mz[k];
    }
  }
#ifdef _OPENMP
  const int64_t threads = omp_get_max_threads();
#else
  const int64_t threads = 1;
#endif
  // Smaller blocks where there are few observers, so that every thread gets some.
  const int64_t block_size = std::clamp<int64_t>(n_obs / threads, 1, kBlock);
#pragma omp parallel
  {
    Scratch<T> w(n_tau);
    Observer<T> block[kBlock];
#pragma omp for schedule(dynamic, 1)
    for (int64_t o0 = 0; o0 < n_obs; o0 += block_size) {
      const int64_t nb = std::min(block_size, n_obs - o0);
      for (int64_t b = 0; b < nb; ++b)
        block[b] = observer_setup<T>(o0 + b, n_tau, n_t, observers, reference, params, residual,
                                     w.fraction0.data() + b * n_tau, w.base.data() + b * n_tau,
                                     out + (o0 + b) * n_t, min_doppler + (o0 + b) * n_src);
      for (int64_t s = 0; s < n_src; ++s)
        for (int64_t b = 0; b < nb; ++b)
          observer_source<T>(block[b], s, n_tau, n_t, position, mach, mach_rate, force, force_rate,
                             one_minus_m2.data(), force_mach.data(), sound_speed, w);
    }
  }
}

template <ffi::DataType DT>
ffi::Error Impl(ffi::Buffer<DT> observers, ffi::Buffer<DT> reference, ffi::Buffer<DT> params,
                ffi::Buffer<DT> residual, ffi::Buffer<DT> position, ffi::Buffer<DT> mach,
                ffi::Buffer<DT> mach_rate, ffi::Buffer<DT> force, ffi::Buffer<DT> force_rate,
                ffi::Buffer<DT> sound_speed, ffi::ResultBuffer<DT> pressure,
                ffi::ResultBuffer<DT> min_doppler) {
  using T = ffi::NativeType<DT>;
  const auto source_dims = position.dimensions();
  const auto out_dims = pressure->dimensions();
  if (source_dims.size() != 3 || source_dims[1] != 3 || out_dims.size() != 2)
    return ffi::Error::InvalidArgument("qsam farassat kernel: sources must be (n_sources, 3, n_tau)");
  const int64_t n_src = source_dims[0], n_tau = source_dims[2];
  const int64_t n_obs = out_dims[0], n_t = out_dims[1];
  if (n_tau < 3 || residual.element_count() != static_cast<size_t>(n_tau) ||
      observers.element_count() != static_cast<size_t>(3 * n_obs) ||
      reference.element_count() != static_cast<size_t>(3 * n_obs) ||
      params.element_count() != static_cast<size_t>(kParams * n_obs) ||
      min_doppler->element_count() != static_cast<size_t>(n_obs * n_src))
    return ffi::Error::InvalidArgument("qsam farassat kernel: inconsistent shapes");
  pressure_at_observers<T>(n_obs, n_src, n_tau, n_t, observers.typed_data(), reference.typed_data(),
                           params.typed_data(), residual.typed_data(), position.typed_data(),
                           mach.typed_data(), mach_rate.typed_data(), force.typed_data(),
                           force_rate.typed_data(), sound_speed.typed_data()[0], pressure->typed_data(),
                           min_doppler->typed_data());
  return ffi::Error::Success();
}

}  // namespace

#define QSAM_BINDING(DT)                                                                          \
  ffi::Ffi::Bind()                                                                                \
      .Arg<ffi::Buffer<DT>>() /* observers (n_obs, 3) */                                          \
      .Arg<ffi::Buffer<DT>>() /* reference (n_obs, 3) */                                          \
      .Arg<ffi::Buffer<DT>>() /* observer parameters (n_obs, 6) */                                \
      .Arg<ffi::Buffer<DT>>() /* source time residual (n_tau) */                                  \
      .Arg<ffi::Buffer<DT>>() /* position (n_src, 3, n_tau) */                                    \
      .Arg<ffi::Buffer<DT>>() /* Mach number v / c */                                             \
      .Arg<ffi::Buffer<DT>>() /* its rate a / c */                                                \
      .Arg<ffi::Buffer<DT>>() /* force on the fluid */                                            \
      .Arg<ffi::Buffer<DT>>() /* its rate */                                                      \
      .Arg<ffi::Buffer<DT>>() /* sound speed () */                                                \
      .Ret<ffi::Buffer<DT>>() /* pressure, lb/ft^2 (n_obs, n_t) */                                \
      .Ret<ffi::Buffer<DT>>() /* least 1 - M_r (n_obs, n_src) */

XLA_FFI_DEFINE_HANDLER_SYMBOL(QsamFarassatF32, Impl<ffi::DataType::F32>, QSAM_BINDING(ffi::DataType::F32));
XLA_FFI_DEFINE_HANDLER_SYMBOL(QsamFarassatF64, Impl<ffi::DataType::F64>, QSAM_BINDING(ffi::DataType::F64));
