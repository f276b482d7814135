#!/usr/bin/env python3
"""sma_sim's --candump log read by can-utils' log2asc (host_sim/can_dump.h):
the log's stamps are candump -l's epoch time, so log2asc writes one ASC
header (the start's date) and every frame at its log stamp minus the
log's first, to the microsecond. A log stamped near 0 (the stamps before
--candump-start existed) gives log2asc a header per frame for the whole
first second.

    SMA_SIM=build/host/host_sim/sma_sim /usr/bin/python3 tests/host_sim/test_candump_log2asc.py

Exit 77 (CTest SKIP) when log2asc is not installed (can-utils, tools/setup.sh).
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))
from sma_pytest import find_sim  # noqa: E402

SIM = find_sim()
# Microseconds in the start, and 2 s of run: the seconds roll over mid-log
# with a borrow in log2asc's microsecond subtraction (0.345679 s in).
START = "1700000000.654321"
START_US = 1700000000654321
DURATION_S = 2.0
STAMP = re.compile(r"^\((\d+)\.(\d{6})\) (\S+) ([0-9A-F]{3})#")
ASC_FRAME = re.compile(r"^\s+(\d+\.\d{6}) (.*)$")


def log_stamps(path):
    """(stamp in us, id) of every line of a candump log."""
    out = []
    with open(path) as f:
        for line in f:
            m = STAMP.match(line)
            if m is None:
                raise AssertionError("%s: not a candump -l line: %r" % (path, line))
            out.append((int(m.group(1)) * 1000000 + int(m.group(2)), int(m.group(4), 16)))
    return out


def run_sim(*args):
    p = subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "%g" % DURATION_S,
                        "--quiet"] + list(args), capture_output=True, text=True, timeout=120)
    if p.returncode != 0:
        raise AssertionError("sma_sim run %s: exit %d: %s" % (args, p.returncode, p.stderr))


@unittest.skipIf(SIM is None, "sma_sim not found (set SMA_SIM)")
class Log2Asc(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="log2asc_")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def convert(self, mode):
        log = os.path.join(self.tmp, mode + ".log")
        asc = os.path.join(self.tmp, mode + ".asc")
        run_sim("--can-mode", mode, "--candump", log, "--candump-start", START)
        # TZ=UTC: the header's date is ctime() of the first stamp
        p = subprocess.run(["log2asc", "-I", log, "-O", asc, "can0"], capture_output=True,
                           text=True, env=dict(os.environ, TZ="UTC"), timeout=120)
        self.assertEqual(p.returncode, 0, p.stderr)
        with open(asc) as f:
            return log_stamps(log), f.read().splitlines()

    def check(self, mode):
        stamps, asc = self.convert(mode)
        self.assertEqual(stamps[0][0], START_US, "the first frame (t = 0) carries the start")
        self.assertGreater(stamps[-1][0] - START_US, 1900000, "the run crosses a second")
        dates = [line for line in asc if line.startswith("date ")]
        want = time.strftime("%a %b %e %H:%M:%S %Y", time.gmtime(START_US // 1000000))
        self.assertEqual(dates, ["date " + want], "ASC headers")
        times = []
        for line in asc:
            m = ASC_FRAME.match(line)
            if m:
                times.append(round(float(m.group(1)) * 1e6))
        self.assertEqual(len(times), len(stamps), "frames in the ASC vs in the log")
        bad = [(k, t, s - START_US) for k, (t, (s, _)) in enumerate(zip(times, stamps))
               if t != s - START_US]
        self.assertEqual(bad[:5], [], "(frame, ASC time us, log stamp - start us)")
        sys.stderr.write("\nlog2asc %s: %d frames over %.6f s, 1 header, every time equal to "
                         "the log's minus the start\n" % (mode, len(times), times[-1] / 1e6))

    def test_fd_log(self):
        self.check("fd")

    def test_classic_log(self):
        self.check("classic")

    def test_fixed_start_reproducible(self):
        a, b = os.path.join(self.tmp, "a.log"), os.path.join(self.tmp, "b.log")
        run_sim("--candump", a, "--candump-start", START)
        run_sim("--candump", b, "--candump-start", START)
        with open(a, "rb") as fa, open(b, "rb") as fb:
            self.assertEqual(fa.read(), fb.read())

    def test_default_start_is_the_wall_clock(self):
        log = os.path.join(self.tmp, "wall.log")
        t0 = time.time()
        run_sim("--candump", log)
        t1 = time.time()
        first = log_stamps(log)[0][0] / 1e6
        self.assertGreaterEqual(first, t0 - 0.001)
        self.assertLessEqual(first, t1 + 0.001)


if __name__ == "__main__":
    if shutil.which("log2asc") is None:
        sys.stderr.write("test_candump_log2asc: SKIPPED: log2asc not found "
                         "(apt-get install can-utils; tools/setup.sh)\n")
        sys.exit(77)
    unittest.main(verbosity=2)
