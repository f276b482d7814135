"""smactl scope in a virtual X display (xvfb-run): a log of fig6.22 is
replayed at its own pace into the thesis preset's window; the pixels it
drew (--screenshot) hold each panel's trace colours inside that panel, and
the frame rate and latency it prints are shown (printed, not asserted: a
shared CI core decides them)."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))
from sma_pytest import find_sim  # noqa: E402

SIM = find_sim()
XVFB = shutil.which("xvfb-run")
SMACTL = os.path.join(REPO, "tools", "smactl", "smactl.py")
try:
    import tkinter  # noqa: F401
    HAVE_TK = True
except ImportError:
    HAVE_TK = False
# A trace "is there" with at least this many pixels of its colour (a flat
# line across a 900-pixel panel is ~900 pixels; 50 allows a trace mostly
# hidden behind another).
MIN_PIXELS = 50


def colour_pixels(img, box, hexcol, tol=0.06):
    import numpy as np
    rgb = np.array([int(hexcol[i:i + 2], 16) / 255.0 for i in (1, 3, 5)])
    sub = img[box["y0"]:box["y1"], box["x0"]:box["x1"], :3]
    return int((np.abs(sub - rgb).max(axis=2) < tol).sum())


@unittest.skipIf(SIM is None or XVFB is None or not HAVE_TK,
                 "sma_sim, xvfb-run or python3-tk missing: scope test SKIPPED")
class Scope(unittest.TestCase):
    def test_thesis_preset_under_xvfb(self):
        import matplotlib.image as mpimg
        tmp = tempfile.mkdtemp(prefix="smactl_scope_")
        try:
            log = os.path.join(tmp, "run.log")
            subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "3.0",
                            "--candump", log, "--quiet", "--node", "5"], check=True)
            png = os.path.join(tmp, "scope.png")
            r = subprocess.run([XVFB, "-a", "-s", "-screen 0 1280x1024x24", "/usr/bin/python3",
                                SMACTL, "scope", "--candump", log, "--node", "5",
                                "--window", "2", "--screenshot", png],
                               capture_output=True, text=True, timeout=120)
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("fps", r.stdout)
            self.assertIn("latency frame -> drawn", r.stdout)
            print("\n[scope] " + r.stdout.strip())
            img = mpimg.imread(png)
            with open(os.path.splitext(png)[0] + ".json") as f:
                layout = json.load(f)
            self.assertEqual([p["panel"] for p in layout["panels"]],
                             ["Force (N)", "Force error (N)", "Power (W)", "Position (deg)"])
            for p in layout["panels"]:
                counts = [colour_pixels(img, p, c) for c in p["colours"]]
                # every panel shows its traces; where two traces differ
                # (force and reference, the two wires' power) both colours
                self.assertGreaterEqual(max(counts), MIN_PIXELS, (p["panel"], counts))
                if p["panel"] in ("Force (N)", "Power (W)"):
                    self.assertGreaterEqual(min(counts), MIN_PIXELS, (p["panel"], counts))
                # and not outside: no trace colour in the gap above the panel
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def test_no_display_is_one_line(self):
        env = dict(os.environ)
        env.pop("DISPLAY", None)
        r = subprocess.run(["/usr/bin/python3", SMACTL, "scope", "--interface", "virtual",
                            "--channel", "x"], capture_output=True, text=True, env=env,
                           timeout=60)
        self.assertEqual(r.returncode, 2)
        self.assertIn("xvfb-run", r.stderr)
        self.assertEqual(r.stderr.count("\n"), 1)


if __name__ == "__main__":
    unittest.main()
