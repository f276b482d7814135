"""Tests for tools/plot: the zero-phase post-filter and the sma_plot CLI.

Run from the repository root with Debian's interpreter:
    /usr/bin/python3 -m unittest discover -s tests/tools -p 'test_*.py'
"""

import csv
import math
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PLOT_DIR = os.path.join(REPO, "tools", "plot")
SCRIPT = os.path.join(PLOT_DIR, "sma_plot.py")
sys.path.insert(0, PLOT_DIR)

from postfilter import (butterworth_lowpass_sos, sos_filter,  # noqa: E402
                        sos_frequency_response, zero_phase_lowpass)

FS = 5000.0          # the thesis's dSPACE servo rate, Hz
WC = 200.0           # post-filter cut-off, rad/s
ORDER = 4


def db(x):
    return 20.0 * math.log10(x)


def sine_gain(w_rad_s, fs=FS, seconds=None):
    """Measured amplitude ratio of the forward-backward filter for a sine."""
    if seconds is None:
        # whole number of periods, at least 2 s
        period = 2.0 * math.pi / w_rad_s
        seconds = max(2.0, period * math.ceil(2.0 / period))
    n = int(round(seconds * fs))
    t = np.arange(n) / fs
    x = np.sin(w_rad_s * t)
    y = zero_phase_lowpass(x, fs, WC, ORDER)
    mid = slice(n // 4, 3 * n // 4)   # away from both edges
    # least-squares amplitude of y against sin/cos at w (robust to phase)
    basis = np.column_stack([np.sin(w_rad_s * t[mid]), np.cos(w_rad_s * t[mid])])
    coef, *_ = np.linalg.lstsq(basis, y[mid], rcond=None)
    return float(np.hypot(*coef))


class PostFilterTest(unittest.TestCase):

    def test_dc_gain_is_one(self):
        # Design: each section, and so the cascade, has unit DC gain.
        h0 = sos_frequency_response(butterworth_lowpass_sos(FS, WC, ORDER), [0.0], FS)[0]
        self.assertAlmostEqual(abs(h0), 1.0, delta=1e-9)
        # Filtering: a constant comes out unchanged everywhere, edges included.
        for fs in (FS, 1000.0, 625.0):
            x = np.full(3000, 2.75)
            y = zero_phase_lowpass(x, fs, WC, ORDER)
            self.assertEqual(y.shape, x.shape)
            self.assertLess(float(np.max(np.abs(y - 2.75))), 1e-9, "fs=%g" % fs)

    def test_minus_6_db_at_cutoff_for_the_pair(self):
        # Each pass is a Butterworth: -3.01 dB at wc, so forward-backward is
        # -6.02 dB.  Pre-warping makes this hold at any sample rate.
        for fs in (FS, 1000.0):
            single = abs(sos_frequency_response(
                butterworth_lowpass_sos(fs, WC, ORDER), [WC], fs)[0])
            self.assertAlmostEqual(db(single), -10.0 * math.log10(2.0), delta=0.01)
            pair_db = db(sine_gain(WC, fs))
            self.assertLess(abs(pair_db - (-6.0)), 0.2, "fs=%g: %.3f dB" % (fs, pair_db))

    def test_strong_attenuation_at_2000_rad_s(self):
        # Butterworth magnitude: |H(jw)|^2 = 1 / (1 + (w/wc)^(2N)).
        # w/wc = 10, N = 4: one pass is 10*log10(1 + 1e8) = 80.0 dB down, the
        # forward-backward pair 160.0 dB down.  The bilinear transform maps
        # w to 2 fs tan(w / 2 fs) >= w, so the digital filter attenuates at
        # least that much: bound -160 dB for the pair (designed response).
        bound_pair_db = -2.0 * 10.0 * math.log10(1.0 + (2000.0 / WC) ** (2 * ORDER))
        self.assertAlmostEqual(bound_pair_db, -160.0, delta=0.01)
        h = abs(sos_frequency_response(butterworth_lowpass_sos(FS, WC, ORDER), [2000.0], FS)[0])
        self.assertLessEqual(2.0 * db(h), bound_pair_db + 1e-6)
        # Measured on a sine: the same bound, with 1 dB allowance for
        # round-off (-159 dB is an amplitude of ~1e-8, far above the
        # double-precision noise floor of the filter).
        self.assertLess(db(sine_gain(2000.0)), bound_pair_db + 1.0)

    def test_passband_is_flat(self):
        # 2 Hz (12.6 rad/s), typical of the thesis's sine tests: the pair
        # loses 2 * 10*log10(1 + (12.6/200)^8) ~ 1e-9 dB.
        self.assertAlmostEqual(sine_gain(2.0 * math.pi * 2.0), 1.0, delta=1e-4)

    def test_zero_phase_peak_not_shifted(self):
        n = int(4 * FS)
        t = np.arange(n) / FS
        f = 3.0                                 # Hz, in the pass-band
        x = np.sin(2 * math.pi * f * t)
        y = zero_phase_lowpass(x, FS, WC, ORDER)
        sos = butterworth_lowpass_sos(FS, WC, ORDER)
        causal = sos_filter(sos, x)
        period = int(round(FS / f))
        checked = 0
        for k in range(2, 10):                  # peaks away from the edges
            centre = int(round((k + 0.25) * period))
            lo, hi = centre - period // 4, centre + period // 4
            px = lo + int(np.argmax(x[lo:hi]))
            py = lo + int(np.argmax(y[lo:hi]))
            pc = lo + int(np.argmax(causal[lo:hi]))
            self.assertLessEqual(abs(py - px), 1, "peak %d moved %d samples" % (k, py - px))
            # Sanity: the test can detect a shift -- a single causal pass
            # delays the peak by about its group delay (~2.6/wc = 13 ms,
            # 65 samples at 5 kHz).
            self.assertGreater(pc - px, 30)
            checked += 1
        self.assertEqual(checked, 8)

    def test_zero_phase_pulse_and_edges(self):
        # A smooth pulse keeps its centre; a straight line passes through
        # (odd reflection at the ends), so edges carry no transient.
        n = 4001
        t = np.arange(n) / FS
        pulse = np.exp(-0.5 * ((t - 0.4) / 0.02) ** 2)
        y = zero_phase_lowpass(pulse, FS, WC, ORDER)
        self.assertLessEqual(abs(int(np.argmax(y)) - int(np.argmax(pulse))), 1)
        ramp = 0.3 + 1.7 * t
        yr = zero_phase_lowpass(ramp, FS, WC, ORDER)
        self.assertLess(float(np.max(np.abs(yr - ramp))), 1e-6)

    def test_rejects_cutoff_above_nyquist(self):
        with self.assertRaises(ValueError):
            zero_phase_lowpass(np.zeros(100), 50.0, WC, ORDER)   # Nyquist 157 rad/s


# --------------------------------------------------------------------------
# CLI

COLUMNS = ["t_s", "mode", "f_ref_n", "theta_ref_deg", "f_l_n", "f_r_n",
           "fm_l_n", "fm_r_n", "f_diff_n", "p_l_w", "p_r_w", "i_l_a", "i_r_a",
           "r_l_ohm", "r_r_ohm", "theta_deg", "fault"]


def write_csv(path, mode, n=600, fs=1000.0, columns=COLUMNS, extra=(), fault_at=None):
    """A small, plausible run: step command, first-order-ish response, noise."""
    rng = np.random.default_rng(1)
    t = np.arange(n) / fs
    ref = np.where(t < 0.1, 0.0, np.where(t < 0.35, 2.5, -2.5))
    resp = np.zeros(n)
    for k in range(1, n):
        resp[k] = resp[k - 1] + (ref[k - 1] - resp[k - 1]) * 0.05
    if mode == 1:
        f_l, f_r = 1.0 + np.abs(resp), np.zeros(n)
        ref = 1.0 + np.abs(ref)
    else:
        f_l, f_r = 3.0 + resp / 2, 3.0 - resp / 2
    theta_ref = 10.0 * (ref > 0) if mode == 3 else np.zeros(n)
    cols = {
        "t_s": t, "mode": np.full(n, mode), "f_ref_n": ref, "theta_ref_deg": theta_ref,
        "f_l_n": f_l, "f_r_n": f_r,
        "fm_l_n": f_l + 0.005 * rng.standard_normal(n),
        "fm_r_n": f_r + 0.005 * rng.standard_normal(n),
        "f_diff_n": f_l - f_r, "p_l_w": 3.0 + resp, "p_r_w": 3.0 - resp,
        "i_l_a": 0.3 + 0.02 * resp, "i_r_a": 0.3 - 0.02 * resp,
        "r_l_ohm": np.full(n, 30.0), "r_r_ohm": np.full(n, 30.0),
        "theta_deg": theta_ref * (1 - np.exp(-t / 0.05)), "fault": np.zeros(n),
        "temp_l_c": 40 + 10 * resp, "temp_r_c": 40 - 10 * resp,
        "note": ["x"] * n,
    }
    if fault_at is not None:
        cols["fault"][fault_at[0]:fault_at[1]] = 1
    header = list(columns) + list(extra)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        for k in range(n):
            w.writerow([cols[c][k] if isinstance(cols[c][k], str) else
                        ("%d" % cols[c][k] if c in ("mode", "fault") else "%.6g" % cols[c][k])
                        for c in header])


PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


class LayoutChoiceTest(unittest.TestCase):

    def test_dominant_mode(self):
        import sma_plot
        m = np.array
        self.assertEqual(sma_plot.dominant_mode(m([0, 0, 2, 2, 2, 0])), 2)
        self.assertEqual(sma_plot.dominant_mode(m([0, 1, 1, 1, 4])), 1)
        self.assertEqual(sma_plot.dominant_mode(m([2, 2, 2, 3])), 3)   # any pos -> 6 panels
        self.assertEqual(sma_plot.dominant_mode(m([0, 0])), 0)


class PlotCliTest(unittest.TestCase):

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory()
        self.tmp = self._tmp.name
        self.env = dict(os.environ, MPLCONFIGDIR=os.path.join(self.tmp, "mpl"),
                        MPLBACKEND="Agg")

    def tearDown(self):
        self._tmp.cleanup()

    def plot(self, *args):
        return subprocess.run([sys.executable, SCRIPT] + list(args), env=self.env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              universal_newlines=True, timeout=120)

    def assert_png(self, path):
        self.assertTrue(os.path.isfile(path), path)
        with open(path, "rb") as fh:
            head = fh.read(24)
        self.assertEqual(head[:8], PNG_MAGIC)
        width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
        self.assertGreaterEqual(width, 800)       # readable at 100 dpi
        self.assertGreater(os.path.getsize(path), 10000)
        return width, height

    def test_each_mode_writes_png(self):
        heights = {}
        for mode, name in ((0, "off"), (1, "single"), (2, "diff"), (3, "pos"),
                           (4, "openloop")):
            with self.subTest(mode=name):
                src = os.path.join(self.tmp, "%s.csv" % name)
                out = os.path.join(self.tmp, "%s.png" % name)
                write_csv(src, mode, extra=("note",))    # unknown column ignored
                r = self.plot(src, "-o", out, "--title", "test %s" % name)
                self.assertEqual(r.returncode, 0, r.stderr)
                heights[name] = self.assert_png(out)[1]
        # pos mode has 6 panels, the others 4: its figure is taller.
        self.assertGreater(heights["pos"], heights["diff"])
        self.assertEqual(heights["single"], heights["diff"])

    def test_postfilter_window_and_temperatures(self):
        src = os.path.join(self.tmp, "run.csv")
        out = os.path.join(self.tmp, "run.png")
        write_csv(src, 2, extra=("temp_l_c", "temp_r_c", "note"), fault_at=(300, 320))
        r = self.plot(src, "-o", out, "--postfilter", "--tmin", "0.05", "--tmax", "0.5")
        self.assertEqual(r.returncode, 0, r.stderr)
        h_temp = self.assert_png(out)[1]
        out2 = os.path.join(self.tmp, "plain.png")
        write_csv(src, 2)
        r = self.plot(src, "-o", out2)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertGreater(h_temp, self.assert_png(out2)[1])   # extra panel

    def test_missing_column_exits_2_without_png(self):
        src = os.path.join(self.tmp, "bad.csv")
        out = os.path.join(self.tmp, "bad.png")
        write_csv(src, 2, columns=[c for c in COLUMNS if c != "fm_r_n"])
        r = self.plot(src, "-o", out)
        self.assertEqual(r.returncode, 2)
        self.assertIn("fm_r_n", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertFalse(os.path.exists(out))
        self.assertEqual(sorted(f for f in os.listdir(self.tmp) if f.endswith(".png")), [])

    def test_missing_file_and_unreadable_csv_exit_2(self):
        out = os.path.join(self.tmp, "x.png")
        r = self.plot(os.path.join(self.tmp, "nope.csv"), "-o", out)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        garbage = os.path.join(self.tmp, "garbage.csv")
        write_csv(garbage, 2)
        with open(garbage, "a") as fh:
            fh.write(",".join(["oops"] * len(COLUMNS)) + "\n")
        r = self.plot(garbage, "-o", out)
        self.assertEqual(r.returncode, 2)
        self.assertIn("not a number", r.stderr)
        binary = os.path.join(self.tmp, "binary.csv")
        with open(binary, "wb") as fh:
            fh.write(b"\xff\xfe\x00\x01" * 64)
        r = self.plot(binary, "-o", out)
        self.assertEqual(r.returncode, 2)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
        self.assertFalse(os.path.exists(out))


if __name__ == "__main__":
    unittest.main()
