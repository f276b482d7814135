"""Zero-phase post-conditioning filter for measured force signals.

The thesis (Teh, sections 5.1.3, 6.x, 7.x) post-conditions all experimental
force data offline with a fourth-order, zero-phase, digital low-pass
Butterworth filter with cut-off 200 rad/s.  This module reproduces that with
numpy only (no scipy):

* ``butterworth_lowpass_sos`` designs the digital filter: the analogue
  Butterworth prototype at the pre-warped cut-off, mapped to the z-plane
  with the bilinear transform, one second-order section per conjugate pole
  pair (plus a first-order section when the order is odd).  Pre-warping
  puts the digital -3 dB point exactly at ``wc_rad_s`` for any sample rate.
* ``zero_phase_lowpass`` runs that filter forward and then backward over
  the signal, so the phase cancels and the magnitude is squared: the pair
  is -6 dB at the cut-off (each pass -3 dB) and has unit DC gain.  The
  signal is extended at both ends by an odd (point-symmetric) reflection,
  and each pass starts in the steady state for its first sample, so edges
  see neither a start-up transient nor a step.

Section rows are ``[b0, b1, b2, 1, a1, a2]`` for
H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
"""

import math

import numpy as np

__all__ = [
    "butterworth_lowpass_sos",
    "sos_frequency_response",
    "sos_filter",
    "zero_phase_lowpass",
    "default_padlen",
]


def _check_design_args(fs_hz, wc_rad_s, order):
    fs_hz = float(fs_hz)
    wc_rad_s = float(wc_rad_s)
    if not math.isfinite(fs_hz) or fs_hz <= 0.0:
        raise ValueError("sample rate must be a positive finite number, got %r" % fs_hz)
    if not math.isfinite(wc_rad_s) or wc_rad_s <= 0.0:
        raise ValueError("cut-off must be a positive finite number, got %r" % wc_rad_s)
    nyquist_rad_s = math.pi * fs_hz
    if wc_rad_s >= nyquist_rad_s:
        raise ValueError(
            "cut-off %.6g rad/s is not below the Nyquist frequency %.6g rad/s "
            "(sample rate %.6g Hz)" % (wc_rad_s, nyquist_rad_s, fs_hz))
    if int(order) != order or order < 1:
        raise ValueError("order must be a positive integer, got %r" % (order,))
    return fs_hz, wc_rad_s, int(order)


def butterworth_lowpass_sos(fs_hz, wc_rad_s=200.0, order=4):
    """Digital Butterworth low-pass as second-order sections.

    Returns an array of shape (ceil(order/2), 6).  Each section has unit DC
    gain, so the cascade has unit DC gain as well.
    """
    fs_hz, wc_rad_s, order = _check_design_args(fs_hz, wc_rad_s, order)
    k = 2.0 * fs_hz                                  # bilinear: s = k (z-1)/(z+1)
    wa = k * math.tan(wc_rad_s / (2.0 * fs_hz))       # pre-warped analogue cut-off
    sections = []
    # Conjugate pole pairs of the analogue prototype lie at
    # wa * exp(j (pi/2 + theta)), theta = pi (2m+1) / (2 order); each pair
    # gives the analogue section wa^2 / (s^2 + 2 sin(theta) wa s + wa^2).
    for m in range(order // 2):
        c = 2.0 * math.sin(math.pi * (2 * m + 1) / (2.0 * order))
        a0 = k * k + c * wa * k + wa * wa
        a1 = 2.0 * (wa * wa - k * k)
        a2 = k * k - c * wa * k + wa * wa
        g = wa * wa
        sections.append([g / a0, 2.0 * g / a0, g / a0, 1.0, a1 / a0, a2 / a0])
    if order % 2:
        # Real pole at -wa: wa / (s + wa).
        a0 = k + wa
        sections.append([wa / a0, wa / a0, 0.0, 1.0, (wa - k) / a0, 0.0])
    return np.array(sections, dtype=float)


def sos_frequency_response(sos, w_rad_s, fs_hz):
    """Complex response of the section cascade at angular frequencies w (rad/s)."""
    w = np.asarray(w_rad_s, dtype=float)
    zinv = np.exp(-1j * w / float(fs_hz))
    h = np.ones_like(zinv)
    for b0, b1, b2, a0, a1, a2 in np.asarray(sos, dtype=float):
        num = b0 + b1 * zinv + b2 * zinv * zinv
        den = a0 + a1 * zinv + a2 * zinv * zinv
        h = h * num / den
    return h


def sos_filter(sos, x, initial=None):
    """Run the cascade causally over 1-D x (transposed direct form II).

    If ``initial`` is given, every section starts in the steady state it
    would have after an infinitely long constant input equal to ``initial``;
    otherwise all states start at zero.
    """
    y = [float(v) for v in np.asarray(x, dtype=float).ravel()]
    level = None if initial is None else float(initial)
    for b0, b1, b2, a0, a1, a2 in np.asarray(sos, dtype=float):
        if a0 != 1.0:
            b0, b1, b2, a1, a2 = b0 / a0, b1 / a0, b2 / a0, a1 / a0, a2 / a0
        if level is None:
            z1 = z2 = 0.0
        else:
            dc = (b0 + b1 + b2) / (1.0 + a1 + a2)
            out = dc * level
            z2 = b2 * level - a2 * out
            z1 = b1 * level - a1 * out + z2
            level = out
        for i, xi in enumerate(y):
            yi = b0 * xi + z1
            z1 = b1 * xi - a1 * yi + z2
            z2 = b2 * xi - a2 * yi
            y[i] = yi
    return np.array(y, dtype=float)


def default_padlen(n, fs_hz, wc_rad_s):
    """Samples of odd reflection added at each end before filtering.

    Thirty time constants 1/wc, at least 15 samples, never more than n-1.
    The slowest pole pair of a 4th-order Butterworth decays as
    exp(-sin(pi/8) wc t), so after 30/wc a start-up mismatch (e.g. the lag
    of a ramp, which the constant-level initial state does not model) is
    down by about 1e-5; for a 10 N/s ramp at the edge that is < 1 uN.
    """
    want = max(15, int(math.ceil(30.0 * float(fs_hz) / float(wc_rad_s))))
    return max(0, min(int(n) - 1, want))


def zero_phase_lowpass(x, fs_hz, wc_rad_s=200.0, order=4):
    """Forward-backward Butterworth low-pass of the 1-D signal x.

    x        samples taken at the uniform rate fs_hz
    fs_hz    sample rate in Hz
    wc_rad_s cut-off of each pass in rad/s (-3 dB per pass, -6 dB overall)
    order    Butterworth order of each pass

    Returns a float array with the same length as x.  Zero phase, unit DC
    gain, magnitude |H(jw)|^2 of the single pass.
    """
    sos = butterworth_lowpass_sos(fs_hz, wc_rad_s, order)
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError("zero_phase_lowpass expects a 1-D signal, got shape %r" % (x.shape,))
    n = x.size
    if n == 0:
        return x.copy()
    if n == 1:
        return x.copy()
    if not np.all(np.isfinite(x)):
        raise ValueError("signal contains NaN or infinite samples")
    pad = default_padlen(n, fs_hz, wc_rad_s)
    if pad > 0:
        head = 2.0 * x[0] - x[pad:0:-1]
        tail = 2.0 * x[-1] - x[-2:-pad - 2:-1]
        ext = np.concatenate([head, x, tail])
    else:
        ext = x
    fwd = sos_filter(sos, ext, initial=ext[0])
    bwd = sos_filter(sos, fwd[::-1], initial=fwd[-1])[::-1]
    if pad > 0:
        bwd = bwd[pad:pad + n]
    return np.ascontiguousarray(bwd)
