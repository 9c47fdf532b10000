// This machine's floating-point throughput for the roofline of one control
// step (docs/perf/roofline.md): double-precision add/mul, divisions and exp,
// scalar and SIMD, with enough independent chains to hide latencies.
//
//   g++ -std=c++17 -O2 -march=native -I/usr/include/eigen3 throughput.cpp -o throughput && ./throughput
//
// (or `ROOFLINE=1 bash crates/bench/peer-cpp/run.sh`). Each kernel runs
// for at least 0.05 s, 5 times; the best run is reported (the least disturbed on a
// shared machine). No FMA is used by the add/mul kernels (explicit
// intrinsics), as in dualctl's Rust code; the "fma" line is the hardware's
// peak for reference.

#include <Eigen/Dense>
#include <immintrin.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

namespace {

using clock_type = std::chrono::steady_clock;

// Best of 5 runs of `ops_per_call / time` (G per second).
double rate(const std::function<double(long)>& kernel, double ops_per_iter) {
  long iters = 1 << 16;
  for (;;) {
    const auto t0 = clock_type::now();
    volatile double s = kernel(iters);
    (void)s;
    const double dt = std::chrono::duration<double>(clock_type::now() - t0).count();
    if (dt > 0.05) break;
    iters *= 2;
  }
  double best = 0;
  for (int r = 0; r < 5; ++r) {
    const auto t0 = clock_type::now();
    volatile double s = kernel(iters);
    (void)s;
    const double dt = std::chrono::duration<double>(clock_type::now() - t0).count();
    best = std::max(best, ops_per_iter * double(iters) / dt / 1e9);
  }
  return best;
}

// The first lane of a vector.
double first_lane(__m128d x) { return _mm_cvtsd_f64(x); }
#ifdef __AVX2__
double first_lane(__m256d x) { return _mm256_cvtsd_f64(x); }
#endif
#ifdef __AVX512F__
double first_lane(__m512d x) { return _mm512_cvtsd_f64(x); }
#endif

// 16 independent chains of `x = step(x)` in the vector type V, from
// `set(1 + k)`; the sum of their first lanes (so nothing is optimised out).
template <class V, class Set, class Step>
double chains(long n, Set set, Step step) {
  V x[16];
  for (int k = 0; k < 16; ++k) x[k] = set(1.0 + k);
  for (long i = 0; i < n; ++i)
    for (int k = 0; k < 16; ++k) x[k] = step(x[k]);
  double s = 0;
  for (int k = 0; k < 16; ++k) s += first_lane(x[k]);
  return s;
}

// add + mul, no FMA: x = x * m + c on K independent chains, as separate ops
// (`set` makes a vector, `add` and `mul` the intrinsics of its width).
#define ADDMUL(name, V, set, add, mul)                                      \
  double name(long n) {                                                    \
    const V m = set(0.999999), c = set(1e-7);                              \
    return chains<V>(n, [](double v) { return set(v); },                   \
                     [=](V x) { return add(mul(x, m), c); });              \
  }

// Division: x = x / d on K independent chains.
#define DIV(name, V, set, div)                                              \
  double name(long n) {                                                    \
    const V d = set(1.0000001);                                            \
    return chains<V>(n, [](double v) { return set(v); },                   \
                     [=](V x) { return div(x, d); });                      \
  }

ADDMUL(scalar_addmul, __m128d, _mm_set_sd, _mm_add_sd, _mm_mul_sd)
ADDMUL(sse2_addmul, __m128d, _mm_set1_pd, _mm_add_pd, _mm_mul_pd)
#ifdef __AVX2__
ADDMUL(avx2_addmul, __m256d, _mm256_set1_pd, _mm256_add_pd, _mm256_mul_pd)
#endif
#ifdef __AVX512F__
ADDMUL(avx512_addmul, __m512d, _mm512_set1_pd, _mm512_add_pd, _mm512_mul_pd)
// The hardware's peak, for reference: one fused multiply-add.
double avx512_fma(long n) {
  const __m512d m = _mm512_set1_pd(0.999999), c = _mm512_set1_pd(1e-7);
  return chains<__m512d>(n, [](double v) { return _mm512_set1_pd(v); },
                         [=](__m512d x) { return _mm512_fmadd_pd(x, m, c); });
}
#endif
DIV(scalar_div, __m128d, _mm_set_sd, _mm_div_sd)
DIV(sse2_div, __m128d, _mm_set1_pd, _mm_div_pd)

// exp on independent arguments in [-2, 2] (the range of the sigma-point
// exponentials, see the roofline note): libm's scalar exp, and Eigen's SIMD
// exp on a 32-vector.
double libm_exp(long n) {
  double acc = 0, x = -2.0;
  for (long i = 0; i < n; ++i) {
    for (int k = 0; k < 8; ++k) acc += std::exp(x + 0.5 * k);
    x = x < 2.0 ? x + 1e-6 : -2.0;
  }
  return acc;
}

double eigen_exp(long n) {
  Eigen::Array<double, 32, 1> v = Eigen::Array<double, 32, 1>::LinSpaced(-2.0, 2.0), acc;
  acc.setZero();
  for (long i = 0; i < n; ++i) {
    acc += (v + 1e-9 * double(i & 7)).exp();
  }
  return acc.sum();
}

}  // namespace

int main() {
  std::printf("throughput (best of 5 runs, G per second; add+mul counts 2 flops):\n");
  std::printf("  scalar add+mul (no FMA): %6.2f GFlop/s\n", rate(scalar_addmul, 32));
  std::printf("  SSE2   add+mul (no FMA): %6.2f GFlop/s\n", rate(sse2_addmul, 64));
#ifdef __AVX2__
  std::printf("  AVX2   add+mul (no FMA): %6.2f GFlop/s\n", rate(avx2_addmul, 128));
#endif
#ifdef __AVX512F__
  std::printf("  AVX512 add+mul (no FMA): %6.2f GFlop/s\n", rate(avx512_addmul, 256));
  std::printf("  AVX512 FMA (peak)      : %6.2f GFlop/s\n", rate(avx512_fma, 256));
#endif
  std::printf("  scalar division        : %6.3f G/s\n", rate(scalar_div, 16));
  std::printf("  SSE2 division (2 lanes): %6.3f G/s\n", rate(sse2_div, 32));
  std::printf("  libm exp (scalar)      : %6.3f G/s\n", rate(libm_exp, 8));
  std::printf("  Eigen SIMD exp         : %6.3f G/s\n", rate(eigen_exp, 32));
  return 0;
}
