#!/usr/bin/env python3
"""System identification from a recorded smadrive run (thesis ch. 4 and 7.1).

    sma_sysid.py RUN.csv [--kind power|strain] [--scn FILE.scn | --freqs LIST]
                 [--settle S] [--poles N] [--g K T] [--antialias] [--resonance]
                 [--rate HZ] [--wc RAD_S] [--rnom OHM] [-o PREFIX] [--quiet]

power  (fig. 4.12): mode openloop, the left wire driven with a + b sin(wt) W
        at spot frequencies, pulley locked.  Input: the delivered power
        i_l_a^2 * Rnom (p_l_w if no current column); output: the measured force
        fm_l_n with the known sensor chain removed.  Fits G(s) = K/(T s + 1)
        (--poles N: K / prod(T_i s + 1)) and prints `K=<k> N/W T=<t> s`.
strain (fig. 7.1): mode single holding a constant tension while the slide
        moves the wire sinusoidally.  Input: slide_mm (converted to m);
        output: the controller's heating power.  The residual force is
        accounted for through F = G (P + D) (eq. 7.5): the power the wire
        needs to hold its tension is H X = P - F / G, with G from --g
        (default: eq. 4.15).  Fits H(s) = -K e^{-sL} (T1 s + 1)/(T2 s + 1)
        (eq. 7.3) and prints `K=<k> W/m L=<l> s T1=<t1> s T2=<t2> s`.

Per spot frequency the settling part is dropped and input and output are
fitted by linear least squares with a + b sin wt + c cos wt + drift
(eq. 4.1-4.8, batch form; the drift terms absorb what is left of the
transient).  The Bode data (CSV) and a Bode plot (PNG) are written next to
PREFIX.  The model fit is Levenberg-Marquardt on the complex log-ratio
(log magnitude and phase), weighted by each point's standard error; 95 %
confidence intervals come from the Jacobian and the residual variance.
A power run also gets a PID starting point from the limit of stability
(Ziegler-Nichols ultimate gain with the fitted model, the 600 rad/s filter
and the one-tick delay), to be tuned on the bed.

Bad input (missing file or column, no sine, a frequency beyond the log's
sample rate, too few cycles) prints one line and exits with status 2.
Runs on Debian's /usr/bin/python3 with numpy and matplotlib (Agg).
"""

import argparse
import math
import os
import re
import sys

import numpy as np

# ---------------------------------------------------------------------------
# Facts (thesis, docs/plant.md) and design rules
# ---------------------------------------------------------------------------
RATE_HZ = 5000.0          # control tick rate (README.md, docs/plant.md; ctl.rate_hz default)
WC_RAD_S = 600.0          # force filter cut-off, eq. B.4 (filter.wc default)
RNOM_OHM = 90.0           # P = I^2 Rnom (4.2.2, drive.rnom default)
G_THESIS = (1.7, 0.7579)  # eq. 4.15
H_THESIS = (260.0, 0.008, 1.9894, 0.0159)  # eq. 7.3: K, L, T1, T2
# Load-cell ADC step: 16 bits over +-9 N (docs/plant.md, sensor.lc_range 9 N).
LSB_N = 18.0 / 65536.0
# Load-cell resonance, eq. B.1: wn = 1760 rad/s, zeta = 0.04.
RES_WN, RES_ZETA = 1760.0, 0.04
# Anti-alias RC pair, eq. B.2: R1 10k, R2 11.2k, C1 = C2 = 33.6 nF.
AA_R1, AA_R2, AA_C1, AA_C2 = 10e3, 11.2e3, 33.6e-9, 33.6e-9

# Least samples per cycle at the top frequency: the sin/cos fit needs more
# than 2 (Nyquist); 4 keeps sin and cos columns well conditioned
# (their Gram matrix is diagonal for >= 3 equally spaced samples per cycle,
# 4 leaves margin for the drift columns).
MIN_SAMPLES_PER_CYCLE = 4.0
# Least whole cycles kept per spot frequency after settling: two cycles
# make the sine fit independent of the drift columns to first order.
MIN_CYCLES = 2.0
# Settling: G's pole (T = 0.7579 s, eq. 4.15) leaves e^{-4/0.7579} = 0.5 %
# of the previous segment's state mismatch after 4 s; the drift terms take
# most of the rest.  At least one cycle as well.
SETTLE_S = 4.0


def settle_time(f_hz):
    """Seconds discarded at the start of a spot frequency (design rule)."""
    return max(SETTLE_S, 1.0 / f_hz)


def record_time(f_hz, min_s=3.0):
    """Seconds kept for the fit: whole cycles, >= 2 cycles and >= min_s."""
    n = max(MIN_CYCLES, math.ceil(min_s * f_hz))
    return n / f_hz


class SysidError(Exception):
    """Bad input: reported as one line, exit status 2."""


# ---------------------------------------------------------------------------
# Input
# ---------------------------------------------------------------------------
def load_csv(path, cols):
    """Columns `cols` of a host_sim CSV as a dict of float arrays."""
    if not os.path.isfile(path):
        raise SysidError("%s: no such file" % path)
    with open(path, "r", encoding="ascii", errors="replace") as fh:
        header = fh.readline().strip().split(",")
    if header == [""]:
        raise SysidError("%s: empty file, no CSV header" % path)
    missing = [c for c in cols if c not in header]
    if missing:
        raise SysidError("%s: missing column(s) %s" % (path, ", ".join(missing)))
    idx = [header.index(c) for c in cols]
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, usecols=idx, ndmin=2)
    except ValueError as e:
        raise SysidError("%s: unreadable CSV (%s)" % (path, str(e).splitlines()[0]))
    if data.shape[0] < 10:
        raise SysidError("%s: only %d data rows" % (path, data.shape[0]))
    return {c: data[:, k] for k, c in enumerate(cols)}


def csv_header(path):
    if not os.path.isfile(path):
        raise SysidError("%s: no such file" % path)
    with open(path, "r", encoding="ascii", errors="replace") as fh:
        return fh.readline().strip().split(",")


def parse_scn(path):
    """The parts of a .scn file sysid needs: mode, duration, and the `ref`
    and `slide` segments as (t0, shape, args)."""
    if not os.path.isfile(path):
        raise SysidError("%s: no such file" % path)
    out = {"mode": None, "duration": None, "ref": [], "slide": [], "set": {}}
    with open(path, "r", encoding="ascii", errors="replace") as fh:
        for line in fh:
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            w = line.split()
            if w[0] in ("ref", "slide") and len(w) >= 3:
                try:
                    out[w[0]].append((float(w[1]), w[2], [float(a) for a in w[3:]]))
                except ValueError:
                    raise SysidError("%s: bad segment line '%s'" % (path, line))
            elif w[0] == "set" and "=" in line:
                k, v = line[3:].split("=", 1)
                out["set"][k.strip()] = v.strip()
            elif "=" in line:
                k, v = [s.strip() for s in line.split("=", 1)]
                if k == "mode":
                    out["mode"] = v
                elif k == "duration":
                    out["duration"] = float(v)
    if out["duration"] is None:
        raise SysidError("%s: no duration line" % path)
    return out


def windows_from_scn(scn, signal, settle=None):
    """Analysis windows (f, t_begin, t_end) of every sine segment of `signal`
    ('ref' or 'slide'): the segment less its settling part."""
    segs = scn[signal]
    wins = []
    for i, (t0, shape, args) in enumerate(segs):
        if shape != "sine" or len(args) < 3 or args[1] == 0.0 or args[2] <= 0.0:
            continue
        t1 = segs[i + 1][0] if i + 1 < len(segs) else scn["duration"]
        f = args[2]
        ts = settle_time(f) if settle is None else settle
        wins.append((f, t0 + ts, t1))
    return wins


def windows_from_signal(t, x, freqs=None, settle=None):
    """Analysis windows found in the input signal itself.  Upward crossings
    of its median give the periods; consecutive periods equal within 3 %
    make one spot frequency (f = cycles / time over the group).  Segments
    are whole cycles that start at phase 0 (make_sweep.py), so a segment
    begins where the previous group's last crossing is (the first at the
    log's start).  With `freqs` the segments found must match the list."""
    xm = x - np.median(x)
    amp = np.max(np.abs(xm)) if xm.size else 0.0
    if not (amp > 0.0):
        return []
    # Hysteresis well below the smallest amplitude of a sweep (the slide's
    # 100:1 schedule of 7.1.1) and above the DAC's power step.
    h = 1e-3 * amp
    below = np.flatnonzero(xm < -h)
    above = np.flatnonzero(xm > h)
    ups = []
    i = 0
    while True:
        k = np.searchsorted(below, i)
        if k >= below.size:
            break
        jb = below[k]
        k2 = np.searchsorted(above, jb)
        if k2 >= above.size:
            break
        ja = above[k2]
        # last sample at or below zero before ja
        j = ja
        while j > jb and xm[j - 1] > 0.0:
            j -= 1
        a0, a1 = xm[j - 1], xm[j]
        ups.append(t[j - 1] + (t[j] - t[j - 1]) * (-a0 / (a1 - a0)))
        i = ja
    ups = np.asarray(ups)
    if ups.size < 3:
        return []
    per = np.diff(ups)
    groups = []
    start = 0
    for k in range(1, per.size + 1):
        if k == per.size or abs(per[k] - per[start]) > 0.03 * per[start]:
            groups.append((start, k))
            start = k
    found = []
    prev_end = float(t[0])
    for ga, gb in groups:
        if gb - ga < 2:
            continue   # a lone interval straddling two segments
        f = (gb - ga) / (ups[gb] - ups[ga])
        seg_start = prev_end if not found else found[-1][2]
        # a segment starts at phase 0 on an up-crossing, or at the log start
        if ups[ga] - seg_start > 1.5 / f:
            seg_start = ups[ga]
        found.append([f, seg_start, float(ups[gb])])
    if freqs is not None:
        if len(freqs) != len(found):
            raise SysidError("--freqs lists %d frequencies but the log shows %d sine segments"
                             % (len(freqs), len(found)))
        for w, f in zip(found, freqs):
            if abs(w[0] - f) > 0.02 * f:
                raise SysidError("--freqs: %g Hz listed but the log's segment at %.3f s is %.4g Hz"
                                 % (f, w[1], w[0]))
            w[0] = f
    out = []
    for f, ts0, te in found:
        ts = settle_time(f) if settle is None else settle
        out.append((f, ts0 + ts, te))
    return out


# ---------------------------------------------------------------------------
# Sine fit (eq. 4.1-4.8, batch least squares)
# ---------------------------------------------------------------------------
def fit_sine(t, y, f, drift=2):
    """y ~ c0 + bs sin(wt) + bc cos(wt) + sum d_k tau^k.  Returns the phasor
    bs + j bc (y = |Y| sin(wt + arg Y)), its standard error (per component),
    and the mean c0."""
    w = 2.0 * math.pi * f
    tau = (t - t.mean()) / max(t.max() - t.min(), 1e-12)
    cols = [np.sin(w * t), np.cos(w * t), np.ones_like(t)]
    for k in range(1, drift + 1):
        cols.append(tau ** k)
    A = np.column_stack(cols)
    coef, _, rank, _ = np.linalg.lstsq(A, y, rcond=None)
    res = y - A @ coef
    dof = max(len(y) - A.shape[1], 1)
    s2 = float(res @ res) / dof
    cov = s2 * np.linalg.pinv(A.T @ A)
    se = math.sqrt(max(cov[0, 0] + cov[1, 1], 0.0) / 2.0)
    return complex(coef[0], coef[1]), se, float(coef[2])


# ---------------------------------------------------------------------------
# Known sensor chain (appendix B) and actuator hold
# ---------------------------------------------------------------------------
def butter4_discrete(w, rate=RATE_HZ, wc=WC_RAD_S):
    """Frequency response of the firmware's force filter: eq. B.4 as two
    biquads, each the pre-warped bilinear transform at wc
    (firmware/core/ctl_filter.c), evaluated at z = e^{jw/rate}."""
    z = np.exp(1j * np.asarray(w, float) / rate)
    k = math.tan(wc / (2.0 * rate))
    h = np.ones_like(z)
    for theta in (math.pi / 8.0, 3.0 * math.pi / 8.0):
        q = 1.0 / (2.0 * math.cos(theta))
        norm = 1.0 / (1.0 + k / q + k * k)
        a1 = 2.0 * (k * k - 1.0) * norm
        a2 = (1.0 - k / q + k * k) * norm
        g = (1.0 + a1 + a2) / 4.0
        h = h * g * (1.0 + 2.0 / z + 1.0 / z ** 2) / (1.0 + a1 / z + a2 / z ** 2)
    return h


def antialias(w):
    """Eq. B.2, the analog RC pair."""
    s = 1j * np.asarray(w, float)
    return 1.0 / (AA_R1 * AA_R2 * AA_C1 * AA_C2 * s ** 2 +
                  (AA_R1 * AA_C1 + AA_R2 * AA_C2 + AA_R1 * AA_C2) * s + 1.0)


def resonance(w):
    """Eq. B.1, the load cell's 280 Hz mode."""
    s = 1j * np.asarray(w, float)
    return RES_WN ** 2 / (s ** 2 + 2.0 * RES_ZETA * RES_WN * s + RES_WN ** 2)


def zoh(w, rate=RATE_HZ):
    """A sampled input held for one tick (DAC, slide set-point) reaches the
    plant as a staircase: e^{-jw dt/2} sinc(w dt/2) relative to the samples."""
    x = np.asarray(w, float) / (2.0 * rate)
    return np.exp(-1j * x) * np.sinc(x / math.pi)


def force_chain(w, rate=RATE_HZ, wc=WC_RAD_S, aa=False, res=False, filtered=True):
    h = butter4_discrete(w, rate, wc) if filtered else np.ones(np.shape(w), complex)
    if aa:
        h = h * antialias(w)
    if res:
        h = h * resonance(w)
    return h


# ---------------------------------------------------------------------------
# Models and the Levenberg-Marquardt fit
# ---------------------------------------------------------------------------
def g_model(p, w):
    """G(s) = K / prod_i (T_i s + 1); p = [K, T1, T2, ...]."""
    s = 1j * np.asarray(w, float)
    h = p[0] * np.ones_like(s)
    for T in p[1:]:
        h = h / (T * s + 1.0)
    return h


def h_model(p, w):
    """H(s) = -K e^{-sL} (T1 s + 1)/(T2 s + 1), eq. 7.3; p = [K, L, T1, T2]."""
    s = 1j * np.asarray(w, float)
    K, L, T1, T2 = p
    return -K * np.exp(-s * L) * (T1 * s + 1.0) / (T2 * s + 1.0)


def _residual(model, p, w, hm, sig):
    r = np.log(model(p, w) / hm)   # log-magnitude error + j phase error
    return np.concatenate([r.real / sig, r.imag / sig])


def t_quantile_975(dof):
    """Student-t 97.5 % point (Abramowitz & Stegun 26.7.5 expansion about
    the normal quantile; error < 1e-3 for dof >= 3)."""
    z = 1.959963984540054
    v = float(dof)
    g1 = (z ** 3 + z) / 4.0
    g2 = (5 * z ** 5 + 16 * z ** 3 + 3 * z) / 96.0
    g3 = (3 * z ** 7 + 19 * z ** 5 + 17 * z ** 3 - 15 * z) / 384.0
    g4 = (79 * z ** 9 + 776 * z ** 7 + 1482 * z ** 5 - 1920 * z ** 3 - 945 * z) / 92160.0
    return z + g1 / v + g2 / v ** 2 + g3 / v ** 3 + g4 / v ** 4


def lm_fit(model, p0, w, hm, sig, max_iter=200):
    """Levenberg-Marquardt on the weighted complex log-ratio.  Returns
    (p, ci95, cov, rms) with cov = s^2 (J^T J)^-1, s^2 = RSS / (m - n)."""
    p = np.asarray(p0, float).copy()
    n = p.size
    lam = 1e-3

    def jac(p):
        J = np.empty((2 * len(w), n))
        for k in range(n):
            hstep = 1e-6 * max(abs(p[k]), 1e-6)
            pp, pm = p.copy(), p.copy()
            pp[k] += hstep
            pm[k] -= hstep
            J[:, k] = (_residual(model, pp, w, hm, sig) - _residual(model, pm, w, hm, sig)) / (2 * hstep)
        return J

    r = _residual(model, p, w, hm, sig)
    cost = float(r @ r)
    for _ in range(max_iter):
        J = jac(p)
        A = J.T @ J
        g = J.T @ r
        improved = False
        for _ in range(30):
            step = np.linalg.solve(A + lam * np.diag(np.diag(A) + 1e-30), -g)
            pn = p + step
            rn = _residual(model, pn, w, hm, sig)
            cn = float(rn @ rn)
            if np.all(np.isfinite(rn)) and cn < cost:
                p, r, lam = pn, rn, max(lam / 10.0, 1e-12)
                improved = True
                done = abs(cost - cn) <= 1e-14 * max(cost, 1e-300) or \
                    np.all(np.abs(step) <= 1e-10 * np.maximum(np.abs(p), 1e-12))
                cost = cn
                break
            lam *= 10.0
        if not improved or done:
            break
    J = jac(p)
    m = r.size
    dof = max(m - n, 1)
    s2 = cost / dof
    cov = s2 * np.linalg.pinv(J.T @ J)
    ci = t_quantile_975(dof) * np.sqrt(np.maximum(np.diag(cov), 0.0))
    return p, ci, cov, math.sqrt(cost / m)


# ---------------------------------------------------------------------------
# PID starting point from the limit of stability
# ---------------------------------------------------------------------------
def pid_from_model(gp, rate=RATE_HZ, wc=WC_RAD_S):
    """Ultimate gain of the loop Kp * G(s) * filter * one-tick delay (the
    force sampled at tick k sets the power that acts from tick k; the plant
    answers at tick k+1, e^{-jw/rate}): the frequency wu where the phase is
    -180 deg and Ku = 1/|L(jwu)|.  Ziegler-Nichols PID (classic table):
    Kp = 0.6 Ku, Ti = Pu/2, Td = Pu/8, Pu = 2 pi / wu."""
    w = np.logspace(0, math.log10(math.pi * rate * 0.999), 20000)
    loop = g_model(gp, w) * butter4_discrete(w, rate, wc) * np.exp(-1j * w / rate)
    ph = np.unwrap(np.angle(loop))
    k = int(np.argmax(ph <= -math.pi))
    if ph[k] > -math.pi:
        return None
    # interpolate the crossing
    f = (-math.pi - ph[k - 1]) / (ph[k] - ph[k - 1])
    wu = w[k - 1] + f * (w[k] - w[k - 1])
    lu = abs(g_model(gp, [wu]) * butter4_discrete([wu], rate, wc))[0]
    ku = 1.0 / lu
    pu = 2.0 * math.pi / wu
    return {"wu": wu, "ku": ku, "pu": pu, "kp": 0.6 * ku, "ti": pu / 2.0, "td": pu / 8.0}


# ---------------------------------------------------------------------------
# Analysis
# ---------------------------------------------------------------------------
def _windows(args, t, x_in, signal):
    if args.scn:
        wins = windows_from_scn(parse_scn(args.scn), signal, args.settle)
        if args.freqs:
            fl = [w[0] for w in wins]
            if len(fl) != len(args.freqs) or any(abs(a - b) > 1e-9 * b for a, b in zip(fl, args.freqs)):
                raise SysidError("--freqs does not match the sine segments of %s" % args.scn)
    else:
        wins = windows_from_signal(t, x_in, args.freqs, args.settle)
    if not wins:
        raise SysidError("no sine found in the input (%s): nothing to identify" % signal)
    return wins


def analyse(csv_path, kind=None, scn=None, freqs=None, settle=None, poles=1,
            g=G_THESIS, aa=False, res=False, rate=RATE_HZ, wc=WC_RAD_S, rnom=RNOM_OHM,
            drift=2, force_col="fm_l_n", weighted=True, lsb=LSB_N, in_lsb=0.0):
    """Bode data and model fit from one run.  Returns a dict (see main).
    lsb: the force's quantum (the load-cell ADC step in a host_sim CSV, the
    telemetry's scale in a log decoded from CAN); in_lsb: the input's
    quantum, A when the power comes from a current column, else W (0 for a
    host_sim CSV: its current is the DAC's, exactly what the plant got)."""
    class A:  # argparse-like holder for _windows
        pass
    a = A()
    a.scn, a.freqs, a.settle = scn, freqs, settle
    header = csv_header(csv_path)
    if kind is None:
        d = load_csv(csv_path, ["mode"])
        kind = "power" if int(round(np.median(d["mode"]))) == 4 else "strain"
    if kind not in ("power", "strain"):
        raise SysidError("kind must be power or strain, not %s" % kind)
    need = ["t_s", force_col] + (["slide_mm", "p_l_w"] if kind == "strain" else ["p_l_w"])
    use_i = "i_l_a" in header
    if use_i:
        need.append("i_l_a")
    if "fault" in header:
        need.append("fault")
    d = load_csv(csv_path, need)
    t = d["t_s"]
    if "fault" in d and np.any(d["fault"] != 0):
        k = int(np.argmax(d["fault"] != 0))
        raise SysidError("%s: the run faulted (fault code %d at t = %.4g s): nothing to identify"
                         % (csv_path, int(d["fault"][k]), t[k]))
    dt = np.diff(t)
    if not np.all(dt > 0):
        raise SysidError("%s: t_s is not increasing" % csv_path)
    fs = 1.0 / float(np.median(dt))
    # Power actually delivered (the DAC's quantised current), else commanded.
    p_in = d["i_l_a"] ** 2 * rnom if use_i else d["p_l_w"]
    if kind == "power":
        x_in, signal = p_in, "ref"
    else:
        x_in, signal = d["slide_mm"] * 1e-3, "slide"
    wins = _windows(a, t, x_in, signal)
    filtered = force_col == "fm_l_n"
    rows = []
    for f, tb, te in wins:
        if f * MIN_SAMPLES_PER_CYCLE > fs:
            raise SysidError("%g Hz is beyond the reach of the log's %g Hz sample rate "
                             "(need >= %g samples per cycle: f <= %g Hz); log with a smaller --every"
                             % (f, fs, MIN_SAMPLES_PER_CYCLE, fs / MIN_SAMPLES_PER_CYCLE))
        sel = (t >= tb - 1e-9) & (t < te - 1e-9)
        ncyc = (te - tb) * f
        # 1 % slack: crossing times are interpolated between log samples
        if ncyc < 0.99 * MIN_CYCLES or np.count_nonzero(sel) < 8:
            raise SysidError("%g Hz: only %.2f cycles left after settling (need >= %g); "
                             "lengthen the segment or pass a shorter --settle" % (f, max(ncyc, 0.0), MIN_CYCLES))
        tt = t[sel]
        X, sx, xm = fit_sine(tt, x_in[sel], f, drift)
        if abs(X) <= 10.0 * sx or abs(X) == 0.0:
            raise SysidError("%g Hz: no sine in the input (amplitude %.3g, noise %.3g)" % (f, abs(X), sx))
        w = 2.0 * math.pi * f
        F, sf, fm = fit_sine(tt, d[force_col][sel], f, drift)
        chain = force_chain([w], rate, wc, aa, res, filtered)[0]
        Ftrue = F / chain
        sFtrue = sf / abs(chain)
        row = {"f_hz": f, "w_rad_s": w, "n_cycles": ncyc, "t_begin": tb, "t_end": te,
               "in_amp": abs(X), "in_mean": xm, "force_amp": abs(F), "force_mean": fm}
        if kind == "power":
            Hm = Ftrue / (X * zoh([w], rate)[0])
            # relative standard error of the ratio
            rel = math.hypot(sFtrue / abs(Ftrue), sx / abs(X))
        else:
            P, sp, pm = fit_sine(tt, p_in[sel], f, drift)
            gz = g_model(g, [w])[0] * zoh([w], rate)[0]
            D = P - Ftrue / gz          # power needed to hold the tension
            Hm = D / X
            sD = math.hypot(sp, sFtrue / abs(gz))
            rel = math.hypot(sD / abs(D), sx / abs(X))
            row.update({"power_amp": abs(P), "power_mean": pm})
        row["h"] = Hm
        # Resolution: without noise to dither it, the 16-bit load-cell
        # quantiser's error at the test frequency does not average out over
        # cycles; its phasor stays within about a quarter of a code
        # (measured on an ideal quantiser, tests/sysid/test_sysid.py), so a
        # point is known no better than (lsb/4)/|F| relative, F the force
        # swing at the ADC.  The floor 1e-4 stands for the Q22/Q30
        # arithmetic of the filter.
        if kind == "power":
            res_rel = (lsb / 4.0) / abs(Ftrue)
        else:
            res_rel = (lsb / 4.0) / abs(gz) / abs(D)
        # The same quarter-code bound for a quantised input (telemetry's
        # current over CAN: power step 2 I Rnom dI at the mean current).
        res_in = 0.0
        if kind == "power" and in_lsb > 0.0:
            q_p = 2.0 * math.sqrt(max(xm, 0.0) / rnom) * rnom * in_lsb if use_i else in_lsb
            res_in = (q_p / 4.0) / abs(X)
        row["stat_se"] = rel
        row["rel_se"] = math.sqrt(rel ** 2 + res_rel ** 2 + res_in ** 2 + 1e-4 ** 2)
        rows.append(row)
    if len(rows) < 3:
        raise SysidError("only %d spot frequencies: need >= 3 for a model fit" % len(rows))
    w = np.array([r["w_rad_s"] for r in rows])
    hm = np.array([r["h"] for r in rows])
    # Default: each point weighted by its standard error (statistical and
    # resolution); --unweighted counts every point alike in log magnitude
    # and phase, the classical fit to the Bode plot.
    sig = np.array([r["rel_se"] for r in rows]) if weighted else np.ones(len(rows))
    if kind == "power":
        # start: K from the lowest frequency, T from the -45 deg point
        k0 = abs(hm[0]) * math.hypot(1.0, w[0] * 0.5)
        p0 = [k0] + [0.5 / (i + 1) ** 2 for i in range(poles)]
        model, names = g_model, ["K"] + (["T"] if poles == 1 else ["T%d" % (i + 1) for i in range(poles)])
    else:
        k0 = abs(hm[0])
        p0 = [k0, 0.005, 2.0, 0.02]
        model, names = h_model, ["K", "L", "T1", "T2"]
    p, ci, cov, rms = lm_fit(model, p0, w, hm, sig)
    if kind == "power" and poles > 1:
        order = np.argsort(-p[1:]) + 1
        p[1:], ci[1:] = p[order], ci[order]
    out = {"kind": kind, "rows": rows, "params": dict(zip(names, p)),
           "ci95": dict(zip(names, ci)), "names": names, "p": p, "rms": rms,
           "fs": fs, "model": model}
    if kind == "power":
        out["pid"] = pid_from_model(p, rate, wc)
    return out


def write_bode_csv(path, res):
    model = res["model"]
    with open(path, "w") as fh:
        fh.write("f_hz,w_rad_s,mag_db,phase_deg,model_mag_db,model_phase_deg,rel_se,n_cycles,in_amp,force_amp\n")
        for r in res["rows"]:
            h = r["h"]
            hmod = model(res["p"], [r["w_rad_s"]])[0]
            fh.write("%.6g,%.6g,%.6f,%.4f,%.6f,%.4f,%.4g,%.1f,%.6g,%.6g\n" % (
                r["f_hz"], r["w_rad_s"], 20 * math.log10(abs(h)), math.degrees(_phase(h, res["kind"])),
                20 * math.log10(abs(hmod)), math.degrees(_phase(hmod, res["kind"])),
                r["rel_se"], r["n_cycles"], r["in_amp"], r["force_amp"]))


def _phase(h, kind):
    """Phase in rad; for strain->power shown between -360 and 0 deg like
    fig. 7.1 (the thesis plots more than 180 deg out of phase)."""
    ph = math.atan2(h.imag, h.real)
    if kind == "strain" and ph > 0:
        ph -= 2 * math.pi
    return ph


def plot_bode(path, res, title=None):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    rows = res["rows"]
    w = np.array([r["w_rad_s"] for r in rows])
    hm = np.array([r["h"] for r in rows])
    wf = np.logspace(math.log10(w.min() / 2), math.log10(w.max() * 2), 400)
    hf = res["model"](res["p"], wf)
    ph_m = np.degrees([_phase(h, res["kind"]) for h in hm])
    ph_f = np.degrees(np.unwrap(np.angle(hf)))
    if res["kind"] == "strain":
        ph_f = ph_f - 360.0 * np.round((ph_f[0] - ph_m[0]) / 360.0)
    fig, ax = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    ax[0].semilogx(w, 20 * np.log10(np.abs(hm)), "k-o", ms=4, label="measured (chain removed)")
    ax[0].semilogx(wf, 20 * np.log10(np.abs(hf)), "k--", label="fitted model")
    ax[1].semilogx(w, ph_m, "k-o", ms=4)
    ax[1].semilogx(wf, ph_f, "k--")
    if res["kind"] == "power":
        ax[0].set_ylabel("magnitude, dB (N/W)")
    else:
        ax[0].set_ylabel("magnitude, dB (W/m)")
    ax[1].set_ylabel("phase, deg")
    ax[1].set_xlabel("frequency, rad/s")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
    ax[0].legend(loc="best", fontsize=8)
    ax[0].set_title(title or summary_line(res))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def unit_of(res, name):
    """A model parameter's unit: K in N/W (power -> force) or W/m (strain ->
    power), the time constants and the delay in s."""
    if name == "K":
        return "N/W" if res["kind"] == "power" else "W/m"
    return "s"


def summary_line(res):
    """The headline: every parameter with its unit, e.g. `K=1.7 N/W T=0.758 s`."""
    return " ".join("%s=%.5g %s" % (n, res["params"][n], unit_of(res, n)) for n in res["names"])


def report(res):
    lines = [summary_line(res)]
    ci = "  95% CI: " + ", ".join(
        "%s %.5g +- %.3g %s" % (n, res["params"][n], res["ci95"][n], unit_of(res, n))
        for n in res["names"])
    lines.append(ci)
    lines.append("  %d spot frequencies %.3g-%.3g Hz, log rate %.4g Hz, weighted rms residual %.3g"
                 % (len(res["rows"]), res["rows"][0]["f_hz"], res["rows"][-1]["f_hz"], res["fs"], res["rms"]))
    pid = res.get("pid")
    if pid:
        lines.append("PID starting point (model -> limit of stability, Ziegler-Nichols; tune on the bed): "
                     "Kp=%.4g W/N Ti=%.4g s Td=%.4g s  (Ku=%.4g W/N at %.4g rad/s, Pu=%.4g s)"
                     % (pid["kp"], pid["ti"], pid["td"], pid["ku"], pid["wu"], pid["pu"]))
    return "\n".join(lines)


def _floats(s):
    try:
        v = [float(x) for x in re.split(r"[,\s]+", s.strip()) if x]
    except ValueError:
        raise argparse.ArgumentTypeError("expected a comma-separated list of numbers: %s" % s)
    if not v or any(not (x > 0) for x in v):
        raise argparse.ArgumentTypeError("frequencies must be positive: %s" % s)
    return v


def make_prefix_dir(prefix):
    """Create the folder of an output prefix (out/sysid -> out/)."""
    d = os.path.dirname(os.path.abspath(prefix))
    try:
        os.makedirs(d, exist_ok=True)
    except OSError as exc:
        raise SysidError("-o %s: cannot create folder %s: %s" % (prefix, d, exc.strerror))


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        sys.stderr.write("sma_sysid: error: %s\n" % message)
        sys.exit(2)


def main(argv=None):
    ap = _Parser(description=__doc__.split("\n\n")[0])
    ap.add_argument("csv")
    ap.add_argument("--kind", choices=["power", "strain"], help="default: from the mode column")
    ap.add_argument("--scn", help="scenario file that drove the run: segment times from its sine lines")
    ap.add_argument("--freqs", type=_floats, help="spot frequencies in Hz (checked against the log)")
    ap.add_argument("--settle", type=float, help="seconds discarded per frequency (default max(4 s, 1 cycle))")
    ap.add_argument("--poles", type=int, default=1, help="poles of G (power runs), default 1")
    ap.add_argument("--g", type=float, nargs=2, metavar=("K", "T"), default=list(G_THESIS),
                    help="G(s) for the strain run's residual-force term (default eq. 4.15)")
    ap.add_argument("--antialias", action="store_true", help="the run had sensor.antialias=1: remove eq. B.2")
    ap.add_argument("--resonance", action="store_true", help="the run had sensor.resonance=1: remove eq. B.1")
    ap.add_argument("--rate", type=float, default=RATE_HZ, help="control rate, Hz (ctl.rate_hz)")
    ap.add_argument("--wc", type=float, default=WC_RAD_S, help="force filter cut-off, rad/s (filter.wc)")
    ap.add_argument("--rnom", type=float, default=RNOM_OHM, help="drive.rnom, ohm")
    ap.add_argument("--force-col", default="fm_l_n", choices=["fm_l_n", "f_l_n"],
                    help="fm_l_n (measured, filter removed) or f_l_n (true force)")
    ap.add_argument("-o", "--out", help="output prefix: PREFIX_bode.csv, PREFIX_bode.png "
                    "(default: the CSV's path without .csv)")
    ap.add_argument("--unweighted", action="store_true",
                    help="uniform weights in dB and deg (default: each point by its standard error)")
    ap.add_argument("--lsb", type=float, default=LSB_N,
                    help="load-cell ADC step, N (default 18 N / 65536, sensor.lc_range 9 N)")
    ap.add_argument("--quiet", action="store_true")
    a = ap.parse_args(argv)
    if a.poles < 1 or a.poles > 3:
        sys.stderr.write("sma_sysid: error: --poles must be 1, 2 or 3\n")
        return 2
    try:
        make_prefix_dir(a.out or a.csv)
        res = analyse(a.csv, a.kind, a.scn, a.freqs, a.settle, a.poles, a.g,
                      a.antialias, a.resonance, a.rate, a.wc, a.rnom, force_col=a.force_col,
                      weighted=not a.unweighted, lsb=a.lsb)
        prefix = a.out or (a.csv[:-4] if a.csv.endswith(".csv") else a.csv)
        make_prefix_dir(prefix)
        write_bode_csv(prefix + "_bode.csv", res)
        plot_bode(prefix + "_bode.png", res)
    except SysidError as e:
        sys.stderr.write("sma_sysid: error: %s\n" % e)
        return 2
    except OSError as e:
        sys.stderr.write("sma_sysid: error: %s\n" % e)
        return 2
    try:
        print(report(res))
    except BrokenPipeError:
        return 0
    if not a.quiet:
        print("wrote %s_bode.csv, %s_bode.png" % (prefix, prefix))
    return 0


if __name__ == "__main__":
    sys.exit(main())
