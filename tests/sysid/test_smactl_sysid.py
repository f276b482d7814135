"""`smactl sysid` (tools/smactl/smactl/sysid.py) on a candump log of the simulated
fig. 4.12 sweep: the telemetry decoded with proto/protocol.yaml as
`smactl log` does, then the fit of tools/sysid/sma_sysid.py (docs/sysid.md).

Tolerances are docs/sysid.md's ("Tests"): K within +-3 %, T within +-5 % of
eq. 4.15 on the thesis plant (plant.twoway = 0).  Over CAN the force comes
at the telemetry's 2^-10 N and the current at 2^-10 A, so the fit is coarser
than from sma_sim's CSV; the quantisation is each point's resolution term, and
the 95 % interval must then contain the truth.  Bad input (no sine, a
frequency beyond the decimated log's reach, too few cycles, no telemetry
from the node) is one line on stderr, exit 2, no output files.
Prints the wall time of sweep + decode + fit (benchmark, not asserted).

    SMA_SIM=build/host/host_sim/sma_sim /usr/bin/python3 -m unittest discover -s tests/sysid -p test_smactl_sysid.py
"""

import os
import re
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_sysid import (REPO, SCN_DIR, SIM, PY, K_G, T_G, TOL_K, TOL_T, THESIS,  # noqa: E402
                        have_sim, rel)

SMACTL = os.path.join(REPO, "tools", "smactl", "smactl.py")
sys.path.insert(0, os.path.join(REPO, "tools", "smactl"))
sys.path.insert(0, os.path.join(REPO, "proto"))
from smactl import sysid as smactl_sysid  # noqa: E402
import make_sweep  # noqa: E402
import sma_sysid  # noqa: E402
import protocol  # noqa: E402


def sim_candump(scn, log, extra=()):
    p = subprocess.run([SIM, "run", "--scenario", scn, "--candump", log, "--quiet"] + list(extra),
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise AssertionError("sma_sim failed (%d): %s" % (p.returncode, p.stderr.strip()))


def smactl(*args):
    return subprocess.run([PY, SMACTL, "sysid"] + list(args), capture_output=True, text=True)


@unittest.skipUnless(have_sim(), "sma_sim not found")
class CandumpTest(unittest.TestCase):

    def test_fig4_12_from_candump(self):
        with tempfile.TemporaryDirectory() as d:
            log = os.path.join(d, "fig4.12.log")
            t0 = time.monotonic()
            sim_candump(os.path.join(SCN_DIR, "fig4.12.scn"), log, THESIS)
            t_sim = time.monotonic() - t0
            prefix = os.path.join(d, "out")
            t0 = time.monotonic()
            p = smactl("--candump", log, "-o", prefix, "--freqs", ",".join(
                str(f) for f in make_sweep.POWER_FREQS))
            t_fit = time.monotonic() - t0
            self.assertEqual(p.returncode, 0, p.stderr)
            lines = p.stdout.splitlines()
            m = re.match(r"^K=([0-9.]+) N/W T=([0-9.]+) s$", lines[0])
            self.assertIsNotNone(m, lines[0])
            k, t = float(m.group(1)), float(m.group(2))
            print("\n[sysid] smactl sysid --candump fig4.12: %s | %s; sweep %.2f s + decode/fit %.2f s = "
                  "%.2f s wall (budget 60 s)" % (lines[0], lines[1].strip(), t_sim, t_fit, t_sim + t_fit))
            self.assertLess(rel(k, K_G), TOL_K, "K = %g" % k)
            self.assertLess(rel(t, T_G), TOL_T, "T = %g" % t)
            ci = re.search(r"K [0-9.]+ \+- ([0-9.e-]+) N/W, T [0-9.]+ \+- ([0-9.e-]+) s", lines[1])
            self.assertIsNotNone(ci, lines[1])
            self.assertLessEqual(abs(k - K_G), float(ci.group(1)), "CI of K misses 1.7")
            self.assertLessEqual(abs(t - T_G), float(ci.group(2)), "CI of T misses 0.7579")
            self.assertIn("PID starting point", p.stdout)
            with open(prefix + "_bode.csv") as fh:
                self.assertEqual(len(fh.read().splitlines()), 11)   # header + 10 frequencies
            self.assertGreater(os.path.getsize(prefix + "_bode.png"), 10000)

    def test_bad_input(self):
        with tempfile.TemporaryDirectory() as d:
            def scn(name, body):
                path = os.path.join(d, name + ".scn")
                with open(path, "w") as fh:
                    fh.write("name = %s\nmode = openloop\nset plant.pulley = 0\n%s" % (name, body))
                log = os.path.join(d, name + ".log")
                sim_candump(path, log)
                return path, log

            def bad(*args):
                before = sorted(os.listdir(d))
                p = smactl("--quiet", *args)
                self.assertEqual(p.returncode, 2, "exit %d: %s %s" % (p.returncode, p.stdout, p.stderr))
                err = p.stderr.strip().splitlines()
                self.assertEqual(len(err), 1, p.stderr)
                self.assertTrue(err[0].startswith("smactl: error: "), err[0])
                self.assertEqual(p.stdout, "")
                self.assertEqual(sorted(os.listdir(d)), before, "bad input left files behind")
                return err[0]

            hold_s, hold = scn("hold", "duration = 3\nref 0 hold 0.5\n")
            self.assertIn("no sine", bad("--candump", hold))
            short_s, short = scn("short", "duration = 4.5\nref 0 sine 0.6 0.2 1\n")
            self.assertIn("cycles", bad("--candump", short, "--scn", short_s))
            self.assertIn("cycles", bad("--candump", short))
            # every 2000th tick: 2.5 Hz, and 1 Hz needs >= 4 samples per cycle
            self.assertIn("beyond the reach", bad("--candump", short, "--scn", short_s, "--every", "2000"))
            self.assertIn("no telemetry", bad("--candump", short, "--node", "5"))
            self.assertIn("no such file", bad("--candump", os.path.join(d, "absent.log")))
            self.assertIn("--freqs", bad("--candump", short, "--freqs", "a,b"))
            self.assertIn("give one of", bad())


class LiveScheduleTest(unittest.TestCase):
    """The sweep smactl programs on a board: 4.2.2's schedule in frames the
    board accepts (decoded back with the protocol's own checks)."""

    def test_schedule_frames(self):
        proto = protocol.Protocol()
        a = 0.588235   # W: fig4.12's mean power
        sched = smactl_sysid.schedule(make_sweep.POWER_FREQS, a, 0.05, None, 5000.0)
        _, segs, _ = make_sweep.power_sweep(make_sweep.POWER_FREQS, mean_power=a)
        self.assertEqual(len(sched), len(segs))
        for i, ((f, b, ns, nr), seg) in enumerate(zip(sched, segs)):
            f0 = seg[3]
            self.assertAlmostEqual(f, 5000.0 / round(5000.0 / f0), places=9)
            self.assertAlmostEqual(b, seg[2], places=12)           # make_sweep's b(f)
            self.assertLessEqual(b, a)                               # a >= b (4.2.2)
            self.assertGreaterEqual(ns / f, sma_sysid.settle_time(f0) - 1e-9)   # waits for steady state
            self.assertGreaterEqual(nr, sma_sysid.MIN_CYCLES)
            cid, data = proto.encode("sweep", {"point": i, "settle": ns, "freq": f, "amplitude": b,
                                               "record": nr}, 1)
            _, v = proto.decode(cid, data, check=True)
            self.assertEqual((v["point"], v["settle"], v["record"]), (i, ns, nr))
            self.assertAlmostEqual(v["freq"], f, delta=0.005)
            self.assertAlmostEqual(v["amplitude"], b, delta=2 ** -13)
        with self.assertRaises(smactl_sysid._Err):
            smactl_sysid.schedule([0.1, 1300.0], a, 0.05, None, 5000.0)   # above rate / 4


if __name__ == "__main__":
    unittest.main()
