// Double-precision reference for the 4th-order Butterworth force filter
// (thesis eq. B.4), designed independently of firmware/core/ctl_filter.c:
//   analog poles = roots of the normalised Butterworth polynomial, found
//   with Eigen (companion matrix eigenvalues); digital poles by the bilinear
//   map z = (K + s)/(K - s) with K = wc / tan(wc Ts / 2) (pre-warping, so
//   the -3 dB point is exactly wc); both zeros of each section at z = -1;
//   gain chosen for unity DC gain.
// The cascade is realised as one 4-state state-space model (Eigen), and can
// also be built from arbitrary (e.g. quantised) biquad coefficients.
#ifndef REF_FILTER_HPP
#define REF_FILTER_HPP

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <vector>

namespace ref {

struct biquad {
    double b0, b1, b2, a1, a2; // y = b.x - a1 y1 - a2 y2
};

// Exact Butterworth coefficient of s^1 and s^3 for order 4.
inline double butter4_c1()
{
    const double pi = 3.14159265358979323846;
    return 2.0 * (std::cos(pi / 8.0) + std::cos(3.0 * pi / 8.0));
}

// Two sections, ordered as in the core: sec[0] is the better damped pair.
inline std::array<biquad, 2> butter4_design(double wc, double fs)
{
    // Normalised polynomial p^4 + c1 p^3 + (2 + sqrt 2) p^2 + c1 p + 1.
    const double c1 = butter4_c1();
    const double c2 = 2.0 + std::sqrt(2.0);
    Eigen::Matrix4d comp = Eigen::Matrix4d::Zero();
    comp(0, 0) = -c1;
    comp(0, 1) = -c2;
    comp(0, 2) = -c1;
    comp(0, 3) = -1.0;
    comp(1, 0) = 1.0;
    comp(2, 1) = 1.0;
    comp(3, 2) = 1.0;
    Eigen::EigenSolver<Eigen::Matrix4d> es(comp, false);
    std::vector<std::complex<double>> poles;
    for (int i = 0; i < 4; ++i) {
        const std::complex<double> p = es.eigenvalues()(i) * wc;
        if (p.imag() > 0.0) {
            poles.push_back(p);
        }
    }
    // Most damped (largest |Re|/|p|) first.
    std::sort(poles.begin(), poles.end(),
              [](const std::complex<double> &a, const std::complex<double> &b) {
                  return -a.real() / std::abs(a) > -b.real() / std::abs(b);
              });
    const double K = wc / std::tan(wc / (2.0 * fs));
    std::array<biquad, 2> out{};
    for (std::size_t k = 0; k < 2; ++k) {
        const std::complex<double> z = (K + poles[k]) / (K - poles[k]);
        biquad q{};
        q.a1 = -2.0 * z.real();
        q.a2 = std::norm(z);
        const double g = (1.0 + q.a1 + q.a2) / 4.0;
        q.b0 = g;
        q.b1 = 2.0 * g;
        q.b2 = g;
        out[k] = q;
    }
    return out;
}

// State-space realisation x[n+1] = A x + B u, y = C x + D u of a cascade of
// biquads (each in transposed direct form II, cascaded by substitution).
struct state_space {
    Eigen::MatrixXd A;
    Eigen::VectorXd B;
    Eigen::RowVectorXd C;
    double D = 0.0;
};

inline state_space biquad_ss(const biquad &q)
{
    state_space s;
    s.A.resize(2, 2);
    s.A << -q.a1, 1.0, -q.a2, 0.0;
    s.B.resize(2);
    s.B << q.b1 - q.a1 * q.b0, q.b2 - q.a2 * q.b0;
    s.C.resize(2);
    s.C << 1.0, 0.0;
    s.D = q.b0;
    return s;
}

// Series connection: first s1, then s2.
inline state_space series(const state_space &s1, const state_space &s2)
{
    const Eigen::Index n1 = s1.A.rows();
    const Eigen::Index n2 = s2.A.rows();
    state_space s;
    s.A = Eigen::MatrixXd::Zero(n1 + n2, n1 + n2);
    s.A.topLeftCorner(n1, n1) = s1.A;
    s.A.bottomRightCorner(n2, n2) = s2.A;
    s.A.bottomLeftCorner(n2, n1) = s2.B * s1.C;
    s.B.resize(n1 + n2);
    s.B.head(n1) = s1.B;
    s.B.tail(n2) = s2.B * s1.D;
    s.C.resize(n1 + n2);
    s.C.head(n1) = s2.D * s1.C;
    s.C.tail(n2) = s2.C;
    s.D = s2.D * s1.D;
    return s;
}

inline state_space cascade_ss(const std::array<biquad, 2> &c)
{
    return series(biquad_ss(c[0]), biquad_ss(c[1]));
}

// Running simulation of a state-space model.
struct ss_sim {
    const state_space *m;
    Eigen::VectorXd x;
    explicit ss_sim(const state_space &model)
        : m(&model), x(Eigen::VectorXd::Zero(model.A.rows()))
    {
    }
    // Steady state of a constant input u: x = (I - A)^-1 B u.
    void reset(double u)
    {
        const Eigen::Index n = m->A.rows();
        x = (Eigen::MatrixXd::Identity(n, n) - m->A).partialPivLu().solve(m->B * u);
    }
    double step(double u)
    {
        const double y = m->C.dot(x) + m->D * u;
        x = m->A * x + m->B * u;
        return y;
    }
};

// Impulse response h[0..n-1].
inline std::vector<double> impulse(const state_space &m, std::size_t n)
{
    std::vector<double> h(n);
    ss_sim s(m);
    for (std::size_t i = 0; i < n; ++i) {
        h[i] = s.step(i == 0 ? 1.0 : 0.0);
    }
    return h;
}

inline double l1(const std::vector<double> &h)
{
    double s = 0.0;
    for (double v : h) {
        s += std::fabs(v);
    }
    return s;
}

// A-priori bound on the double rounding error of ss_sim::step() for inputs
// |u| <= max_u (standard first-order model, u = 2^-53):
//   x^[n+1] = A x^ + B u + delta,  |delta_i| <= g_m (|A||x| + |B||u|)_i
//   y^ = C x^ + D u + eta,         |eta|     <= g_m (|C||x| + |D||u|)
// with g_m = m u / (1 - m u), m = terms per dot product (states + 1); the
// state is bounded by xmax_i = sum_k |(A^k B)_i| max_u, and an injected
// delta reaches y through C A^j, so
//   |y^ - y| <= sum_j sum_i |(C A^j)_i| dmax_i + emax.
// The sums run over n terms (n chosen so that the tails are negligible).
inline double ss_roundoff_bound(const state_space &m, double max_u,
                                std::size_t n)
{
    const Eigen::Index ns = m.A.rows();
    const double u = std::ldexp(1.0, -53);
    const double mt = static_cast<double>(ns + 1);
    const double g = mt * u / (1.0 - mt * u);
    Eigen::VectorXd xmax = Eigen::VectorXd::Zero(ns);
    Eigen::VectorXd akb = m.B;
    Eigen::RowVectorXd cak = m.C;
    Eigen::RowVectorXd gain = Eigen::RowVectorXd::Zero(ns);
    for (std::size_t k = 0; k < n; ++k) {
        xmax += akb.cwiseAbs();
        gain += cak.cwiseAbs();
        akb = m.A * akb;
        cak = cak * m.A;
    }
    xmax *= max_u;
    const Eigen::VectorXd dmax =
        g * (m.A.cwiseAbs() * xmax + m.B.cwiseAbs() * max_u);
    const double emax =
        g * (m.C.cwiseAbs().dot(xmax) + std::fabs(m.D) * max_u);
    // 1 % allowance for the second-order terms (error in x^ itself).
    return 1.01 * (gain.dot(dmax) + emax);
}

// Spectral radius of A (largest pole modulus), for choosing lengths.
inline double pole_radius(const state_space &m)
{
    Eigen::EigenSolver<Eigen::MatrixXd> es(m.A, false);
    double r = 0.0;
    for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) {
        r = std::max(r, std::abs(es.eigenvalues()(i)));
    }
    return r;
}

// Impulse-response length after which the remaining tail is below tol
// relative to the peak: geometric envelope r^n with a polynomial factor
// allowance (repeated-pole-free cascade, order 4).
inline std::size_t settle_len(const state_space &m, double tol)
{
    const double r = pole_radius(m);
    const double n = std::log(tol) / std::log(r);
    return static_cast<std::size_t>(std::ceil(2.0 * n)) + 64U;
}

// Norms that the fixed-point filter's error bound is made of (see
// tests/reference/test_filter.cpp for the derivation):
//   B_round = 0.5 ||h2q||_1 + 0.5 + 2^-31 (||g1q||_1 ||h2q||_1 + ||g2q||_1)
// is the bound on |y_core - Hq x| in output LSB for the two-section
// error-feedback cascade, and ||hq - h||_1 the coefficient-quantisation
// gain (times max|x|).
struct filter_norms {
    std::size_t n_ir = 0;
    double l1_hq = 0, l1_h2q = 0, l1_g1q = 0, l1_g2q = 0, l1_dh = 0;
    double b_round = 0;
    std::vector<double> hq;
};

inline filter_norms compute_norms(const std::array<biquad, 2> &quant,
                                  const std::array<biquad, 2> &exact)
{
    filter_norms f;
    const state_space sq = cascade_ss(quant);
    const state_space sx = cascade_ss(exact);
    // Tail below 1e-18 of the peak: the norms are exact to double precision.
    f.n_ir = settle_len(sq, 1e-18);
    f.hq = impulse(sq, f.n_ir);
    const std::vector<double> hx = impulse(sx, f.n_ir);
    const biquad a1{1.0, 0.0, 0.0, quant[0].a1, quant[0].a2};
    const biquad a2{1.0, 0.0, 0.0, quant[1].a1, quant[1].a2};
    f.l1_hq = l1(f.hq);
    f.l1_h2q = l1(impulse(biquad_ss(quant[1]), f.n_ir));
    f.l1_g1q = l1(impulse(biquad_ss(a1), f.n_ir));
    f.l1_g2q = l1(impulse(biquad_ss(a2), f.n_ir));
    double dh = 0.0;
    for (std::size_t i = 0; i < f.n_ir; ++i) {
        dh += std::fabs(f.hq[i] - hx[i]);
    }
    f.l1_dh = dh;
    f.b_round = 0.5 * f.l1_h2q + 0.5 +
                (f.l1_g1q * f.l1_h2q + f.l1_g2q) * std::ldexp(1.0, -31);
    return f;
}

// Transposed-direct-form-II biquad state in double: the reference used for
// the "same coefficients, no rounding" model.
struct biquad_sim {
    biquad q;
    double s1 = 0.0, s2 = 0.0;
    double step(double x)
    {
        const double y = q.b0 * x + s1;
        s1 = q.b1 * x - q.a1 * y + s2;
        s2 = q.b2 * x - q.a2 * y;
        return y;
    }
};

} // namespace ref

#endif
