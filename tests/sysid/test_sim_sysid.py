"""`sma_sim sysid` (host_sim/sysid_cmd.c): the fig. 4.12 sweep played by the
board's own sweep generator (firmware/core/ctl_sweep.c, programmed with
`sweep` frames through firmware/service/svc_sweep_rx.c) instead of the
scenario's reference, then fitted by tools/sysid (docs/sysid.md).

Same tolerances as tests/sysid/test_sysid.py (docs/sysid.md's: K +-3 %, T +-5 %
of eq. 4.15 on the thesis plant), and the board-played sweep must agree
with the scenario-played one within the sum of their 95 % intervals plus
the frame's amplitude step (b is sent in 2^-12 W: 0.1 % of the smallest b,
0.055 W, which moves K by at most as much).  Skipped, loudly, when the
sma_sim under test has no `sysid` command.
"""

import os
import subprocess
import sys
import tempfile
import time
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from test_sysid import SCN_DIR, SIM, K_G, T_G, TOL_K, TOL_T, THESIS, EVERY, have_sim, rel, power  # noqa: E402
import sma_sysid  # noqa: E402


def have_cmd():
    if not have_sim():
        return False
    p = subprocess.run([SIM, "sysid"], capture_output=True, text=True)
    return "unknown command" not in p.stderr


SYSID_CLI = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "tools",
                         "sysid", "sma_sysid.py")
HAVE = have_cmd()
if have_sim() and not HAVE:
    sys.stderr.write("\n!!! test_sim_sysid: %s has no 'sysid' command (host_sim/main.c dispatch "
                     "line missing): SKIPPED !!!\n" % SIM)


@unittest.skipUnless(HAVE, "sma_sim sysid not available")
class SimSysidTest(unittest.TestCase):

    def test_fig4_12_board_sweep(self):
        scn = os.path.join(SCN_DIR, "fig4.12.scn")
        with tempfile.TemporaryDirectory() as d:
            csv = os.path.join(d, "g.csv")
            t0 = time.monotonic()
            p = subprocess.run([SIM, "sysid", "--scenario", scn, "--every", EVERY, "--csv", csv,
                                "--quiet"] + THESIS, capture_output=True, text=True)
            t_sim = time.monotonic() - t0
            self.assertEqual(p.returncode, 0, p.stderr)
            t0 = time.monotonic()
            res = sma_sysid.analyse(csv, scn=scn)
            t_fit = time.monotonic() - t0
            # the command line: its output folder made for it (out/ does not
            # exist yet), the headline with units
            out = os.path.join(d, "out", "run", "sysid")
            p = subprocess.run(["/usr/bin/python3", SYSID_CLI, csv, "--scn", scn, "-o", out],
                               capture_output=True, text=True)
            self.assertEqual(p.returncode, 0, p.stderr)
            self.assertRegex(p.stdout, r"K=\S+ N/W T=\S+ s")
            for ext in ("_bode.csv", "_bode.png"):
                self.assertGreater(os.path.getsize(out + ext), 0, ext)
        K, T = res["params"]["K"], res["params"]["T"]
        print("\n[sysid] sma_sim sysid fig4.12 (board's sweep): %s, CI K +- %.2g T +- %.2g; "
              "sweep %.2f s + fit %.2f s wall"
              % (sma_sysid.summary_line(res), res["ci95"]["K"], res["ci95"]["T"], t_sim, t_fit))
        self.assertLess(rel(K, K_G), TOL_K)
        self.assertLess(rel(T, T_G), TOL_T)
        ref = power(False)   # the scenario-played sweep, same plant
        for n in ("K", "T"):
            slack = ref["ci95"][n] + res["ci95"][n] + 1e-3 * abs(ref["params"][n])
            self.assertLessEqual(abs(res["params"][n] - ref["params"][n]), slack, n)

    def test_bad_input(self):
        with tempfile.TemporaryDirectory() as d:
            csv = os.path.join(d, "x.csv")
            # 300 Hz at a 1 kHz control rate: above rate / 4 (ctl_sweep.h)
            fast = os.path.join(d, "fast.scn")
            with open(fast, "w") as fh:
                fh.write("name = fast\nmode = openloop\nduration = 10\nset plant.pulley = 0\n"
                         "set ctl.rate_hz = 1000\nref 0 sine 0.6 0.2 300\n")
            # the segment rules (sysid_sweep_frames, shared with sma_record)
            def scn(name, refs):
                path = os.path.join(d, name + ".scn")
                with open(path, "w") as fh:
                    fh.write("name = %s\nmode = openloop\nduration = 10\nset plant.pulley = 0\n"
                             % name + refs)
                return path
            part = scn("part", "ref 0 sine 0.6 0.2 1.25\n")          # 12.5 cycles in 10 s
            means = scn("means", "ref 0 sine 0.6 0.2 1\nref 5 sine 0.7 0.2 1\n")
            none = scn("none", "ref 0 hold 0.6\n")
            many = scn("many", "".join("ref %g sine 0.6 0.2 2\n" % (0.5 * k)
                                       for k in range(16)))   # 16 points of 1 cycle, 0.5 s each
            wide = scn("wide", "ref 0 sine 0.6 20 1\n")              # b 20 W: > 65535 / 4096
            for path, want in ((part, "whole cycles"), (means, "different means"),
                               (none, "no ref sine segment"), (many, "more than 15"),
                               (wide, "does not fit the sweep frame")):
                p = subprocess.run([SIM, "sysid", "--scenario", path, "--csv", csv],
                                   capture_output=True, text=True)
                self.assertEqual(p.returncode, 2, p.stderr)
                lines = p.stderr.strip().splitlines()
                self.assertEqual(len(lines), 1, p.stderr)
                self.assertIn(want, lines[0])
                self.assertFalse(os.path.exists(csv), "bad input wrote the CSV")
            for args, want in ((["--scenario", os.path.join(SCN_DIR, "fig5.4.scn"), "--csv", csv],
                                "not an open-loop"),
                               (["--scenario", os.path.join(SCN_DIR, "fig4.12.scn")], "usage"),
                               (["--scenario", os.path.join(SCN_DIR, "fig4.12.scn"), "--csv", csv,
                                 "--every", "0"], "--every"),
                               (["--scenario", fast, "--csv", csv], "quarter of the control rate")):
                p = subprocess.run([SIM, "sysid"] + args, capture_output=True, text=True)
                self.assertEqual(p.returncode, 2, p.stderr)
                lines = p.stderr.strip().splitlines()
                self.assertEqual(len(lines), 1, p.stderr)
                self.assertIn(want, lines[0])
                self.assertFalse(os.path.exists(csv), "bad input wrote the CSV")


if __name__ == "__main__":
    unittest.main()
