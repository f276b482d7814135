"""Tests for tools/sysid: the sweep generator and the identification of the
thesis plant from simulated sweeps (thesis ch. 4, 7.1; docs/sysid.md).

Runs sma_sim: the binary from $SMA_SIM (CTest `tools/sysid` passes the built
target) or build/host/host_sim/sma_sim; skipped, loudly, if neither exists.
Run from the repository root with Debian's interpreter:
    /usr/bin/python3 -m unittest discover -s tests/sysid -p 'test_sysid.py'

Tolerances are docs/sysid.md's ("Results (measured)", "Tests"): K within
+-3 % and T within +-5 % of eq. 4.15 (K = 1.7 N/W, T = 0.7579 s); K, L, T1,
T2 of H(s) within +-10 % of eq. 7.3.  "The thesis plant" is host_sim's
thesis plant at its default plant.twoway = 0: exactly F = G (P + H X)
(eq. 7.5); the bed model (plant.twoway = 0.3) adds the two-way slack of 6.3.1, which at 1 N raises the
small-signal K by about 0.5 % (checked separately, same tolerances).
Noise on = sensor.noise 0.0017 N (docs/sysid.md, "Results (measured)").
"""

import math
import os
import subprocess
import sys
import tempfile
import time
import unittest

import numpy as np

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SYSID_DIR = os.path.join(REPO, "tools", "sysid")
SYSID = os.path.join(SYSID_DIR, "sma_sysid.py")
MAKE_SWEEP = os.path.join(SYSID_DIR, "make_sweep.py")
SCN_DIR = os.environ.get("SMA_SCENARIO_DIR", os.path.join(REPO, "host_sim", "scenarios"))
SIM = os.environ.get("SMA_SIM", os.path.join(REPO, "build", "host", "host_sim", "sma_sim"))
PY = sys.executable or "/usr/bin/python3"
sys.path.insert(0, SYSID_DIR)

import sma_sysid  # noqa: E402

K_G, T_G = 1.7, 0.7579                       # eq. 4.15
H_TRUE = {"K": 260.0, "L": 0.008, "T1": 1.9894, "T2": 0.0159}   # eq. 7.3
TOL_K, TOL_T, TOL_H = 0.03, 0.05, 0.10       # docs/sysid.md's tolerances
NOISE = "0.0017"
EVERY = "10"      # 500 Hz log: 5 samples per cycle at 100 Hz (>= 4 needed)
THESIS = ["--set", "plant.twoway=0"]
BED = ["--set", "plant.twoway=0.3"]    # docs/plant.md, "Slack"


def have_sim():
    return os.path.isfile(SIM) and os.access(SIM, os.X_OK)


if not have_sim():
    sys.stderr.write("\n!!! test_sysid: sma_sim not found at %s (set SMA_SIM or build the host "
                     "preset): the simulator tests are SKIPPED !!!\n" % SIM)


def run_sim(scn, csv, extra=()):
    t0 = time.monotonic()
    p = subprocess.run([SIM, "run", "--scenario", scn, "--every", EVERY, "--csv", csv,
                        "--quiet"] + list(extra), capture_output=True, text=True)
    if p.returncode != 0:
        raise AssertionError("sma_sim failed (%d): %s" % (p.returncode, p.stderr.strip()))
    elapsed = time.monotonic() - t0
    # A run the board's supervisor stopped is a simulator problem, not an
    # identification result: say so plainly.
    fault = sma_sysid.load_csv(csv, ["t_s", "fault"])
    bad = np.flatnonzero(fault["fault"] != 0)
    if bad.size:
        raise AssertionError("%s: sma_sim's run faulted (fault code %d from t = %g s): fix the "
                             "simulator/core first" % (os.path.basename(scn), int(fault["fault"][bad[0]]),
                                                       fault["t_s"][bad[0]]))
    return elapsed


def rel(a, b):
    return abs(a - b) / abs(b)


class Runs:
    """Each simulated sweep once per test run, with its fit and timings."""
    tmp = None
    cache = {}

    @classmethod
    def get(cls, name, scn, extra, **kw):
        if name not in cls.cache:
            if cls.tmp is None:
                cls.tmp = tempfile.TemporaryDirectory()
            csv = os.path.join(cls.tmp.name, name + ".csv")
            t_sim = run_sim(os.path.join(SCN_DIR, scn), csv, extra)
            t0 = time.monotonic()
            res = sma_sysid.analyse(csv, scn=os.path.join(SCN_DIR, scn), **kw)
            t_fit = time.monotonic() - t0
            cls.cache[name] = (res, t_sim, t_fit, csv)
            print("\n[sysid] %-22s sim %.2f s + fit %.2f s = %.2f s wall: %s"
                  % (name, t_sim, t_fit, t_sim + t_fit, sma_sysid.summary_line(res)))
            print("[sysid] %-22s 95%% CI: %s" % ("", ", ".join(
                "%s +- %.3g" % (n, res["ci95"][n]) for n in res["names"])))
        return cls.cache[name][0]


def power(noisy, thesis=True):
    name = "fig4.12%s%s" % ("_noisy" if noisy else "", "" if thesis else "_bed")
    extra = (THESIS if thesis else BED) + (["--set", "sensor.noise=" + NOISE] if noisy else [])
    return Runs.get(name, "fig4.12.scn", extra)


def strain(noisy):
    name = "fig7.1%s" % ("_noisy" if noisy else "")
    extra = THESIS + (["--set", "sensor.noise=" + NOISE] if noisy else [])
    return Runs.get(name, "fig7.1.scn", extra)


class GeneratorTest(unittest.TestCase):

    def test_committed_scenarios_are_generated(self):
        # The committed files are exactly what make_sweep.py writes.
        with tempfile.TemporaryDirectory() as d:
            for kind, name in (("power", "fig4.12.scn"), ("strain", "fig7.1.scn")):
                out = os.path.join(d, name)
                p = subprocess.run([PY, MAKE_SWEEP, kind, "-o", out], capture_output=True, text=True)
                self.assertEqual(p.returncode, 0, p.stderr)
                with open(out) as a, open(os.path.join(SCN_DIR, name)) as b:
                    self.assertEqual(a.read(), b.read(), name + " differs from make_sweep.py's output")

    def test_schedules(self):
        scn = sma_sysid.parse_scn(os.path.join(SCN_DIR, "fig4.12.scn"))
        self.assertEqual(scn["mode"], "openloop")
        sines = [a for (_, shape, a) in scn["ref"] if shape == "sine"]
        f = [a[2] for a in sines]
        self.assertEqual((min(f), max(f)), (0.1, 100.0))          # 0.1-100 Hz (4.2.2)
        a0 = sines[0][0]
        for c, b, _ in sines:
            self.assertEqual(c, a0)                                 # constant mean power
            self.assertLessEqual(b, c)                              # a >= b (4.2.2)
        bs = [b for _, b, _ in sines]
        self.assertEqual(bs, sorted(bs))                            # small at low f, larger at high
        self.assertAlmostEqual(a0 * K_G, 1.0, delta=0.01)           # mean force about 1 N
        scn = sma_sysid.parse_scn(os.path.join(SCN_DIR, "fig7.1.scn"))
        self.assertEqual(scn["mode"], "single")
        sl = [(a[2], 2 * a[1]) for (_, shape, a) in scn["slide"] if shape == "sine"]
        self.assertEqual((sl[0][0], sl[-1][0]), (0.1, 10.0))        # 0.1-10 Hz (7.1.1)
        self.assertAlmostEqual(sl[0][1], 2.0, places=6)             # 2 mm p-p at 0.1 Hz
        self.assertAlmostEqual(sl[-1][1], 0.02, places=6)           # 0.02 mm p-p at 10 Hz


class ChainTest(unittest.TestCase):

    def test_filter_response_matches_eq_b4(self):
        # The discretised filter is eq. B.4 up to the bilinear warping,
        # which is < 1 % in magnitude below 100 Hz at 5 kHz.
        w = np.array([1.0, 100.0, 300.0, 628.0])
        s = 1j * w
        wc = 600.0
        b4 = 1.0 / (s ** 4 / wc ** 4 + 2.6132 * s ** 3 / wc ** 3 + (2 + math.sqrt(2)) * s ** 2 / wc ** 2
                    + 2.6132 * s / wc + 1.0)
        d = sma_sysid.butter4_discrete(w)
        np.testing.assert_allclose(np.abs(d), np.abs(b4), rtol=0.01)
        self.assertAlmostEqual(abs(sma_sysid.butter4_discrete([0.0])[0]), 1.0, places=12)

    def test_quantiser_resolution_bound(self):
        # sma_sysid's resolution term: an undithered quantised sine's
        # fundamental is in error by at most a quarter code.
        rng = np.random.default_rng(7)
        fs, worst = 5000.0, 0.0
        for _ in range(150):
            A = math.exp(rng.uniform(math.log(2), math.log(400)))
            f = float(rng.choice([100.0, 50.0, 20.0, 10.0, rng.uniform(1, 100)]))
            t = np.arange(int(round(fs * max(3.0, 2 / f)))) / fs
            y = rng.uniform(0, 1) + A * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
            M = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)])
            c = np.linalg.lstsq(M, np.round(y) - y, rcond=None)[0]
            worst = max(worst, math.hypot(c[0], c[1]))
        self.assertLess(worst, 0.25)

    def test_lm_recovers_synthetic_model(self):
        w = 2 * np.pi * np.array([0.1, 0.3, 1, 3, 10, 30, 100])
        h = sma_sysid.g_model([K_G, T_G], w)
        p, ci, _, _ = sma_sysid.lm_fit(sma_sysid.g_model, [1.0, 0.2], w, h, np.ones(len(w)))
        self.assertAlmostEqual(p[0], K_G, places=6)
        self.assertAlmostEqual(p[1], T_G, places=6)
        self.assertAlmostEqual(sma_sysid.t_quantile_975(18), 2.1009, places=3)


@unittest.skipUnless(have_sim(), "sma_sim not found")
class PowerForceTest(unittest.TestCase):

    def check_g(self, res, label):
        K, T = res["params"]["K"], res["params"]["T"]
        self.assertLess(rel(K, K_G), TOL_K, "%s: K = %g" % (label, K))
        self.assertLess(rel(T, T_G), TOL_T, "%s: T = %g" % (label, T))

    def test_noise_free(self):
        self.check_g(power(False), "noise off")

    def test_noisy_wider_interval_same_answer(self):
        clean, noisy = power(False), power(True)
        self.check_g(noisy, "noise on")
        for n, truth in (("K", K_G), ("T", T_G)):
            p, ci = noisy["params"][n], noisy["ci95"][n]
            self.assertLessEqual(abs(p - truth), ci, "%s: %g +- %g misses %g" % (n, p, ci, truth))
            self.assertGreater(ci, clean["ci95"][n], "%s: noisy CI not wider" % n)

    def test_default_bed_model(self):
        self.check_g(power(False, thesis=False), "bed model, noise off")
        self.check_g(power(True, thesis=False), "bed model, noise on")

    def test_pid_suggestion(self):
        pid = power(False)["pid"]
        self.assertIsNotNone(pid)
        # Self-consistency: the loop has unit gain and -180 deg at wu.
        w = pid["wu"]
        loop = pid["ku"] * sma_sysid.g_model(power(False)["p"], [w])[0] * \
            sma_sysid.butter4_discrete([w])[0] * np.exp(-1j * w / sma_sysid.RATE_HZ)
        self.assertAlmostEqual(abs(loop), 1.0, places=3)
        self.assertAlmostEqual(abs(math.degrees(np.angle(loop))), 180.0, delta=0.5)
        print("\n[sysid] PID starting point: Kp %.4g W/N Ti %.4g s Td %.4g s (thesis, tuned: 70, 0.0115, 0.003)"
              % (pid["kp"], pid["ti"], pid["td"]))

    def test_cli_writes_bode_and_prints_k_t(self):
        power(False)
        csv = Runs.cache["fig4.12"][3]
        with tempfile.TemporaryDirectory() as d:
            prefix = os.path.join(d, "out")
            p = subprocess.run([PY, SYSID, csv, "--scn", os.path.join(SCN_DIR, "fig4.12.scn"), "-o", prefix],
                               capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr)
            first = p.stdout.splitlines()[0]
            self.assertRegex(first, r"^K=[0-9.]+ N/W T=[0-9.]+ s$")
            self.assertIn("95% CI", p.stdout)
            self.assertIn("PID starting point", p.stdout)
            self.assertGreater(os.path.getsize(prefix + "_bode.png"), 10000)
            with open(prefix + "_bode.csv") as fh:
                rows = fh.read().splitlines()
            self.assertEqual(len(rows), 11)      # header + 10 spot frequencies
            # Without --scn the segments come from the input signal itself.
            p = subprocess.run([PY, SYSID, csv, "-o", prefix], capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr)
            k = float(p.stdout.split()[0].split("=")[1])
            self.assertLess(rel(k, K_G), TOL_K)


@unittest.skipUnless(have_sim(), "sma_sim not found")
class StrainPowerTest(unittest.TestCase):

    def check_h(self, res, label):
        for n, truth in H_TRUE.items():
            v = res["params"][n]
            self.assertLess(rel(v, truth), TOL_H, "%s: %s = %g (eq. 7.3: %g)" % (label, n, v, truth))

    def test_noise_free(self):
        self.check_h(strain(False), "noise off")

    def test_noisy(self):
        clean, noisy = strain(False), strain(True)
        self.check_h(noisy, "noise on")
        for n in H_TRUE:
            self.assertGreater(noisy["ci95"][n], clean["ci95"][n], "%s: noisy CI not wider" % n)


@unittest.skipUnless(have_sim(), "sma_sim not found")
class BadInputTest(unittest.TestCase):

    def sysid(self, *args):
        p = subprocess.run([PY, SYSID] + list(args), capture_output=True, text=True)
        self.assertEqual(p.returncode, 2, "exit %d: %s %s" % (p.returncode, p.stdout, p.stderr))
        lines = p.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, p.stderr)
        self.assertTrue(lines[0].startswith("sma_sysid: error: "), lines[0])
        self.assertEqual(p.stdout, "")
        return lines[0]

    def scn(self, d, name, body):
        path = os.path.join(d, name + ".scn")
        with open(path, "w") as fh:
            fh.write("name = %s\n%s" % (name, body))
        return path

    def test_bad_inputs(self):
        with tempfile.TemporaryDirectory() as d:
            self.assertIn("no such file", self.sysid(os.path.join(d, "absent.csv")))
            # no sine: open loop, constant power
            s = self.scn(d, "hold", "mode = openloop\nduration = 3\nset plant.pulley = 0\nref 0 hold 0.5\n")
            c = os.path.join(d, "hold.csv")
            run_sim(s, c)
            self.assertIn("no sine", self.sysid(c))
            self.assertIn("no sine", self.sysid(c, "--scn", s))
            # too few cycles: one 1 Hz segment of 4.5 s leaves 0.5 cycle after 4 s settling
            s = self.scn(d, "short", "mode = openloop\nduration = 4.5\nset plant.pulley = 0\n"
                         "ref 0 sine 0.6 0.2 1\n")
            c = os.path.join(d, "short.csv")
            run_sim(s, c)
            self.assertIn("cycles", self.sysid(c, "--scn", s))
            # beyond the sample rate's reach: a 100 Hz log of the fig4.12 sweep
            c = os.path.join(d, "coarse.csv")
            subprocess.run([SIM, "run", "--scenario", os.path.join(SCN_DIR, "fig4.12.scn"),
                            "--every", "50", "--csv", c, "--quiet"], check=True)
            self.assertIn("beyond the reach", self.sysid(c, "--scn", os.path.join(SCN_DIR, "fig4.12.scn")))
            # missing columns
            m = os.path.join(d, "cols.csv")
            with open(m, "w") as fh:
                fh.write("t_s,mode,p_l_w\n" + "".join("%g,4,0.5\n" % (k / 500) for k in range(100)))
            self.assertIn("missing column", self.sysid(m))
            # bad option values
            self.assertIn("--freqs", self.sysid(m, "--freqs", "a,b"))


if __name__ == "__main__":
    unittest.main()
