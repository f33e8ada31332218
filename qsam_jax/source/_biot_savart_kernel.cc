// The summed Biot-Savart velocity of straight vortex segments with a Scully core and its
// forward-mode derivative: a CPU kernel (XLA FFI) computing what jax.jvp of
// qsam_jax.source._biot_savart._summed_velocity computes (see _fast_biot_savart.py).
//
// Per batch element and point (threads: OpenMP over both), a loop over the segments (vectorised
// across segments) evaluates `_scully_segment` with the XLA path's operations in its order
// (r1 = P - A, r2 = P - B, r0 = B - A, n = r1 x r2, den = n.n + r_c^2 r0.r0, along =
// r0.r1 / |r1| - r0.r2 / |r2|, strength = Gamma along / (4 pi den), v = strength n) and its
// derivative by the chain rule. The order of the sum over segments differs, 1 / |r| is
// 1 / sqrt (XLA's rsqrt may differ by an ulp), and the derivative's operations are the chain
// rule's, not necessarily in the order of JAX's jvp rules.

#include <cmath>
#include <cstdint>
#include <vector>

#include "xla/ffi/api/ffi.h"

namespace ffi = xla::ffi;

namespace {

enum { kAx, kAy, kAz, kBx, kBy, kBz, kR0x, kR0y, kR0z, kCore, kGamma,
       kDAx, kDAy, kDAz, kDBx, kDBy, kDBz, kDR0x, kDR0y, kDR0z, kDCore, kDGamma, kFields };

// One batch element's segments as kFields arrays of m (structure of arrays, for the simd loop).
template <typename T>
void pack(int64_t m, const T* start, const T* end, const T* gamma, const T* core, const T* dstart,
          const T* dend, const T* dgamma, const T* dcore, T* s) {
  for (int64_t j = 0; j < m; ++j) {
    T* f[kFields];
    for (int i = 0; i < kFields; ++i) f[i] = s + i * m + j;
    const T ax = start[3 * j], ay = start[3 * j + 1], az = start[3 * j + 2];
    const T bx = end[3 * j], by = end[3 * j + 1], bz = end[3 * j + 2];
    const T dax = dstart[3 * j], day = dstart[3 * j + 1], daz = dstart[3 * j + 2];
    const T dbx = dend[3 * j], dby = dend[3 * j + 1], dbz = dend[3 * j + 2];
    const T r0x = bx - ax, r0y = by - ay, r0z = bz - az;
    const T dr0x = dbx - dax, dr0y = dby - day, dr0z = dbz - daz;
    const T rc = core[j], drc = dcore[j];
    const T r0r0 = r0x * r0x + r0y * r0y + r0z * r0z;
    const T dr0r0 = T(2) * (r0x * dr0x + r0y * dr0y + r0z * dr0z);
    *f[kAx] = ax; *f[kAy] = ay; *f[kAz] = az; *f[kBx] = bx; *f[kBy] = by; *f[kBz] = bz;
    *f[kR0x] = r0x; *f[kR0y] = r0y; *f[kR0z] = r0z;
    *f[kCore] = rc * rc * r0r0;  // core_radius**2 * dot(r0, r0)
    *f[kDCore] = T(2) * rc * drc * r0r0 + rc * rc * dr0r0;
    *f[kGamma] = gamma[j]; *f[kDGamma] = dgamma[j];
    *f[kDAx] = dax; *f[kDAy] = day; *f[kDAz] = daz; *f[kDBx] = dbx; *f[kDBy] = dby; *f[kDBz] = dbz;
    *f[kDR0x] = dr0x; *f[kDR0y] = dr0y; *f[kDR0z] = dr0z;
  }
}

template <typename T>
inline void inverse_norm(T squared, T& inv) {
  // 1 / |r|, 0 at r = 0 (`_inverse_norm`).
  inv = squared > T(0) ? T(1) / std::sqrt(squared > T(0) ? squared : T(1)) : T(0);
}

// 512-bit vectors where the CPU has them (GCC prefers 256 by default): ~12 % faster here on
// AVX-512; without AVX-512 (-march=native) the attribute changes nothing. GCC's spelling only.
#if defined(__GNUC__) && !defined(__clang__) && (defined(__x86_64__) || defined(__i386__))
#define QSAM_WIDE_VECTORS __attribute__((target("prefer-vector-width=512")))
#else
#define QSAM_WIDE_VECTORS
#endif
template <typename T>
QSAM_WIDE_VECTORS void point_velocity(int64_t m, const T* __restrict s, const T* p, const T* dp, T* v, T* dv) {
  const T four_pi = static_cast<T>(4.0 * M_PI);
  const T px = p[0], py = p[1], pz = p[2], dpx = dp[0], dpy = dp[1], dpz = dp[2];
  const T *__restrict ax = s + kAx * m, *__restrict ay = s + kAy * m, *__restrict az = s + kAz * m;
  const T *__restrict bx = s + kBx * m, *__restrict by = s + kBy * m, *__restrict bz = s + kBz * m;
  const T *__restrict r0x = s + kR0x * m, *__restrict r0y = s + kR0y * m, *__restrict r0z = s + kR0z * m;
  const T *__restrict core = s + kCore * m, *__restrict gamma = s + kGamma * m;
  const T *__restrict dax = s + kDAx * m, *__restrict day = s + kDAy * m, *__restrict daz = s + kDAz * m;
  const T *__restrict dbx = s + kDBx * m, *__restrict dby = s + kDBy * m, *__restrict dbz = s + kDBz * m;
  const T *__restrict dr0x = s + kDR0x * m, *__restrict dr0y = s + kDR0y * m, *__restrict dr0z = s + kDR0z * m;
  const T *__restrict dcore = s + kDCore * m, *__restrict dgamma = s + kDGamma * m;
  T vx = 0, vy = 0, vz = 0, dvx = 0, dvy = 0, dvz = 0;
#pragma omp simd reduction(+ : vx, vy, vz, dvx, dvy, dvz)
  for (int64_t j = 0; j < m; ++j) {
    const T r1x = px - ax[j], r1y = py - ay[j], r1z = pz - az[j];
    const T r2x = px - bx[j], r2y = py - by[j], r2z = pz - bz[j];
    const T d1x = dpx - dax[j], d1y = dpy - day[j], d1z = dpz - daz[j];
    const T d2x = dpx - dbx[j], d2y = dpy - dby[j], d2z = dpz - dbz[j];
    const T nx = r1y * r2z - r1z * r2y, ny = r1z * r2x - r1x * r2z, nz = r1x * r2y - r1y * r2x;
    const T dnx = (d1y * r2z + r1y * d2z) - (d1z * r2y + r1z * d2y);
    const T dny = (d1z * r2x + r1z * d2x) - (d1x * r2z + r1x * d2z);
    const T dnz = (d1x * r2y + r1x * d2y) - (d1y * r2x + r1y * d2x);
    const T denominator = (nx * nx + ny * ny + nz * nz) + core[j];
    const T ddenominator = T(2) * (nx * dnx + ny * dny + nz * dnz) + dcore[j];
    const T s1 = r1x * r1x + r1y * r1y + r1z * r1z, s2 = r2x * r2x + r2y * r2y + r2z * r2z;
    T i1, i2;
    inverse_norm(s1, i1);
    inverse_norm(s2, i2);
    // d(1/|r|) = -(r . dr) / |r|^3 (0 where r = 0, as the XLA path's where gives)
    const T di1 = -(r1x * d1x + r1y * d1y + r1z * d1z) * (i1 * i1 * i1);
    const T di2 = -(r2x * d2x + r2y * d2y + r2z * d2z) * (i2 * i2 * i2);
    const T e1 = r0x[j] * r1x + r0y[j] * r1y + r0z[j] * r1z;
    const T e2 = r0x[j] * r2x + r0y[j] * r2y + r0z[j] * r2z;
    const T de1 = (dr0x[j] * r1x + dr0y[j] * r1y + dr0z[j] * r1z) + (r0x[j] * d1x + r0y[j] * d1y + r0z[j] * d1z);
    const T de2 = (dr0x[j] * r2x + dr0y[j] * r2y + dr0z[j] * r2z) + (r0x[j] * d2x + r0y[j] * d2y + r0z[j] * d2z);
    const T along = e1 * i1 - e2 * i2;
    const T dalong = (de1 * i1 + e1 * di1) - (de2 * i2 + e2 * di2);
    const bool regular = denominator > T(0);
    const T safe = regular ? denominator : T(1);
    const T scale = four_pi * safe;
    const T strength = regular ? gamma[j] * along / scale : T(0);
    const T dstrength = regular ? (dgamma[j] * along + gamma[j] * dalong) / scale - strength * (ddenominator / safe)
                                : T(0);
    vx += strength * nx; vy += strength * ny; vz += strength * nz;
    dvx += dstrength * nx + strength * dnx;
    dvy += dstrength * ny + strength * dny;
    dvz += dstrength * nz + strength * dnz;
  }
  v[0] = vx; v[1] = vy; v[2] = vz; dv[0] = dvx; dv[1] = dvy; dv[2] = dvz;
}

template <ffi::DataType DT>
ffi::Error Impl(ffi::Buffer<DT> points, ffi::Buffer<DT> start, ffi::Buffer<DT> end, ffi::Buffer<DT> gamma,
                ffi::Buffer<DT> core, ffi::Buffer<DT> dpoints, ffi::Buffer<DT> dstart, ffi::Buffer<DT> dend,
                ffi::Buffer<DT> dgamma, ffi::Buffer<DT> dcore, ffi::ResultBuffer<DT> velocity,
                ffi::ResultBuffer<DT> dvelocity) {
  using T = ffi::NativeType<DT>;
  const auto pd = points.dimensions(), sd = start.dimensions();
  if (pd.size() < 2 || sd.size() != pd.size() || pd.back() != 3 || sd.back() != 3)
    return ffi::Error::InvalidArgument("qsam biot-savart kernel: points (..., n, 3), segments (..., m, 3)");
  const int64_t n = pd[pd.size() - 2], m = sd[sd.size() - 2];
  int64_t batch = 1;
  for (size_t i = 0; i + 2 < pd.size(); ++i) {
    if (pd[i] != sd[i]) return ffi::Error::InvalidArgument("qsam biot-savart kernel: batch shapes differ");
    batch *= pd[i];
  }
  const size_t np = batch * n * 3, ns = batch * m * 3, nm = batch * m;
  if (end.element_count() != ns || dstart.element_count() != ns || dend.element_count() != ns ||
      dpoints.element_count() != np || gamma.element_count() != nm || core.element_count() != nm ||
      dgamma.element_count() != nm || dcore.element_count() != nm || velocity->element_count() != np ||
      dvelocity->element_count() != np)
    return ffi::Error::InvalidArgument("qsam biot-savart kernel: inconsistent shapes");
  std::vector<T> packed(static_cast<size_t>(batch) * kFields * m);
  const T *P = points.typed_data(), *A = start.typed_data(), *B = end.typed_data(), *G = gamma.typed_data(),
          *C = core.typed_data(), *dP = dpoints.typed_data(), *dA = dstart.typed_data(), *dB = dend.typed_data(),
          *dG = dgamma.typed_data(), *dC = dcore.typed_data();
  T *V = velocity->typed_data(), *dV = dvelocity->typed_data();
#pragma omp parallel
  {
#pragma omp for schedule(static)
    for (int64_t b = 0; b < batch; ++b)
      pack<T>(m, A + b * m * 3, B + b * m * 3, G + b * m, C + b * m, dA + b * m * 3, dB + b * m * 3, dG + b * m,
              dC + b * m, packed.data() + b * kFields * m);
#pragma omp for schedule(static)
    for (int64_t i = 0; i < batch * n; ++i) {
      const int64_t b = i / n;
      point_velocity<T>(m, packed.data() + b * kFields * m, P + 3 * i, dP + 3 * i, V + 3 * i, dV + 3 * i);
    }
  }
  return ffi::Error::Success();
}

}  // namespace

#define QSAM_BINDING(DT)                                                             \
  ffi::Ffi::Bind()                                                                   \
      .Arg<ffi::Buffer<DT>>() /* points (..., n, 3) */                               \
      .Arg<ffi::Buffer<DT>>() /* segment starts (..., m, 3) */                       \
      .Arg<ffi::Buffer<DT>>() /* segment ends (..., m, 3) */                         \
      .Arg<ffi::Buffer<DT>>() /* circulation (..., m) */                             \
      .Arg<ffi::Buffer<DT>>() /* core radius (..., m) */                             \
      .Arg<ffi::Buffer<DT>>() /* their tangents, in the same order and shapes */     \
      .Arg<ffi::Buffer<DT>>()                                                        \
      .Arg<ffi::Buffer<DT>>()                                                        \
      .Arg<ffi::Buffer<DT>>()                                                        \
      .Arg<ffi::Buffer<DT>>()                                                        \
      .Ret<ffi::Buffer<DT>>() /* velocity (..., n, 3) */                             \
      .Ret<ffi::Buffer<DT>>() /* its tangent */

XLA_FFI_DEFINE_HANDLER_SYMBOL(QsamBiotSavartF32, Impl<ffi::DataType::F32>, QSAM_BINDING(ffi::DataType::F32));
XLA_FFI_DEFINE_HANDLER_SYMBOL(QsamBiotSavartF64, Impl<ffi::DataType::F64>, QSAM_BINDING(ffi::DataType::F64));
