// Reference test of the whole differential force controller: ctl_step() in
// CTL_MODE_DIFF with the default parameters compiled by ctl_config_compile(),
// against a double-precision re-implementation of the same equations in the
// same order (ctl_step.c, s_diff_force):
//   load-cell code -> N, 4th-order Butterworth (exact design, Eigen state
//   space), R = V / I with I from the previous tick's DAC code (the last
//   trusted R held while I is below the trust level), rapid heating
//   eq. 6.3, anti-slack S(Ks (Fmin - min F)), anti-overload mode 2 (inside
//   the dynamic saturation), PID (derivative on dw F_ref - F_diff,
//   ctl_pid_step_2dof; force.dw = 1 by default) with limits [-(Pmax_R - P_as) - P_ao,
//   Pmax_L - P_as + P_ao], soft saturation eq. 6.2, + P_as, clamp to
//   [0, ceiling] (mode 2: max(Pmax + P_ao, P_as)), I = sqrt(P / Rnom),
//   12-bit DAC code; the 9 N overload trip (also at either ADC rail).
// The reference computes everything from the parameter values in double;
// the compiled integer coefficients are read only to evaluate the
// quantisation terms of the bounds (|q - exact| of each coefficient).
//
// Stimulus: the same raw ADC codes go to both. They come from a small
// synthetic bed closed around the core's DAC output (first-order thermal
// force per wire, K 1.7 N/W, T 0.7579 s; resistance falling from ~94 to
// ~81 ohm as the wire heats; voltage code = I R of the current that flowed;
// +-0.005 N load-cell noise; a force bump that trips anti-overload; a final
// 9.5 N overload that trips the supervisor) and a reference sequence of
// +-2.5 N steps and a 2 Hz sine, 3.5 s in all.
//
// Two references run side by side:
//  A "from raw": its own filter on its own calibrated forces. Every stage
//    gets an a-priori bound; the PID integrator accumulates the filter's
//    per-tick bound over the run (worst case, open-loop accumulator), so the
//    power bound grows with time (reported).
//  B "from fm":  the same equations, fed the core's filtered forces
//    (tlm->fm_q22, themselves checked against A's filter within the derived
//    filter bound). The PID then sees exactly the core's error, so the
//    power bound contains only the controller's own quantisation and stays
//    small enough to check the DAC codes to the count.
// Bounds are derived stage by stage and recomputed every tick (see the
// comments at each stage); the checks are err <= bound at every tick, plus
// for B: DAC code == round(c_ref) unless c_ref is within its bound of a
// code boundary, and never more than 1 count off.
extern "C" {
#include "ctl_cal.h"
#include "ctl_config.h"
#include "ctl_params.h"
#include "ctl_step.h"
}

#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ref_check.hpp"
#include "ref_filter.hpp"
#include "ref_pid.hpp"

namespace {

constexpr double kQ16 = 65536.0;
constexpr double kQ22 = 4194304.0;
constexpr double kQ24 = 16777216.0;
constexpr double kPi = 3.14159265358979323846;
const double kL22 = std::ldexp(1.0, -22); // one Q22 LSB
const double kL16 = std::ldexp(1.0, -16);
const double kL24 = std::ldexp(1.0, -24);

// Worst err/bound of one quantity over the run.
struct tracker {
    const char *name;
    double ratio = 0.0, err = 0.0, bound = 0.0;
    std::size_t tick = 0, n = 0;
    double max_err = 0.0, max_bound = 0.0;
    explicit tracker(const char *nm) : name(nm) {}
    void add(double e, double b, std::size_t t)
    {
        // 1e-9 relative + 2^-40 absolute for the double subtraction itself.
        const double r = e / (b * (1.0 + 1e-9) + std::ldexp(1.0, -40));
        ++n;
        max_err = std::max(max_err, e);
        max_bound = std::max(max_bound, b);
        if (r > ratio) {
            ratio = r;
            err = e;
            bound = b;
            tick = t;
        }
    }
    void report(const char *path) const
    {
        std::printf("  %s %-8s n=%6zu max err %.3e (max bound %.3e); worst "
                    "err/bound %.3f (%.3e/%.3e @%zu)\n",
                    path, name, n, max_err, max_bound, ratio, err, bound, tick);
        REF_CHECK(ratio <= 1.0, "%s %s: err %.4e > bound %.4e at tick %zu", path,
                  name, err, bound, tick);
    }
};

// Exact parameter values (as double, like ctl_config_compile reads them).
struct exact_params {
    double rate, wc, kp, ti, td, tf, dw, a, fmin, ks, plo, phi, rt, rramp, ptrust,
        fmax, ko, rnom, fover, lc_off[2], lc_gain[2], v_gain[2], fs;
    bool as_on;
    int ao_mode;
};

exact_params read_params(const ctl_params_t &p)
{
    auto v = [&](ctl_param_id_t id) { return static_cast<double>(p.v[id]); };
    exact_params e{};
    e.rate = v(CTL_P_RATE);
    e.wc = v(CTL_P_FILTER_WC);
    e.kp = v(CTL_P_FORCE_KP);
    e.ti = v(CTL_P_FORCE_TI);
    e.td = v(CTL_P_FORCE_TD);
    e.tf = v(CTL_P_FORCE_TF);
    e.dw = v(CTL_P_FORCE_DW);
    e.a = v(CTL_P_SOFTSAT_A);
    e.fmin = v(CTL_P_ANTISLACK_FMIN);
    e.ks = v(CTL_P_ANTISLACK_KS);
    e.plo = v(CTL_P_RAPID_PLO);
    e.phi = v(CTL_P_RAPID_PHI);
    e.rt = v(CTL_P_RAPID_RT);
    e.rramp = v(CTL_P_RAPID_RRAMP);
    e.ptrust = v(CTL_P_RAPID_PTRUST);
    e.fmax = v(CTL_P_AO_FMAX);
    e.ko = v(CTL_P_AO_KO);
    e.rnom = v(CTL_P_DRIVE_RNOM);
    e.fover = v(CTL_P_SUP_FOVER);
    e.lc_off[0] = v(CTL_P_CAL_LC_L_OFF);
    e.lc_off[1] = v(CTL_P_CAL_LC_R_OFF);
    e.lc_gain[0] = v(CTL_P_CAL_LC_L_GAIN);
    e.lc_gain[1] = v(CTL_P_CAL_LC_R_GAIN);
    e.v_gain[0] = v(CTL_P_CAL_V_L_GAIN);
    e.v_gain[1] = v(CTL_P_CAL_V_R_GAIN);
    e.fs = v(CTL_P_CAL_DAC_FS);
    e.as_on = v(CTL_P_ANTISLACK_EN) != 0.0;
    e.ao_mode = static_cast<int>(v(CTL_P_AO_MODE));
    return e;
}

// Quantisation errors |q - exact| of every compiled coefficient, in SI.
struct quant_errors {
    double lc_gain[2], v_gain[2], a_per_code, code_per_a, inv_rnom;
    double plo, phi, rt, rramp, slope, fmin, ks, fmax, ko, four_a, inv16a;
    double cpa_q, inv16a_q; // quantised values themselves
};

quant_errors read_quant(const ctl_cfg_t &c, const exact_params &e)
{
    quant_errors q{};
    for (int ch = 0; ch < 2; ++ch) {
        q.lc_gain[ch] = std::fabs(std::ldexp(c.cal.lc_gain_q38[ch], -38) - e.lc_gain[ch]);
        q.v_gain[ch] = std::fabs(std::ldexp(c.cal.v_gain_q32[ch], -32) - e.v_gain[ch]);
    }
    q.a_per_code = std::fabs(std::ldexp(c.cal.a_per_code_q32, -32) - e.fs / 4095.0);
    // The DAC code's bound (dac_ref) is that of a two-step path, I =
    // sqrt(P / Rnom) with 1/Rnom in Q32, code = I 4095 / I_fs in Q12; the
    // core's one-step code = sqrt(P code2_per_w) stays within it (the
    // check on every tick below).
    q.cpa_q = std::ldexp(static_cast<double>(std::lround(std::ldexp(4095.0 / e.fs, 12))), -12);
    q.code_per_a = std::fabs(q.cpa_q - 4095.0 / e.fs);
    q.inv_rnom = std::fabs(std::ldexp(static_cast<double>(std::lround(std::ldexp(1.0 / e.rnom, 32))), -32) -
                           1.0 / e.rnom);
    q.plo = std::fabs(c.rapid.plo_q22 * kL22 - e.plo);
    q.phi = std::fabs(c.rapid.phi_q22 * kL22 - e.phi);
    q.rt = std::fabs(c.rapid.rt_q16 * kL16 - e.rt);
    q.rramp = std::fabs(c.rapid.rramp_q16 * kL16 - e.rramp);
    q.slope = std::fabs(c.rapid.slope_q22 * kL22 - (e.phi - e.plo) / (e.rramp - e.rt));
    q.fmin = std::fabs(c.antislack.fmin_q22 * kL22 - e.fmin);
    q.ks = std::fabs(c.antislack.ks_q16 * kL16 - e.ks);
    q.fmax = std::fabs(c.antioverload.fmax_q22 * kL22 - e.fmax);
    q.ko = std::fabs(c.antioverload.ko_q16 * kL16 - e.ko);
    q.four_a = std::fabs(c.softsat.four_a_q22 * kL22 - 4.0 * e.a);
    q.inv16a_q = std::ldexp(c.softsat.inv_16a_q30, -30);
    q.inv16a = std::fabs(q.inv16a_q - 1.0 / (16.0 * e.a));
    return q;
}

// Soft saturation eq. 6.2, exact.
double softsat(double p, double a)
{
    if (p <= -4.0 * a) {
        return 0.0;
    }
    if (p > 4.0 * a) {
        return p;
    }
    return (p + 4.0 * a) * (p + 4.0 * a) / (16.0 * a);
}

// Bound on |S_core(p_core) - S(p)| given |p_core - p| <= bp. S has slope
// (x + 4a)/(8a) clipped to [0, 1], so over [p - bp, p + bp] it moves by at
// most bp times the largest slope there. The core's S differs from the
// exact one by its breakpoint 4a_q (t = p + 4a_q moves by |d4a|, and the
// branch edges move by |d4a|; S is C1 so each costs <= |d4a|), the rounding
// of t^2 to Q22 (0.5 LSB W^2, times 1/(16a)), the Q30 1/(16a) (times
// t^2 <= (8a)^2) and the final rounding (0.5 LSB). Where the whole interval
// is below -4a (and -4a_q) both are exactly 0.
double softsat_bound(double p, double bp, const exact_params &e,
                     const quant_errors &q)
{
    const double c = 4.0 * e.a;
    if (p + bp < -c - q.four_a) {
        return 0.0;
    }
    const double slope = std::clamp((p + bp + c + q.four_a) / (2.0 * c), 0.0, 1.0);
    const double t_max = 2.0 * c + q.four_a + bp;
    return bp * slope + 2.0 * q.four_a + 0.5 * kL22 * q.inv16a_q +
           q.inv16a * t_max * t_max + 0.5 * kL22;
}

// DAC code arithmetic (ctl_cal_dac_code): X = P inv_q + rho (Q48, |rho| <=
// 2^-49), I = floor(sqrt X) (loses < 2^-24 A), code = rnd(I cpa_q) with
// cpa_q the Q12 codes-per-ampere. Given
// |P_core - P| <= bp: |X - P/Rnom| <= bp inv_q + P |dinv| + 2^-49 = eX,
// |sqrt X - sqrt(P/Rnom)| <= min(eX / sqrt(P/Rnom), sqrt(eX)), so the
// unrounded core code is within
//   ec = cpa_q (dI + 2^-24) + I |dcpa|
// of c_ref = sqrt(P/Rnom) 4095/fs.
struct code_ref {
    double c;  // unrounded reference code
    double ec; // bound
};

code_ref dac_ref(double p, double bp, const exact_params &e, const quant_errors &q)
{
    const double y = std::max(p, 0.0) / e.rnom;
    const double inv_q = 1.0 / e.rnom + q.inv_rnom;
    const double ex = bp * inv_q + std::max(p, 0.0) * q.inv_rnom + std::ldexp(1.0, -49);
    const double sy = std::sqrt(y);
    double di = std::sqrt(ex);
    if (sy > 0.0) {
        di = std::min(di, ex / sy);
    }
    code_ref r;
    r.c = sy * 4095.0 / e.fs;
    r.ec = q.cpa_q * (di + kL24) + (sy + di) * q.code_per_a;
    return r;
}

long round_half_up(double x)
{
    return static_cast<long>(std::floor(x + 0.5));
}

long clamp_code(long c)
{
    return std::clamp<long>(c, 0, 4095);
}

// One reference controller (path A or B).
struct ref_ctl {
    const char *path;
    bool own_filter;
    exact_params e;
    quant_errors q;
    ref::state_space ss[2];
    ref::ss_sim *filt[2] = {nullptr, nullptr};
    double eps_fm = 0.0;    // a-priori filter bound (SI N), path A
    ref::pid_ref pid;
    bool started = false;
    bool tripped = false;
    bool started_pid = false;
    double r_held[2] = {0.0, 0.0}, b_held[2] = {0.0, 0.0};
    bool have_r[2] = {false, false};
    double f_ref_prev = 0.0;
    // trackers
    tracker t_fraw{"fraw"}, t_fm{"fm"}, t_r{"R"}, t_pmax{"Pmax"}, t_as{"P_as"},
        t_ao{"P_ao"}, t_pdiff{"P_diff"}, t_p{"P_wire"}, t_code{"code"};
    std::size_t trust_mismatch = 0, ambiguous = 0, code_bad = 0, code_off1 = 0, code_boundary = 0,
                code_far = 0, trip_mismatch = 0, shadow_trust = 0;
    std::size_t first_code_bad = SIZE_MAX;
    long worst_code_diff = 0;

    ref_ctl(const char *name, bool own, const exact_params &ep,
            const quant_errors &qe, const ctl_cfg_t &cfg)
        : path(name), own_filter(own), e(ep), q(qe),
          pid(ref::pid_exact(ep.kp, ep.ti, ep.td, ep.tf, ep.rate),
              ref::pid_quant(cfg.force_pid))
    {
        const auto exact = ref::butter4_design(e.wc, e.rate);
        const std::array<ref::biquad, 2> quant = {
            ref::biquad{cfg.filter.sec[0].b0 / 1073741824.0, cfg.filter.sec[0].b1 / 1073741824.0,
                        cfg.filter.sec[0].b0 / 1073741824.0, cfg.filter.sec[0].a1 / 1073741824.0,
                        cfg.filter.sec[0].a2 / 1073741824.0},
            ref::biquad{cfg.filter.sec[1].b0 / 1073741824.0, cfg.filter.sec[1].b1 / 1073741824.0,
                        cfg.filter.sec[1].b0 / 1073741824.0, cfg.filter.sec[1].a1 / 1073741824.0,
                        cfg.filter.sec[1].a2 / 1073741824.0}};
        for (int ch = 0; ch < 2; ++ch) {
            ss[ch] = ref::cascade_ss(exact);
        }
        // Filter bound (test_filter.cpp): |fm_core - H fraw_ref| <=
        //   ||hq||_1 max|fraw_core - fraw_ref| + B_round
        //   + ||hq - h||_1 max|fraw| + E_dbl, in Q22 LSB, with
        // |fraw_core - fraw_ref| <= 2^15 |dgain| + 0.5 LSB (|code - off|
        // <= 2^15) and |fraw| <= 2^15 gain.
        const ref::filter_norms fn = ref::compute_norms(quant, exact);
        const double gmax = std::max(e.lc_gain[0], e.lc_gain[1]);
        const double dgmax = std::max(q.lc_gain[0], q.lc_gain[1]);
        const double max_fraw = 32768.0 * gmax * kQ22;
        const double e_fraw = 32768.0 * dgmax * kQ22 + 0.5;
        const double e_dbl = ref::ss_roundoff_bound(ss[0], max_fraw, fn.n_ir);
        eps_fm = (fn.l1_hq * e_fraw + fn.b_round + fn.l1_dh * max_fraw + e_dbl) * kL22;
        if (own) {
            std::printf("  filter bound (path A): ||hq||1 %.4f * %.3f + B_round %.4f + "
                        "||hq-h||1 max|F| %.4f + E_dbl %.1e = %.4f LSB = %.3e N\n",
                        fn.l1_hq, e_fraw, fn.b_round, fn.l1_dh * max_fraw, e_dbl,
                        eps_fm / kL22, eps_fm);
        }
    }
    ~ref_ctl()
    {
        delete filt[0];
        delete filt[1];
    }
    ref_ctl(const ref_ctl &) = delete;
    ref_ctl &operator=(const ref_ctl &) = delete;

    // Rapid heating (eq. 6.3) as a continuous piecewise-linear function of R.
    double pmax_of(double r) const
    {
        const double r_lo = e.rnom / 4.0;
        const double r_hi = std::min(e.rnom * 4.0, 32000.0);
        if (r < r_lo || r > r_hi || r < e.rt) {
            return e.plo;
        }
        if (r >= e.rramp) {
            return e.phi;
        }
        return std::min(e.plo + (e.phi - e.plo) * (r - e.rt) / (e.rramp - e.rt), e.phi);
    }

    void step(std::size_t n, const ctl_raw_t &raw, int32_t f_ref_q22,
              const uint16_t prev_code[2], const tlm_snapshot_t &tlm,
              const ctl_out_t &out, const ctl_cfg_t &cfg, uint8_t law_fault)
    {
        // ---- 1. calibration: f = (code - off) gain; the core rounds the
        // Q38 gain (<= 2^-39 N/code) and the Q22 result (0.5 LSB).
        double fraw[2], fm[2], bfm[2];
        for (int ch = 0; ch < 2; ++ch) {
            const double d = raw.lc_code[ch] - e.lc_off[ch];
            fraw[ch] = d * e.lc_gain[ch];
            const double b = std::fabs(d) * q.lc_gain[ch] + 0.5 * kL22;
            t_fraw.add(std::fabs(tlm.fraw_q22[ch] * kL22 - fraw[ch]), b, n);
        }
        // ---- 3. supervisor (before the controllers in ctl_step): trip on
        // |fraw| >= fover or an ADC code at either rail (the force is at or
        // beyond the converter's span); ambiguous within the calibration
        // bound of fover.
        bool trip = tripped;
        for (int ch = 0; ch < 2; ++ch) {
            const double b = std::fabs(raw.lc_code[ch] - e.lc_off[ch]) * q.lc_gain[ch] +
                             0.5 * kL22;
            const bool over = std::fabs(fraw[ch]) >= e.fover || raw.lc_code[ch] == 0U ||
                              raw.lc_code[ch] == 0xFFFFU;
            const bool amb = std::fabs(std::fabs(fraw[ch]) - e.fover) <= b;
            trip = trip || (amb ? law_fault != 0U : over);
        }
        if (trip != (law_fault != 0U)) {
            ++trip_mismatch;
        }
        // ---- 2. filter (path A: own, exact design; path B: the core's).
        for (int ch = 0; ch < 2; ++ch) {
            if (own_filter) {
                if (!started) {
                    filt[ch] = new ref::ss_sim(ss[ch]);
                    filt[ch]->reset(fraw[ch]);
                }
                fm[ch] = filt[ch]->step(fraw[ch]);
                bfm[ch] = eps_fm;
                t_fm.add(std::fabs(tlm.fm_q22[ch] * kL22 - fm[ch]), eps_fm, n);
            } else {
                fm[ch] = tlm.fm_q22[ch] * kL22;
                bfm[ch] = 0.0;
            }
        }
        started = true;
        if (trip) {
            tripped = true;
            // Mode OFF: heaters off.
            const bool off = out.amp_enable == 0U && out.dac_code[0] == 0U &&
                             out.dac_code[1] == 0U && tlm.p_q22[0] == 0 &&
                             tlm.p_q22[1] == 0;
            if (!off) {
                ++trip_mismatch;
            }
            return;
        }

        // ---- 2b. R = V / I with I from the previous tick's DAC code.
        // |V_core - V| <= code |dvg| + 0.5 LSB16, |I_core - I| <= code
        // |dapc| + 0.5 LSB24; trust: I >= sqrt(ptrust/Rnom) (core threshold
        // rounded to Q24, 0.5 LSB24); |R_core - R| <= (eV I + V eI) /
        // (I (I - eI)) + 0.5 LSB16. While untrusted the last trusted R (and
        // its bound) is held; with none yet the ceiling is Plo.
        double pmax[2], bpm[2];
        const double slope = (e.phi - e.plo) / (e.rramp - e.rt);
        for (int ch = 0; ch < 2; ++ch) {
            const double v = raw.v_code[ch] * e.v_gain[ch];
            const double ev = raw.v_code[ch] * q.v_gain[ch] + 0.5 * kL16;
            const double i = prev_code[ch] * e.fs / 4095.0;
            const double ei = prev_code[ch] * q.a_per_code + 0.5 * kL24;
            const double i_trust = std::sqrt(e.ptrust / e.rnom);
            bool trusted = i >= i_trust;
            double r = 0.0, er = 0.0;
            if (i > ei) {
                r = v / i;
                er = (ev * i + std::fabs(v) * ei) / (i * (i - ei)) + 0.5 * kL16;
            }
            if (std::fabs(i - i_trust) <= ei + 0.5 * kL24) {
                // Either decision is consistent with the arithmetic: follow
                // the core (new R reported, or the held one kept).
                trusted = tlm.r_q16[ch] != -1 && i > ei &&
                          std::fabs(tlm.r_q16[ch] / kQ16 - r) <= er;
                ++shadow_trust;
            }
            if (trusted) {
                r_held[ch] = r;
                b_held[ch] = er;
                have_r[ch] = true;
            }
            if (!have_r[ch]) {
                if (tlm.r_q16[ch] != -1) {
                    ++trust_mismatch;
                }
                pmax[ch] = e.plo;
                bpm[ch] = q.plo;
            } else {
                const double rh = r_held[ch];
                const double erh = b_held[ch];
                t_r.add(std::fabs(tlm.r_q16[ch] / kQ16 - rh), erh, n);
                // The only jump of Pmax(R) is at the top of the plausibility
                // window (Phi -> Plo); within er of it follow the core.
                const double r_hi = std::min(e.rnom * 4.0, 32000.0);
                if (std::fabs(rh - r_hi) <= erh + kL16) {
                    pmax[ch] = tlm.pmax_q22[ch] == cfg.rapid.plo_q22 ? e.plo : e.phi;
                } else {
                    pmax[ch] = pmax_of(rh);
                }
                // Lipschitz (slope) times the R error and the threshold
                // quantisation, the slope's Q22 error over the 5 ohm ramp
                // (+ er), Plo/Phi quantisation, ramp rounding 0.5 LSB.
                bpm[ch] = slope * (erh + q.rt + q.rramp) +
                          (e.rramp - e.rt + erh + q.rt) * q.slope + q.plo + q.phi +
                          0.5 * kL22;
            }
            t_pmax.add(std::fabs(tlm.pmax_q22[ch] * kL22 - pmax[ch]), bpm[ch], n);
        }

        // ---- 4. common-mode terms.
        const double bf = std::max(bfm[0], bfm[1]);
        double p_as = 0.0, b_as = 0.0;
        if (e.as_on) {
            // x = Ks (Fmin - min F): |dx| <= Ks (bf + |dFmin|) + |dKs| |def|
            // + 0.5 LSB; then S (softsat_bound).
            const double def = e.fmin - std::min(fm[0], fm[1]);
            const double x = e.ks * def;
            const double bx = e.ks * (bf + q.fmin) + q.ks * (std::fabs(def) + bf + q.fmin) +
                              0.5 * kL22;
            p_as = softsat(x, e.a);
            b_as = softsat_bound(x, bx, e, q);
            t_as.add(std::fabs(tlm.p_as_q22 * kL22 - p_as), b_as, n);
        }
        double p_ao = 0.0, b_ao = 0.0;
        if (e.ao_mode != 0) {
            // min(0, Ko (Fmax - max F)): Ko (bf + |dFmax|) + |dKo| |margin|
            // + 0.5 LSB; min(0, .) is 1-Lipschitz.
            const double margin = e.fmax - std::max(fm[0], fm[1]);
            p_ao = std::min(0.0, e.ko * margin);
            b_ao = e.ko * (bf + q.fmax) + q.ko * (std::fabs(margin) + bf + q.fmax) +
                   0.5 * kL22;
            t_ao.add(std::fabs(tlm.p_ao_q22 * kL22 - p_ao), b_ao, n);
        }

        // ---- 5. dynamic saturation limits (mode 2: P_ao inside); sums are
        // exact in the core, so the bounds add; max/min with 0 1-Lipschitz.
        double hi = pmax[0] - p_as;
        double lo = -(pmax[1] - p_as);
        if (e.ao_mode == 2) {
            hi += p_ao;
            lo -= p_ao;
        }
        hi = std::max(hi, 0.0);
        lo = std::min(lo, 0.0);
        const double b_hi = bpm[0] + b_as + (e.ao_mode == 2 ? b_ao : 0.0);
        const double b_lo = bpm[1] + b_as + (e.ao_mode == 2 ? b_ao : 0.0);

        // ---- 6. PID on e = f_ref - (F_L - F_R), in Q22 LSB units.
        const double err = f_ref_q22 - (fm[0] - fm[1]) * kQ22;
        const double berr = (bfm[0] + bfm[1]) * kQ22;
        // Derivative input (2-DOF): ed = dw f_ref - (F_L - F_R); the core
        // forms rnd(dw_q16 f_ref / 2^16), so its increment de differs by
        // |dw_q - dw| |f_ref[n] - f_ref[n-1]| + 2 x 0.5 LSB of rounding (none
        // when dw_q16 = 2^16) + the two ticks' force errors.
        const double dw_q = std::ldexp(cfg.force_dw_q16, -16);
        const double ed = e.dw * f_ref_q22 - (fm[0] - fm[1]) * kQ22;
        const double dref = started_pid ? std::fabs(double(f_ref_q22) - f_ref_prev) : 0.0;
        const double bde = 2.0 * berr + std::fabs(dw_q - e.dw) * dref +
                           (cfg.force_dw_q16 == 65536 ? 0.0 : 1.0);
        f_ref_prev = f_ref_q22;
        started_pid = true;
        const ref::pid_ref::out po =
            pid.step(err, berr, ed, bde, lo * kQ22, hi * kQ22,
                     std::max(b_hi, b_lo) * kQ22);
        ambiguous += po.ambiguous ? 1U : 0U;
        const double u = po.u * kL22;
        const double bu = po.bu * kL22;
        t_pdiff.add(std::fabs(tlm.p_diff_q22 * kL22 - u), bu, n);

        // ---- 7. split (eq. 6.2) + P_as, clamp to [0, ceiling]; in mode 2
        // the ceiling is max(Pmax + P_ao, P_as) (max is 1-Lipschitz in the
        // max norm: bound max(bPmax + bP_ao, bP_as)); the clamp is
        // 1-Lipschitz in the value and in the limit.
        const double pw_raw[2] = {softsat(u, e.a) + p_as, softsat(-u, e.a) + p_as};
        const double b_raw_w[2] = {softsat_bound(u, bu, e, q) + b_as,
                                   softsat_bound(-u, bu, e, q) + b_as};
        for (int ch = 0; ch < 2; ++ch) {
            const double b_raw = b_raw_w[ch];
            double ceil = pmax[ch], b_ceil = bpm[ch];
            if (e.ao_mode == 2) {
                ceil = std::max(pmax[ch] + p_ao, p_as);
                b_ceil = std::max(bpm[ch] + b_ao, b_as);
            }
            const double pw = std::clamp(pw_raw[ch], 0.0, ceil);
            // The ceiling (uncertain by b_ceil) matters only where it can
            // act on either side.
            const double bp = (pw_raw[ch] + b_raw < ceil - b_ceil)
                                  ? b_raw
                                  : std::max(b_raw, b_ceil);
            t_p.add(std::fabs(tlm.p_q22[ch] * kL22 - pw), bp, n);

            // ---- 8. DAC code.
            const code_ref cr = dac_ref(pw, bp, e, q);
            const long want = clamp_code(round_half_up(cr.c));
            const long lo_code = clamp_code(round_half_up(cr.c - cr.ec));
            const long hi_code = clamp_code(round_half_up(cr.c + cr.ec));
            const long got = out.dac_code[ch];
            t_code.add(std::fabs(got - cr.c), cr.ec + 0.5, n);
            if (got < lo_code || got > hi_code) {
                ++code_bad;
                first_code_bad = std::min(first_code_bad, n);
            }
            if (std::labs(got - want) > 1) {
                ++code_far;
            }
            if (got != want) {
                ++code_off1;
                if (lo_code != hi_code) {
                    ++code_boundary;
                }
            }
            if (std::labs(got - want) > std::labs(worst_code_diff)) {
                worst_code_diff = got - want;
            }
        }
        if (out.amp_enable != 1U) {
            ++trip_mismatch;
        }
    }

    void report(bool strict_codes) const
    {
        for (const tracker *t : {&t_fraw, &t_fm, &t_r, &t_pmax, &t_as, &t_ao, &t_pdiff,
                                 &t_p, &t_code}) {
            if (t->n > 0) {
                t->report(path);
            }
        }
        std::printf("  %s codes: %zu ticks x 2 wires, != round(c_ref) on %zu (all "
                    "within the bound of a boundary: %zu), worst %+ld; PID "
                    "near its cut surface %zu, R-trust shadowed %zu\n",
                    path, t_code.n / 2, code_off1, code_boundary, worst_code_diff,
                    ambiguous, shadow_trust);
        REF_CHECK(code_bad == 0,
                  "%s: %zu DAC codes outside the range implied by the bound (first "
                  "at tick %zu)",
                  path, code_bad, first_code_bad);
        if (strict_codes) {
            REF_CHECK(code_far == 0, "%s: %zu DAC codes more than 1 count off", path,
                      code_far);
            REF_CHECK(code_off1 == code_boundary,
                      "%s: %zu codes differ away from a boundary", path,
                      code_off1 - code_boundary);
        }
        REF_CHECK(trust_mismatch == 0,
                  "%s: %zu ticks with a held R in the core but none in the reference",
                  path, trust_mismatch);
        REF_CHECK(trip_mismatch == 0, "%s: %zu supervisor/enable mismatches", path,
                  trip_mismatch);
    }
};

// ---- synthetic bed --------------------------------------------------------
struct bed {
    double x[2] = {0.0, 0.0}; // thermal states (W-equivalent)
    double t_th = 0.7579, k_f = 1.7, f0 = 0.15;
    std::mt19937 rng{31337U};
    std::normal_distribution<double> noise{0.0, 0.005};
    std::normal_distribution<double> vnoise{0.0, 1.0};

    double resistance(int ch, double t) const
    {
        return 81.4 + 12.6 * std::exp(-x[ch] / 1.0) + 1.5 * std::sin(2 * kPi * 0.37 * t + ch);
    }
    double force(int ch, double t) const
    {
        double f = f0 + k_f * x[ch] + 0.05 * std::sin(2 * kPi * 0.8 * t + 2.0 * ch);
        if (ch == 0 && t >= 2.9 && t < 3.2) {
            f += 2.0 * (0.5 - 0.5 * std::cos(2 * kPi * (t - 2.9) / 0.3)); // overload bump
        }
        if (ch == 0 && t >= 3.35) {
            f = 9.5; // final overload: supervisor trip
        }
        return std::max(0.0, f);
    }
};

int32_t f_ref_at(double t)
{
    double f = 0.0;
    if (t < 0.3) {
        f = 0.0;
    } else if (t < 1.0) {
        f = 2.5;
    } else if (t < 1.7) {
        f = -2.5;
    } else if (t < 2.7) {
        f = 2.5 * std::sin(2 * kPi * 2.0 * (t - 1.7));
    } else {
        f = 1.0;
    }
    return static_cast<int32_t>(std::lround(f * kQ22));
}

// One closed run of the synthetic bed; returns the tick of the trip (0 if
// none).
std::size_t run(const ctl_params_t &prm, const char *label)
{
    std::printf("%s\n", label);
    ctl_cfg_t cfg;
    int bad = -1;
    REF_CHECK(ctl_config_compile(&prm, &cfg, &bad) == PRM_OK, "bad key %d", bad);
    const exact_params ep = read_params(prm);
    const quant_errors qe = read_quant(cfg, ep);
    REF_CHECK(ep.ao_mode == 2 && ep.as_on, "ao mode %d, antislack %d", ep.ao_mode,
              ep.as_on ? 1 : 0);

    ref_ctl ra("A", true, ep, qe, cfg);
    ref_ctl rb("B", false, ep, qe, cfg);

    ctl_state_t s;
    ctl_init(&s);
    bed b;
    uint16_t code[2] = {0U, 0U};
    const double ts = 1.0 / ep.rate;
    const std::size_t n_ticks = static_cast<std::size_t>(3.5 * ep.rate);
    std::size_t n_as = 0, n_ao = 0, n_rapid = 0, n_sat = 0, trip_tick = 0;
    double pmax_min = 1e9, pmax_max = 0.0, p_max_seen = 0.0;
    for (std::size_t n = 0; n < n_ticks; ++n) {
        const double t = n * ts;
        ctl_raw_t raw{};
        for (int ch = 0; ch < 2; ++ch) {
            const double lc = ep.lc_off[ch] + (b.force(ch, t) + b.noise(b.rng)) / ep.lc_gain[ch];
            raw.lc_code[ch] = static_cast<uint16_t>(std::clamp(std::lround(lc), 0L, 65535L));
            const double i = code[ch] * ep.fs / 4095.0; // flowing now
            const double vc = i * b.resistance(ch, t) / ep.v_gain[ch] + b.vnoise(b.rng);
            raw.v_code[ch] = static_cast<uint16_t>(std::clamp(std::lround(vc), 0L, 65535L));
        }
        raw.enc_count = 0;
        ctl_cmd_t cmd{};
        cmd.mode = static_cast<uint8_t>(CTL_MODE_DIFF);
        cmd.ref_q22 = f_ref_at(t);
        ctl_out_t out;
        tlm_snapshot_t tlm;
        ctl_step(&s, &cfg, &cmd, &raw, &out, &tlm);
        ra.step(n, raw, cmd.ref_q22, code, tlm, out, cfg, s.fault);
        rb.step(n, raw, cmd.ref_q22, code, tlm, out, cfg, s.fault);
        // Coverage of the interesting regimes.
        n_as += (tlm.limits & CTL_LIM_ANTISLACK) ? 1U : 0U;
        n_ao += (tlm.limits & CTL_LIM_ANTIOVERLOAD) ? 1U : 0U;
        n_sat += (tlm.limits & CTL_LIM_PID_SAT) ? 1U : 0U;
        if (s.fault == 0U) {
            n_rapid += (tlm.pmax_q22[0] > cfg.rapid.plo_q22 &&
                        tlm.pmax_q22[0] < cfg.rapid.phi_q22)
                           ? 1U
                           : 0U;
            pmax_min = std::min(pmax_min, tlm.pmax_q22[0] * kL22);
            pmax_max = std::max(pmax_max, tlm.pmax_q22[0] * kL22);
            p_max_seen = std::max({p_max_seen, tlm.p_q22[0] * kL22, tlm.p_q22[1] * kL22});
        } else if (trip_tick == 0) {
            trip_tick = n;
        }
        // The bed: the power that flows this tick is the new code's.
        for (int ch = 0; ch < 2; ++ch) {
            code[ch] = out.dac_code[ch];
            const double i = code[ch] * ep.fs / 4095.0;
            const double p = i * i * b.resistance(ch, t);
            b.x[ch] += (p - b.x[ch]) * (1.0 - std::exp(-ts / b.t_th));
        }
    }
    std::printf("  coverage: antislack %zu ticks, antioverload %zu, PID at a limit %zu, "
                "Pmax_L on the ramp %zu (range %.2f..%.2f W), max wire power %.2f W, "
                "trip at tick %zu\n",
                n_as, n_ao, n_sat, n_rapid, pmax_min, pmax_max, p_max_seen, trip_tick);
    REF_CHECK(n_as > 100 && n_ao > 100 && n_sat > 100 && n_rapid > 100,
              "stimulus does not exercise every regime");
    ra.report(false);
    rb.report(true);
    return trip_tick;
}

} // namespace

int main()
{
    ctl_params_t prm;
    ctl_params_defaults(&prm);
    // The bed pulls 9.5 N on the left cell from t = 3.35 s (tick 16750):
    // thesis B.2 and docs/safety.md (S7; fault 1, overforce: unfiltered
    // load-cell force >= 9 N) require the software overload trip to be
    // reachable. With the default calibration the load-cell ADC
    // clips at (65535 - 32768) * 2.74658e-4 = 8.99972 N, so the trip must
    // come from the clipped reading.
    const std::size_t trip_default = run(prm, "default parameters");
    REF_CHECK(trip_default == 16750,
              "9.5 N load (ADC clipped at code 65535 = 8.99972 N) did not trip the "
              "9 N overload supervisor (trip tick %zu, expected 16750)",
              trip_default);
    // The same run with the trip threshold inside the ADC range, so that the
    // trip itself (heaters off, codes 0, amp disabled) is compared too.
    REF_CHECK(ctl_params_set(&prm, "sup.fover", 8.0f) == PRM_OK, "set sup.fover");
    const std::size_t trip_8 = run(prm, "sup.fover = 8 N");
    REF_CHECK(trip_8 == 16750, "trip at tick %zu, expected 16750", trip_8);
    // Derivative set-point weight (2-DOF PID) off its default of 1.
    ctl_params_defaults(&prm);
    REF_CHECK(ctl_params_set(&prm, "force.dw", 0.3f) == PRM_OK, "set force.dw");
    (void)run(prm, "force.dw = 0.3");
    return ref::summary();
}
