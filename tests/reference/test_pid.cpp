// Reference test of the fixed-point PID (firmware/core/ctl_pid.h) against a
// double PID with the same discretisation (tests/support/ref_pid.hpp:
// backward-Euler filtered derivative, conditional integration that cuts an
// increment so the output lands on the limit, integral clamped into
// [lo, hi] every tick), with the thesis's gains:
//   force loop  Kp 70 W/N,  Ti 0.0115 s, Td 0.003 s, Tf 0 and 0.0005 s
//   position    Kp 0.5 N/deg, Ti 0.1 s, Td 0.06 s,  Tf 0.005 s
// at 5 kHz, on steps, sums of sines and Gaussian noise, without limits,
// with fixed limits and with limits that move every tick.
//
// Bound (per tick, derived in ref_pid.hpp from the Q formats):
//   |u_core - u_ref| <= |dkp||e| + 0.5                      (P, Q16 gain)
//                     + sum_n |dki||e[n]| + 0.5              (I, Q28 gain,
//                                                exact Q50 accumulation,
//                                                so only the gain error
//                                                accumulates over the run)
//                     + D bound (Q16 kd, Q30 ad, 0.5-1 LSB rounding/tick,
//                                decaying with ad)
// where dkp = kp_q16/2^16 - Kp etc. (|dk| <= 2^-17, 2^-29, 2^-17, 2^-31).
// The bound is recomputed every tick and the check is err <= bound at every
// tick; the report gives the worst ratio and the largest bound reached.
extern "C" {
#include "ctl_pid.h"
}

#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "ref_check.hpp"
#include "ref_pid.hpp"

namespace {

constexpr double kRate = 5000.0;
constexpr double kQ22 = 4194304.0;
constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kTicks = 35000; // 7 s

int32_t q22(double v)
{
    const double s = std::round(v * kQ22);
    return static_cast<int32_t>(std::clamp(s, -2147483648.0, 2147483647.0));
}

struct gainset {
    const char *name;
    double kp, ti, td, tf;
    double e_scale;   // typical error size (input unit)
    double lim_scale; // typical output limit (output unit)
};

struct limits {
    std::vector<int32_t> lo, hi;
};

std::vector<double> sig_steps(const gainset &g)
{
    const double lv[] = {0.0, 0.5, -1.0, 2.5, -0.25, 10.0, 0.0};
    std::vector<double> e;
    for (double l : lv) {
        e.insert(e.end(), kTicks / 7, l * g.e_scale);
    }
    return e;
}

std::vector<double> sig_sines(const gainset &g)
{
    std::vector<double> e(kTicks);
    for (std::size_t n = 0; n < kTicks; ++n) {
        const double t = n / kRate;
        e[n] = g.e_scale * (1.0 * std::sin(2 * kPi * 1.0 * t) +
                            0.3 * std::sin(2 * kPi * 20.0 * t + 0.3) +
                            0.05 * std::sin(2 * kPi * 300.0 * t + 1.1));
    }
    return e;
}

std::vector<double> sig_noise(const gainset &g, double sigma)
{
    std::mt19937 rng(1234U);
    std::normal_distribution<double> nd(0.0, sigma);
    std::vector<double> e(kTicks);
    for (std::size_t n = 0; n < kTicks; ++n) {
        e[n] = 0.05 * g.e_scale + nd(rng);
    }
    return e;
}

std::vector<double> sig_step_noise(const gainset &g, double sigma)
{
    std::vector<double> a = sig_steps(g);
    const std::vector<double> b = sig_noise(g, sigma);
    for (std::size_t n = 0; n < a.size(); ++n) {
        a[n] += b[n];
    }
    return a;
}

limits lim_none()
{
    return limits{std::vector<int32_t>(kTicks, INT32_MIN),
                  std::vector<int32_t>(kTicks, INT32_MAX)};
}

limits lim_fixed(double lo, double hi)
{
    return limits{std::vector<int32_t>(kTicks, q22(lo)),
                  std::vector<int32_t>(kTicks, q22(hi))};
}

// Limits that move every tick: slow sweeps, jumps (as rapid heating drops
// Pmax from Phi to Plo), per-tick jitter, stretches with lo == hi and with
// lo > 0 (a positive floor).
limits lim_moving(double s)
{
    std::mt19937 rng(99U);
    std::uniform_real_distribution<double> jit(-0.01, 0.01);
    limits l{std::vector<int32_t>(kTicks), std::vector<int32_t>(kTicks)};
    for (std::size_t n = 0; n < kTicks; ++n) {
        const double t = n / kRate;
        double hi = s * (0.2 + 0.8 * (0.5 + 0.5 * std::sin(2 * kPi * 3.1 * t)));
        double lo = -s * (0.2 + 0.8 * (0.5 + 0.5 * std::cos(2 * kPi * 1.7 * t)));
        if ((n / 700) % 3 == 1) {
            hi = 0.2 * s; // jump down
        }
        if ((n / 1100) % 4 == 2) {
            lo = 0.05 * s; // positive floor
        }
        hi += s * jit(rng);
        lo += s * jit(rng);
        if ((n / 2300) % 7 == 3) {
            lo = hi; // degenerate interval
        }
        l.lo[n] = q22(std::min(lo, hi));
        l.hi[n] = q22(std::max(lo, hi));
    }
    return l;
}

struct run_stats {
    double worst_ratio = 0.0; // max over ticks and over p, i, d, u of err/bound
    double worst_err = 0.0, worst_bound = 0.0;
    std::size_t worst_tick = 0;
    const char *worst_what = "u";
    double max_err_u = 0.0, max_bound_u = 0.0;
    std::size_t ambiguous = 0, flag_bad = 0;
};

void run_case(const gainset &g, const char *sname, const std::vector<double> &es,
              const char *lname, const limits &lm)
{
    ctl_pid_coef_t c;
    REF_CHECK(ctl_pid_design(&c, g.kp, g.ti, g.td, g.tf, kRate) == 0, "%s",
              g.name);
    ref::pid_ref r(ref::pid_exact(g.kp, g.ti, g.td, g.tf, kRate),
                   ref::pid_quant(c));
    ctl_pid_state_t s;
    ctl_pid_reset(&s);
    run_stats st;
    for (std::size_t n = 0; n < es.size(); ++n) {
        const int32_t e = q22(es[n]);
        const int32_t lo = lm.lo[n], hi = lm.hi[n];
        ctl_pid_out_t po;
        ctl_pid_step(&s, &c, e, lo, hi, &po);
        const ref::pid_ref::out o = r.step(e, 0.0, e, 0.0, lo, hi, 0.0);
        st.ambiguous += o.ambiguous ? 1U : 0U;
        const struct {
            const char *what;
            double err, bound;
        } cmp[] = {
            {"p", std::fabs(po.p_q22 - o.p), o.bp},
            {"i", std::fabs(po.i_q22 - o.i), o.bi},
            // telemetry d is saturated to int32
            {"d", std::fabs(po.d_q22 - std::clamp(o.d, -2147483648.0, 2147483647.0)),
             o.bd},
            {"u", std::fabs(po.u_q22 - o.u), o.bu},
        };
        for (const auto &k : cmp) {
            // + the rounding of the subtraction itself: 2^-52 relative on
            // values below 2^32 LSB, i.e. 2^-20 LSB.
            const double ratio = k.err / (k.bound + std::ldexp(1.0, -20));
            if (ratio > st.worst_ratio) {
                st.worst_ratio = ratio;
                st.worst_err = k.err;
                st.worst_bound = k.bound;
                st.worst_tick = n;
                st.worst_what = k.what;
            }
        }
        st.max_err_u = std::max(st.max_err_u, cmp[3].err);
        st.max_bound_u = std::max(st.max_bound_u, o.bu);
        // Saturation flag where the reference is unambiguous.
        const uint8_t want = o.u_unclamped > hi + o.bu   ? 1U
                             : o.u_unclamped < lo - o.bu ? 2U
                                                         : 0U;
        const bool clear_inside =
            o.u_unclamped < hi - o.bu && o.u_unclamped > lo + o.bu;
        if ((want != 0U && po.saturated != want) ||
            (clear_inside && po.saturated != 0U)) {
            ++st.flag_bad;
        }
    }
    std::printf("  %-18s %-12s %-7s max|du| %8.3f LSB (max bound %9.3f); "
                "worst err/bound %.3f (%s, %.3f/%.3f @%zu); near cut %zu\n",
                g.name, sname, lname, st.max_err_u, st.max_bound_u,
                st.worst_ratio, st.worst_what, st.worst_err, st.worst_bound,
                st.worst_tick, st.ambiguous);
    REF_CHECK(st.worst_ratio <= 1.0,
              "%s/%s/%s: %s err %.4f LSB > bound %.4f at tick %zu", g.name,
              sname, lname, st.worst_what, st.worst_err, st.worst_bound,
              st.worst_tick);
    REF_CHECK(st.flag_bad == 0, "%s/%s/%s: %zu saturation flags wrong", g.name,
              sname, lname, st.flag_bad);
}

} // namespace

int main()
{
    const gainset sets[] = {
        // force loop: errors of ~10 mN, powers up to 14.4 W
        {"force Tf=0", 70.0, 0.0115, 0.003, 0.0, 0.01, 14.4},
        {"force Tf=0.5ms", 70.0, 0.0115, 0.003, 0.0005, 0.01, 14.4},
        // position loop: errors of ~2 degrees, force reference up to 3 N
        {"position", 0.5, 0.1, 0.06, 0.005, 2.0, 3.0},
    };
    for (const gainset &g : sets) {
        // Q-format quantisation of the gains, for the record.
        ctl_pid_coef_t c;
        (void)ctl_pid_design(&c, g.kp, g.ti, g.td, g.tf, kRate);
        const ref::pid_gains x = ref::pid_exact(g.kp, g.ti, g.td, g.tf, kRate);
        const ref::pid_gains q = ref::pid_quant(c);
        std::printf("%s: kp %.9g (rel %.1e) ki %.9g (rel %.1e) kd %.9g (rel "
                    "%.1e) ad %.9g (abs %.1e)\n",
                    g.name, x.kp, std::fabs(q.kp / x.kp - 1), x.ki,
                    std::fabs(q.ki / x.ki - 1), x.kd, std::fabs(q.kd / x.kd - 1),
                    x.ad, std::fabs(q.ad - x.ad));
        // Derived quantisation limits: |dk| <= half an LSB of each Q format.
        REF_CHECK(std::fabs(q.kp - x.kp) <= std::ldexp(1.0, -17), "%s kp", g.name);
        REF_CHECK(std::fabs(q.ki - x.ki) <= std::ldexp(1.0, -29), "%s ki", g.name);
        REF_CHECK(std::fabs(q.kd - x.kd) <= std::ldexp(1.0, -17), "%s kd", g.name);
        REF_CHECK(std::fabs(q.ad - x.ad) <= std::ldexp(1.0, -31), "%s ad", g.name);

        const double sigma = g.e_scale * 0.5; // 5 mN / 1 degree
        const struct {
            const char *name;
            std::vector<double> e;
        } sigs[] = {
            {"steps", sig_steps(g)},
            {"sines", sig_sines(g)},
            {"noise", sig_noise(g, sigma)},
            {"steps+noise", sig_step_noise(g, sigma)},
        };
        const struct {
            const char *name;
            limits l;
        } lims[] = {
            {"none", lim_none()},
            {"fixed", g.lim_scale > 5.0 ? lim_fixed(0.0, 5.0)
                                        : lim_fixed(-g.lim_scale, g.lim_scale)},
            {"moving", lim_moving(g.lim_scale)},
        };
        for (const auto &sg : sigs) {
            for (const auto &lm : lims) {
                run_case(g, sg.name, sg.e, lm.name, lm.l);
            }
        }
    }
    return ref::summary();
}
