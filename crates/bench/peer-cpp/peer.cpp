// A C++17/Eigen peer of dualctl's UT-DUA and EKF-DUA estimator + law step.
//
// The computation of one control step in the scope of the filterpy peer
// (crates/bench/peer): the measurement update with y_k at (z_k, P_k), the time update
// (identity dynamics, Q_rho), the predictive moments at x_k and the dual law
// (25) (UT) or (18) (EKF), on Eigen fixed-size matrices, written the way a
// ros2_control controller would be and as fast as we could make it:
//
// UT-DUA (Algorithm III.2, prediction mode):
//   * sigma points Z = [z, z + gamma sqrt(P)_j, z - gamma sqrt(P)_j] with
//     sqrt(P) the Cholesky factor (Eigen::LLT, fixed 27 x 27, upper storage
//     U = L^T so that row s of L, i.e. the s-th parameter over all sigma
//     directions, is a contiguous column of U);
//   * the network evaluated at all 2N + 1 points in one vectorised pass over
//     the sigma directions: with u_i = s_i . x and E_i = exp(-u_i) at the
//     centre, direction j moves neuron i's pre-activation by
//     +-du_ij = +-gamma (sqrt(P)_j)[s_i] . x, so both points need the one
//     exponential exp(du_ij) (Eigen's SIMD exp over a 27-vector per neuron);
//   * the same sharing as dualctl: the law at k evaluates the network at the
//     sigma points of (z_{k+1}, P_{k+1}) at x_k, which is exactly what the
//     update at k + 1 needs (its input is x_k), so the update reuses them;
//   * centred-difference sums (d_j = Y_j - Y_0), P_zy = W gamma L (d+ - d-),
//     K = P_zy P_yy^-1, P <- P - K P_zy^T + Q_rho;
//   * the law (25)-(26): N_GG = sum W D_G^T Q4 D_G, n_Gf = sum W D_G^T Q4 D_f.
// EKF-DUA (Algorithm III.1 and Definition III.9): f and its Jacobian (cached
// between the law at k and the update at k + 1 in the same way), P h^T,
// S, K, P <- P - K (P h^T)^T + Q_rho, kappa and N of (18).
//
// Usage:
//   peer --ut TRACE_UT.json --ut-timing OURS_UT.json
//        --ekf TRACE_EKF.json --ekf-timing OURS_EKF.json
//        [--seconds S] [--tol 1e-9] [--free-steps 150]
// Checks, as crates/bench/peer/peer.py: every step from dualctl's own (z_k, P_k)
// (z_{k+1}, P_{k+1}, tau_k within --tol, relative max-norm), and the free run
// from dualctl's (z_0, P_0) within --tol over its first --free-steps steps,
// or fewer: only before the peer against itself, started from z_0 (1 + delta)
// with delta 10x the largest one-step difference of the forced check, differs
// by more than tol, since the closed-loop filter amplifies rounding (a
// perturbation of 1e-13 exceeds 1e-9 from step ~170 for UT-DUA and ~55 for
// EKF-DUA on the default trace; the FMA contractions of -march=native alone
// move the peer's EKF free run off ours from step 57, without them from 177).
// The traces and timing lines are written by
// crates/bench/benches/export_trace.rs (see run.sh). Prints the checks
// (PASS/FAIL), the timings, and last one line
//   RESULT {"ut_dua": {"peer_us": ..., "ours_us": ..., "speedup": ...}, "ekf_dua": {...}}
// with speedup = peer time / our time. Exit code 1 if a check fails, 2 on bad
// arguments or an unreadable trace.

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

constexpr int L = 5;
constexpr int N = 5 * L + 2;
constexpr int G1 = 5 * L;
constexpr int G2 = 5 * L + 1;
constexpr int NF = 5 * L;

inline constexpr int w_index(int out, int i) { return out * L + i; }
inline constexpr int s_index(int i) { return 2 * L + 3 * i; }

using Vec = Eigen::Matrix<double, N, 1>;
using Mat = Eigen::Matrix<double, N, N>;
using Arr = Eigen::Array<double, N, 1>;
using Jac = Eigen::Matrix<double, 2, N>;
using NxN2 = Eigen::Matrix<double, N, 2>;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;
using M2 = Eigen::Matrix2d;

// ---------------------------------------------------------------- the trace

struct Step {
  bool update = false;
  V3 x_prev, x;
  V2 tau_prev, y, y_d, q4, tau;
  Vec z_next;
  Mat p_next;
};

struct Trace {
  std::string controller;
  double alpha = 0, beta = 0, kappa = 0, q_rho = 0, r_eps = 0;
  V2 q1, q2;
  Vec z0;
  Mat p0;
  std::vector<Step> steps;
};

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error(path + ": cannot be read");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// The position just after `"key":` in s[from, to), or npos.
size_t find_key(const std::string& s, const std::string& key, size_t from, size_t to) {
  const std::string pat = "\"" + key + "\":";
  size_t p = s.find(pat, from);
  if (p == std::string::npos || p >= to) return std::string::npos;
  return p + pat.size();
}

// A JSON number or array of numbers after `"key":` (the trace writes floats
// as Rust's shortest round-trip representation; strtod reads them back
// exactly).
std::vector<double> numbers(const std::string& s, const std::string& key, size_t from, size_t to) {
  size_t p = find_key(s, key, from, to);
  if (p == std::string::npos) throw std::runtime_error("trace: no key \"" + key + "\"");
  std::vector<double> out;
  const char* c = s.c_str() + p;
  bool array = *c == '[';
  if (array) ++c;
  for (;;) {
    while (*c == ' ' || *c == '\n') ++c;
    if (array && *c == ']') break;
    char* end = nullptr;
    double v = std::strtod(c, &end);
    if (end == c) throw std::runtime_error("trace: bad number at \"" + key + "\"");
    out.push_back(v);
    c = end;
    if (!array) break;
    while (*c == ' ' || *c == '\n') ++c;
    if (*c == ',') ++c;
  }
  return out;
}

template <int R, int C>
Eigen::Matrix<double, R, C> fixed(const std::vector<double>& v, const std::string& key, bool row_major = false) {
  if (v.size() != size_t(R) * C) throw std::runtime_error("trace: \"" + key + "\" has the wrong length");
  Eigen::Matrix<double, R, C> m;
  for (int r = 0; r < R; ++r)
    for (int c = 0; c < C; ++c) m(r, c) = row_major ? v[r * C + c] : v[c * R + r];
  return m;
}

Trace read_trace(const std::string& path) {
  const std::string s = slurp(path);
  Trace t;
  size_t head_end = s.find("\"steps\":[");
  if (head_end == std::string::npos) throw std::runtime_error(path + ": no steps");
  size_t c = find_key(s, "controller", 0, head_end);
  if (c == std::string::npos) throw std::runtime_error(path + ": no controller");
  t.controller = s.substr(c + 1, s.find('"', c + 1) - c - 1);
  if (numbers(s, "L", 0, head_end)[0] != L || numbers(s, "N", 0, head_end)[0] != N)
    throw std::runtime_error(path + ": the peer is built for L = 5, N = 27");
  t.alpha = numbers(s, "alpha", 0, head_end)[0];
  t.beta = numbers(s, "beta", 0, head_end)[0];
  t.kappa = numbers(s, "kappa", 0, head_end)[0];
  t.q_rho = numbers(s, "q_rho", 0, head_end)[0];
  t.r_eps = numbers(s, "r_eps", 0, head_end)[0];
  t.q1 = fixed<2, 1>(numbers(s, "q1", 0, head_end), "q1");
  t.q2 = fixed<2, 1>(numbers(s, "q2", 0, head_end), "q2");
  t.z0 = fixed<N, 1>(numbers(s, "z0", 0, head_end), "z0");
  t.p0 = fixed<N, N>(numbers(s, "p0_matrix", 0, head_end), "p0_matrix", true);
  size_t p = s.find("{\"k\":", head_end);
  while (p != std::string::npos) {
    size_t next = s.find("{\"k\":", p + 1);
    size_t end = next == std::string::npos ? s.size() : next;
    Step st;
    size_t u = find_key(s, "update", p, end);
    if (u == std::string::npos) throw std::runtime_error(path + ": a step without \"update\"");
    st.update = s.compare(u, 4, "true") == 0;
    if (st.update) {
      st.x_prev = fixed<3, 1>(numbers(s, "x_prev", p, end), "x_prev");
      st.tau_prev = fixed<2, 1>(numbers(s, "tau_prev", p, end), "tau_prev");
      st.y = fixed<2, 1>(numbers(s, "y", p, end), "y");
    }
    st.x = fixed<3, 1>(numbers(s, "x", p, end), "x");
    st.y_d = fixed<2, 1>(numbers(s, "y_d", p, end), "y_d");
    st.q4 = fixed<2, 1>(numbers(s, "q4", p, end), "q4");
    st.z_next = fixed<N, 1>(numbers(s, "z_next", p, end), "z_next");
    st.p_next = fixed<N, N>(numbers(s, "p_next", p, end), "p_next", true);
    st.tau = fixed<2, 1>(numbers(s, "tau", p, end), "tau");
    t.steps.push_back(st);
    p = next;
  }
  if (t.steps.size() < 2) throw std::runtime_error(path + ": fewer than 2 steps");
  return t;
}

// One number after `"key":` in a timing line of export_trace.
double timing_value(const std::string& path, const std::string& key) {
  std::string s = slurp(path);
  size_t last = s.rfind('{');
  if (last == std::string::npos) throw std::runtime_error(path + ": no timing line");
  return numbers(s, key, last, s.size())[0];
}

// ------------------------------------------------------------------ the law

// tau = (G^T Q1 G + Q2 + N)^-1 (G^T Q1 (y_d - f) - n), G = [g1 g2; g2 g1].
inline V2 dual_law(const V2& q1, const V2& q2, const V2& f_hat, double g1, double g2, const M2& n_gg,
                   const V2& n_gf, const V2& y_d) {
  M2 g;
  g << g1, g2, g2, g1;
  const M2 gt_q1 = g.transpose() * q1.asDiagonal();
  M2 h = gt_q1 * g + n_gg;
  h.diagonal() += q2;
  const V2 b = gt_q1 * (y_d - f_hat) - n_gf;
  const double a = h(0, 0), d = h(1, 1), c = 0.5 * (h(0, 1) + h(1, 0));
  const double det = a * d - c * c;
  return V2((d * b(0) - c * b(1)) / det, (a * b(1) - c * b(0)) / det);
}

inline M2 inverse2(const M2& s) {
  const double a = s(0, 0), d = s(1, 1), c = 0.5 * (s(0, 1) + s(1, 0));
  const double det = a * d - c * c;
  M2 r;
  r << d / det, -c / det, -c / det, a / det;
  return r;
}

// ---------------------------------------------------------------- the UKF

struct UtPeer {
  // settings
  double gamma, wi, ab, q_rho, r_eps;
  V2 q1, q2;
  // state
  Vec z;
  Mat p;
  // sigma cache: the factor L (row-major), f at the centre and at
  // z +- gamma L_j, valid for input cx.
  bool valid = false;
  V3 cx;
  Eigen::LLT<Mat> llt;
  Eigen::Matrix<double, N, N, Eigen::RowMajor> u;
  V2 f0;
  Arr fp[2], fm[2];

  explicit UtPeer(const Trace& t) : z(t.z0), p(t.p0) {
    const double n = N;
    const double lambda = t.alpha * t.alpha * (n + t.kappa) - n;
    gamma = std::sqrt(n + lambda);
    wi = 1.0 / (2.0 * (n + lambda));
    ab = t.beta - t.alpha * t.alpha;
    q_rho = t.q_rho;
    r_eps = t.r_eps;
    q1 = t.q1;
    q2 = t.q2;
  }

  void set_state(const Vec& z_, const Mat& p_) {
    z = z_;
    p = p_;
    valid = false;
  }

  // The sigma points of (z, P) through the network at input x.
  bool prepare(const V3& x) {
    if (valid && cx == x) return true;
    if (!factor()) return false;
    sigma(x);
    cx = x;
    valid = true;
    return true;
  }

  // u = L^T with P = L L^T: Eigen's LLT (lower; measured faster than
  // LLT<Upper> and than a hand-written right-looking factorisation here),
  // copied into a row-major factor so that row r of L is contiguous.
  bool factor() {
    llt.compute(p);
    if (llt.info() != Eigen::Success) return false;
    u = llt.matrixL();
    return true;
  }

  // Row r of L (parameter r over the N sigma directions) as an array.
  Eigen::Map<const Arr> row(int r) const { return Eigen::Map<const Arr>(u.data() + r * N); }

  void sigma(const V3& x) {
    f0.setZero();
    for (int o = 0; o < 2; ++o) {
      fp[o].setZero();
      fm[o].setZero();
    }
    for (int i = 0; i < L; ++i) {
      const int s = s_index(i);
      const double ui = z(s) * x(0) + z(s + 1) * x(1) + z(s + 2) * x(2);
      const double e = std::exp(-ui);
      const double phi = 1.0 / (1.0 + e);
      const Arr du = gamma * (x(0) * row(s) + x(1) * row(s + 1) + x(2) * row(s + 2));
      const Arr ed = du.exp();
      const Arr pp = (1.0 + e / ed).inverse();
      const Arr pm = (1.0 + e * ed).inverse();
      for (int o = 0; o < 2; ++o) {
        const int w = w_index(o, i);
        f0(o) += phi * z(w);
        const Arr dw = gamma * row(w);
        fp[o] += pp * (z(w) + dw);
        fm[o] += pm * (z(w) - dw);
      }
    }
  }

  void update(const V3& x_prev, const V2& tau, const V2& y) {
    if (!prepare(x_prev)) {
      p.diagonal().array() += q_rho;
      return;
    }
    valid = false;
    const double g1 = z(G1), g2 = z(G2);
    const V2 y0(f0(0) + g1 * tau(0) + g2 * tau(1), f0(1) + g2 * tau(0) + g1 * tau(1));
    const Arr dg1 = gamma * row(G1);
    const Arr dg2 = gamma * row(G2);
    const Arr t0 = dg1 * tau(0) + dg2 * tau(1);
    const Arr t1 = dg2 * tau(0) + dg1 * tau(1);
    const Arr dp0 = fp[0] - f0(0) + t0, dm0 = fm[0] - f0(0) - t0;
    const Arr dp1 = fp[1] - f0(1) + t1, dm1 = fm[1] - f0(1) - t1;
    const V2 delta(wi * (dp0 + dm0).sum(), wi * (dp1 + dm1).sum());
    M2 pyy;
    pyy(0, 0) = wi * (dp0 * dp0 + dm0 * dm0).sum() + ab * delta(0) * delta(0) + r_eps;
    pyy(1, 1) = wi * (dp1 * dp1 + dm1 * dm1).sum() + ab * delta(1) * delta(1) + r_eps;
    pyy(0, 1) = pyy(1, 0) = wi * (dp0 * dp1 + dm0 * dm1).sum() + ab * delta(0) * delta(1);
    NxN2 diff;
    diff.col(0) = ((dp0 - dm0) * (wi * gamma)).matrix();
    diff.col(1) = ((dp1 - dm1) * (wi * gamma)).matrix();
    NxN2 pzy;
    pzy.noalias() = u * diff;  // L D
    const NxN2 k = pzy * inverse2(pyy);
    z.noalias() += k * (y - (y0 + delta));
    p.noalias() -= k * pzy.transpose();
    p.diagonal().array() += q_rho;
  }

  V2 law(const V3& x, const V2& q4, const V2& y_d) {
    const double g1 = z(G1), g2 = z(G2);
    if (!prepare(x)) return V2::Zero();
    const Arr a = gamma * row(G1);
    const Arr b = gamma * row(G2);
    const Arr df0 = fp[0] - fm[0], df1 = fp[1] - fm[1];
    const V2 f_hat(f0(0) + wi * (fp[0] + fm[0] - 2.0 * f0(0)).sum(), f0(1) + wi * (fp[1] + fm[1] - 2.0 * f0(1)).sum());
    const double saa = (a * a).sum(), sbb = (b * b).sum(), sab = (a * b).sum();
    M2 n_gg;
    n_gg(0, 0) = 2.0 * wi * (q4(0) * saa + q4(1) * sbb);
    n_gg(1, 1) = 2.0 * wi * (q4(0) * sbb + q4(1) * saa);
    n_gg(0, 1) = n_gg(1, 0) = 2.0 * wi * (q4(0) + q4(1)) * sab;
    const V2 n_gf(wi * (q4(0) * (a * df0).sum() + q4(1) * (b * df1).sum()),
                  wi * (q4(0) * (b * df0).sum() + q4(1) * (a * df1).sum()));
    return dual_law(q1, q2, f_hat, g1, g2, n_gg, n_gf, y_d);
  }
};

// ---------------------------------------------------------------- the EKF

struct EkfPeer {
  double q_rho, r_eps;
  V2 q1, q2;
  Vec z;
  Mat p;
  bool valid = false;
  V3 cx;
  V2 f;
  Jac jac;

  explicit EkfPeer(const Trace& t) : q_rho(t.q_rho), r_eps(t.r_eps), q1(t.q1), q2(t.q2), z(t.z0), p(t.p0) {}

  void set_state(const Vec& z_, const Mat& p_) {
    z = z_;
    p = p_;
    valid = false;
  }

  // f(x, z) and its Jacobian in r (g columns zero), cached for input x.
  void prepare(const V3& x) {
    if (valid && cx == x) return;
    jac.setZero();
    f.setZero();
    for (int i = 0; i < L; ++i) {
      const int s = s_index(i);
      const double phi = 1.0 / (1.0 + std::exp(-(z(s) * x(0) + z(s + 1) * x(1) + z(s + 2) * x(2))));
      const double w1 = z(w_index(0, i)), w2 = z(w_index(1, i));
      f(0) += phi * w1;
      f(1) += phi * w2;
      jac(0, w_index(0, i)) = phi;
      jac(1, w_index(1, i)) = phi;
      const double dphi = phi - phi * phi;
      for (int c = 0; c < 3; ++c) {
        jac(0, s + c) = w1 * dphi * x(c);
        jac(1, s + c) = w2 * dphi * x(c);
      }
    }
    cx = x;
    valid = true;
  }

  void update(const V3& x_prev, const V2& tau, const V2& y) {
    prepare(x_prev);
    valid = false;
    Jac h = jac;
    h(0, G1) = tau(0);
    h(0, G2) = tau(1);
    h(1, G1) = tau(1);
    h(1, G2) = tau(0);
    const double g1 = z(G1), g2 = z(G2);
    const V2 innov = y - V2(f(0) + g1 * tau(0) + g2 * tau(1), f(1) + g2 * tau(0) + g1 * tau(1));
    NxN2 pht;
    pht.noalias() = p * h.transpose();
    M2 s = h * pht;
    s.diagonal().array() += r_eps;
    const NxN2 k = pht * inverse2(s);
    z.noalias() += k * innov;
    // P <- P - K (P h^T)^T + Q_rho, dense, as the UKF peer's update: the
    // fastest of the variants tried (issue 19, median per step at load 4.5:
    // this 0.66 us; the lower triangle mirrored, as dualctl, 0.73 (dense
    // product) or 0.93 (Eigen's triangularView); the two triangles averaged,
    // this peer until issue 19, 0.85). P then stays symmetric only up to
    // rounding; the step-by-step check passes with every variant.
    p.noalias() -= k * pht.transpose();
    p.diagonal().array() += q_rho;
  }

  V2 law(const V3& x, const V2& q4, const V2& y_d) {
    prepare(x);
    // M = P_Gf grad_f^T (2 x 2), B = M Q4
    const M2 m = p.block<2, NF>(G1, 0) * jac.leftCols<NF>().transpose();
    const V2 kappa(m(0, 0) * q4(0) + m(1, 1) * q4(1), m(0, 1) * q4(1) + m(1, 0) * q4(0));
    const double p11 = p(G1, G1), p22 = p(G2, G2), p12 = p(G1, G2) + p(G2, G1);
    M2 n;
    n(0, 0) = q4(0) * p11 + q4(1) * p22;
    n(1, 1) = q4(0) * p22 + q4(1) * p11;
    n(0, 1) = n(1, 0) = 0.5 * (q4(0) + q4(1)) * p12;
    return dual_law(q1, q2, f, z(G1), z(G2), n, kappa, y_d);
  }
};

// --------------------------------------------------------- check and timing

template <class Peer>
V2 one_step(Peer& peer, const Step& st) {
  if (st.update) peer.update(st.x_prev, st.tau_prev, st.y);
  return peer.law(st.x, st.q4, st.y_d);
}

template <class A, class B>
double rel(const A& a, const B& b) {
  const double scale = std::max(b.cwiseAbs().maxCoeff(), 1e-300);
  return (a - b).cwiseAbs().maxCoeff() / scale;
}

struct Worst {
  double z = 0, p = 0, tau = 0;
  double max() const { return std::max({z, p, tau}); }
};

template <class Peer>
Worst check_forced(const Trace& t) {
  Peer peer(t);
  Worst w;
  for (size_t k = 0; k < t.steps.size(); ++k) {
    if (k > 0) peer.set_state(t.steps[k - 1].z_next, t.steps[k - 1].p_next);
    const V2 tau = one_step(peer, t.steps[k]);
    w.z = std::max(w.z, rel(peer.z, t.steps[k].z_next));
    w.p = std::max(w.p, rel(peer.p, t.steps[k].p_next));
    w.tau = std::max(w.tau, rel(tau, t.steps[k].tau));
  }
  return w;
}

template <class Peer>
std::vector<double> free_run(const Trace& t) {
  Peer peer(t);
  std::vector<double> out;
  for (const Step& st : t.steps) {
    const V2 tau = one_step(peer, st);
    Worst w{rel(peer.z, st.z_next), rel(peer.p, st.p_next), rel(tau, st.tau)};
    out.push_back(w.max());
  }
  return out;
}

// Median and minimum of the per-step time (µs) over passes through the whole
// trace from its start, for about `seconds` (at least 5 passes).
template <class Peer>
std::pair<double, double> timing(const Trace& t, double seconds, size_t* passes) {
  using clock = std::chrono::steady_clock;
  std::vector<double> per_step;
  const Peer fresh(t);
  volatile double sink = 0;
  const auto started = clock::now();
  while (std::chrono::duration<double>(clock::now() - started).count() < seconds || per_step.size() < 5) {
    Peer peer = fresh;
    const auto t0 = clock::now();
    for (const Step& st : t.steps) {
      const V2 tau = one_step(peer, st);
      sink = sink + tau(0);
    }
    const double us = std::chrono::duration<double, std::micro>(clock::now() - t0).count();
    per_step.push_back(us / double(t.steps.size()));
  }
  std::sort(per_step.begin(), per_step.end());
  *passes = per_step.size();
  return {per_step[per_step.size() / 2], per_step[0]};
}

struct Scheme {
  double peer_us = 0, ours_us = 0, ours_full_us = 0;
  bool ok = true;
};

template <class Peer>
Scheme run_scheme(const char* name, const std::string& trace_path, const std::string& timing_path,
                  double seconds, double tol, size_t free_steps) {
  const Trace t = read_trace(trace_path);
  std::printf("%s: trace %s, %zu steps (%s)\n", name, t.controller.c_str(), t.steps.size(), trace_path.c_str());
  Scheme r;
  const Worst w = check_forced<Peer>(t);
  bool ok = w.max() <= tol;
  r.ok &= ok;
  std::printf(
      "check %s step by step from dualctl's (z_k, P_k), all %zu steps: max relative difference z %.1e, "
      "P %.1e, tau %.1e -> %s (tol %g)\n",
      name, t.steps.size(), w.z, w.p, w.tau, ok ? "PASS" : "FAIL", tol);
  const std::vector<double> errs = free_run<Peer>(t);
  // The closed-loop filter amplifies rounding (a 1e-14 difference grows
  // past 1e-9 within 60 to 180 steps), so the free run is compared only over
  // the steps before the peer against itself, started from z_0 (1 + delta),
  // differs by more than tol, delta = 10x the largest one-step difference of
  // the forced check (a rounding-level perturbation); at most --free-steps.
  const double delta = 10.0 * std::max(w.max(), 1e-16);
  size_t horizon = t.steps.size();
  double self_max = 0;
  {
    Peer a(t), b(t);
    b.z = b.z * (1.0 + delta);
    for (size_t k = 0; k < t.steps.size(); ++k) {
      const V2 ta = one_step(a, t.steps[k]), tb = one_step(b, t.steps[k]);
      const double d = std::max(rel(a.z, b.z), rel(ta, tb));
      self_max = std::max(self_max, d);
      if (d > tol && horizon == t.steps.size()) horizon = k;
    }
  }
  const size_t head = std::min({free_steps, horizon, errs.size()});
  const double head_max = head ? *std::max_element(errs.begin(), errs.begin() + head) : 0.0;
  ok = head_max <= tol && head > 0;
  r.ok &= ok;
  size_t above = errs.size();
  for (size_t k = 0; k < errs.size(); ++k)
    if (errs[k] > tol) {
      above = k;
      break;
    }
  std::printf("check %s free run from dualctl's (z_0, P_0), first %zu steps: max relative difference %.1e -> %s; ",
              name, head, head_max, ok ? "PASS" : "FAIL");
  if (above < errs.size())
    std::printf("it exceeds %g from step %zu on (max %.1e)\n", tol, above,
                *std::max_element(errs.begin(), errs.end()));
  else
    std::printf("within %g over all %zu steps\n", tol, errs.size());
  std::printf(
      "sensitivity %s: the peer against itself with z_0 * (1 + %.1e) differs by more than %g from step %zu "
      "on (max %.1e); the free run against dualctl from step %zu on\n",
      name, delta, tol, horizon, self_max, above);
  size_t passes = 0;
  const auto [med, best] = timing<Peer>(t, seconds, &passes);
  r.peer_us = med;
  r.ours_us = timing_value(timing_path, "estimator_law_us_per_step");
  r.ours_full_us = timing_value(timing_path, "full_step_us_per_step");
  std::printf(
      "peer %s: %.3f us/step (median of %zu passes, best %.3f); dualctl %.3f us/step (estimator + law), "
      "%.3f us/step (full step) -> speedup (peer / dualctl) %.2f\n",
      name, med, passes, best, r.ours_us, r.ours_full_us, med / r.ours_us);
  return r;
}

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr, "peer: %s\n", why.c_str());
  std::fprintf(stderr,
               "usage: peer --ut TRACE --ut-timing JSON --ekf TRACE --ekf-timing JSON [--seconds S > 0] "
               "[--tol T > 0] [--free-steps N >= 1]\n");
  std::exit(2);
}

double positive(const char* flag, const char* v) {
  char* end = nullptr;
  const double d = std::strtod(v, &end);
  if (end == v || *end != '\0' || !(d > 0) || !std::isfinite(d))
    usage(std::string(flag) + " " + v + ": a finite number > 0");
  return d;
}

}  // namespace

int main(int argc, char** argv) {
  std::string ut, ut_timing, ekf, ekf_timing;
  double seconds = 4.0, tol = 1e-9;
  size_t free_steps = 150;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) usage(flag + " needs a value");
    const char* v = argv[++i];
    if (flag == "--ut") ut = v;
    else if (flag == "--ut-timing") ut_timing = v;
    else if (flag == "--ekf") ekf = v;
    else if (flag == "--ekf-timing") ekf_timing = v;
    else if (flag == "--seconds") seconds = positive("--seconds", v);
    else if (flag == "--tol") tol = positive("--tol", v);
    else if (flag == "--free-steps") free_steps = size_t(positive("--free-steps", v));
    else usage("unknown argument '" + flag + "'");
  }
  if (ut.empty() || ut_timing.empty() || ekf.empty() || ekf_timing.empty())
    usage("--ut, --ut-timing, --ekf and --ekf-timing are required");
  Scheme u, e;
  try {
    u = run_scheme<UtPeer>("UT-DUA", ut, ut_timing, seconds, tol, free_steps);
    e = run_scheme<EkfPeer>("EKF-DUA", ekf, ekf_timing, seconds, tol, free_steps);
  } catch (const std::exception& ex) {
    std::fprintf(stderr, "peer: %s\n", ex.what());
    return 2;
  }
  const bool ok = u.ok && e.ok;
  std::printf("check: %s\n", ok ? "PASS" : "FAIL");
  std::printf(
      "RESULT {\"ut_dua\": {\"peer_us\": %.4f, \"ours_us\": %.4f, \"speedup\": %.3f}, "
      "\"ekf_dua\": {\"peer_us\": %.4f, \"ours_us\": %.4f, \"speedup\": %.3f}}\n",
      u.peer_us, u.ours_us, u.peer_us / u.ours_us, e.peer_us, e.ours_us, e.peer_us / e.ours_us);
  return ok ? 0 : 1;
}
