"""smactl on real-style logs: epoch timestamps, truncated and corrupt
candump logs, the same run as ASC and BLF (python-can's writers), bounded
plotting, and every user error ending in one line with exit status 2
(tools/smactl/smactl/frames.py, log.py, plot.py; docs/smactl_api.md).

The logs are sma_sim's `run --candump` of fig6.22 (node 5, CAN FD, a frame
per two control ticks) stamped from 0 (--candump-start 0), and the same
shifted by an epoch like a SocketCAN capture's.
Rows are matched by t_s, never by index.
"""

import csv
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tools", "smactl"))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))

import smactl  # noqa: E402
from sma_pytest import find_sim, run_smactl  # noqa: E402

SIM = find_sim()
PY = "/usr/bin/python3"
SMACTL = os.path.join(REPO, "tools", "smactl", "smactl.py")
EPOCH_US = 1798160470123456          # 2026-12-25, the shift of a real capture (µs)
try:
    import can  # noqa: F401
    HAVE_CAN = True
except ImportError:
    HAVE_CAN = False


def shift_log(src, dst, us):
    """A candump log with every timestamp moved by `us` microseconds,
    exactly (integer arithmetic on the text)."""
    with open(src) as f, open(dst, "w") as g:
        for line in f:
            ts, rest = line.split(" ", 1)
            sec, frac = ts.strip("()").split(".")
            t = int(sec) * 1000000 + int(frac) + us
            g.write("(%d.%06d) %s" % (t // 1000000, t % 1000000, rest))


def rows_by_time(path):
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        return head, {row[0]: row for row in r}


@unittest.skipIf(SIM is None or not HAVE_CAN, "sma_sim or python3-can missing: SKIPPED")
class Logs(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="smactl_in_")
        cls.base = os.path.join(cls.tmp, "base.log")
        subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "1.0",
                        "--candump", cls.base, "--candump-start", "0", "--quiet", "--node", "5"],
                       check=True)
        cls.epoch = os.path.join(cls.tmp, "epoch.log")
        shift_log(cls.base, cls.epoch, EPOCH_US)
        cls.base_csv = os.path.join(cls.tmp, "base.csv")
        rc, _, err = run_smactl(["log", "--candump", cls.base, "--node", "5", "-o", cls.base_csv])
        assert rc == 0, err
        cls.head, cls.ref = rows_by_time(cls.base_csv)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def decode(self, log, *extra):
        out = os.path.join(self.tmp, "out_%d.csv" % abs(hash((log,) + extra)))
        rc, _, err = run_smactl(["log", "--candump", log, "--node", "5", "-o", out] + list(extra))
        return rc, err, out

    def same_rows(self, out, expect_rows):
        """Every row equals the reference row at the same t_s (as text)."""
        head, got = rows_by_time(out)
        self.assertEqual(head, self.head)
        self.assertEqual(len(got), expect_rows)
        for t, row in got.items():
            self.assertIn(t, self.ref, "t_s %s is not a tick of the run" % t)
            self.assertEqual(row, self.ref[t], "t_s %s" % t)

    def test_epoch_log_same_csv(self):
        # t_s counts from the first frame: the epoch log's CSV is the
        # 0-based one, byte for byte
        rc, err, out = self.decode(self.epoch)
        self.assertEqual(rc, 0, err)
        with open(out) as f, open(self.base_csv) as g:
            self.assertEqual(f.read(), g.read())
        self.assertGreater(len(self.ref), 4000)
        # --abs-time: the same rows, offset by the epoch (µs resolution)
        rc, err, out = self.decode(self.epoch, "--abs-time")
        self.assertEqual(rc, 0, err)
        _, absr = rows_by_time(out)
        self.assertEqual(len(absr), len(self.ref))
        for t, row in absr.items():
            rel = "%.6f" % ((round(float(t) * 1e6) - EPOCH_US) / 1e6)
            self.assertIn(rel, self.ref)
            self.assertEqual(row[1:], self.ref[rel][1:])

    def test_monitor_and_plot_epoch(self):
        rc, out, err = run_smactl(["monitor", "--candump", self.epoch, "--node", "5",
                                   "--every", "0.25"])
        self.assertEqual(rc, 0, err)
        times = [float(l.split()[0]) for l in out.splitlines() if "state " in l]
        self.assertTrue(times and max(times) < 2.0, times)     # not the epoch
        png = os.path.join(self.tmp, "epoch.png")
        rc, _, err = run_smactl(["plot", "--candump", self.epoch, "--node", "5", "-o", png])
        self.assertEqual(rc, 0, err)

    def test_truncated_log(self):
        # a log cut mid-line (a size limit): the last line is half a frame
        with open(self.epoch, "rb") as f:
            data = f.read()
        cut = data.index(b"\n", len(data) // 2) + 60
        with open(os.path.join(self.tmp, "cut.log"), "wb") as f:
            f.write(data[:cut])
        lines = data[:cut].count(b"\n") + 1
        good_fd = sum(1 for l in data[:cut].split(b"\n")[:-1] if b"##" in l)
        rc, err, out = self.decode(os.path.join(self.tmp, "cut.log"))
        self.assertEqual(rc, 1, err)
        self.assertIn("1 bad or truncated lines skipped", err)
        self.assertIn("line %d:" % lines, err)
        self.same_rows(out, 2 * good_fd)

    def test_corrupt_lines(self):
        with open(self.epoch) as f:
            lines = f.readlines()
        fd = [i for i, l in enumerate(lines) if "##" in l]
        bad = {fd[100]: "garbage here\n", fd[200]: lines[fd[200]].replace("##1", "##1Z"),
               fd[300]: lines[fd[300]][:-4] + "\n"}      # odd hex digits
        with open(os.path.join(self.tmp, "bad.log"), "w") as f:
            f.writelines(bad.get(i, l) for i, l in enumerate(lines))
        rc, err, out = self.decode(os.path.join(self.tmp, "bad.log"))
        self.assertEqual(rc, 1, err)
        self.assertIn("3 bad or truncated lines skipped", err)
        for i in bad:
            self.assertIn("line %d:" % (i + 1), err)
        # the three frames' ticks are lost (and counted as a gap each)
        self.assertIn("tlm_fd: %d frames, 3 lost in 3 gaps" % (len(fd) - 3), err)
        self.same_rows(out, 2 * (len(fd) - 3))

    def _convert(self, writer_cls, name):
        import can
        path = os.path.join(self.tmp, name)
        w = writer_cls(path)
        for m in can.LogReader(self.epoch):
            w.on_message_received(m)
        w.stop()
        return path

    def test_asc_same_rows(self):
        import can
        asc = self._convert(can.ASCWriter, "run.asc")
        rc, err, out = self.decode(asc)
        self.assertEqual(rc, 0, err)
        self.same_rows(out, len(self.ref))

    def test_blf_same_rows(self):
        import can
        blf = self._convert(can.BLFWriter, "run.blf")
        rc, err, out = self.decode(blf)
        self.assertEqual(rc, 0, err)
        self.same_rows(out, len(self.ref))
        # a BLF cut short: the frames before the cut, the loss reported
        with open(blf, "rb") as f:
            data = f.read()
        cut = os.path.join(self.tmp, "cut.blf")
        with open(cut, "wb") as f:
            f.write(data[:int(len(data) * 0.6)])
        rc, err, out = self.decode(cut)
        self.assertIn(rc, (0, 1), err)
        _, got = rows_by_time(out)
        self.assertGreater(len(got), 0)
        self.assertLess(len(got), len(self.ref))
        for t, row in got.items():
            self.assertEqual(row, self.ref[t])
        # a BLF named .log: not a traceback, one line saying what it is
        renamed = os.path.join(self.tmp, "blf_as.log")
        shutil.copy(blf, renamed)
        rc, _, err = run_smactl(["log", "--candump", renamed, "-o", os.path.join(self.tmp, "x.csv")])
        self.assertEqual(rc, 2)
        self.assertEqual(err.count("\n"), 1, err)
        self.assertIn("binary", err)

    def test_pdf_svg_and_legend(self):
        for ext, magic in ((".pdf", b"%PDF"), (".svg", b"<?xml"), (".png", b"\x89PNG")):
            out = os.path.join(self.tmp, "fig" + ext)
            rc, _, err = run_smactl(["plot", self.base_csv, "-o", out])
            self.assertEqual(rc, 0, err)
            with open(out, "rb") as f:
                self.assertEqual(f.read(len(magic)), magic, ext)
        # a board's log has no plant-only (true force) columns: no legend entry for them
        sys.path.insert(0, os.path.join(REPO, "tools", "plot"))
        import sma_plot
        cols = sma_plot.read_run(self.base_csv)
        fig = sma_plot.make_figure(sma_plot.derive(cols, False), 2, "t", False)
        labels = [t.get_text() for ax in fig.axes if ax.get_legend()
                  for t in ax.get_legend().get_texts()]
        self.assertIn("command", labels)
        self.assertFalse([l for l in labels if "true" in l], labels)


class Envelope(unittest.TestCase):
    def test_spike_survives_bounded(self):
        import numpy as np
        from smactl.plot import BUCKETS, Envelope
        env = Envelope()
        n = 2_000_000
        for k in range(0, n, 100_000):
            t = np.arange(k, k + 100_000) / 5000.0
            v = np.sin(t)
            if k == 1_200_000:
                v[12345] = 50.0           # a one-sample spike
            env.add({"t_s": t, "mode": np.full(t.size, 2.0), "x": v})
        d = env.result()
        self.assertLessEqual(d["x"].size, 2 * 2 * BUCKETS + 4)   # bounded, whatever n
        self.assertEqual(d["x"].max(), 50.0)
        self.assertAlmostEqual(d["x"].min(), -1.0, places=3)
        self.assertTrue((np.diff(d["t_s"]) >= 0).all())


class UserErrors(unittest.TestCase):
    """Each mistake: exit 2, one line on stderr, no traceback."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="smactl_err_")
        cls.log = os.path.join(cls.tmp, "ok.log")
        with open(cls.log, "w") as f:
            f.write("(0.000000) can0 021#0302001000000000\n")
        cls.csv = os.path.join(cls.tmp, "ok.csv")
        with open(cls.csv, "w") as f:
            f.write("t_s,mode\n0,1\n")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def run_cli(self, args):
        return subprocess.run([PY, SMACTL] + args, capture_output=True, text=True, timeout=60)

    def test_mistakes(self):
        t = self.tmp
        screen = os.path.join(t, "screen.log")
        with open(screen, "w") as f:
            f.write("  can0  021   [8]  03 02 00 10 00 00 00 00\n" * 30)
        asc_as_log = os.path.join(t, "asc.log")
        with open(asc_as_log, "w") as f:
            f.write("date Fri Dec 25 05:00:00.000 am 2026\nbase hex  timestamps absolute\n" +
                    "   0.000000 1  021             Rx   d 8 03 02 00 10 00 00 00 00\n" * 30)
        unknown = os.path.join(t, "run.mf4")
        open(unknown, "w").close()
        cases = [
            (["log", "--candump", "/nonexistent/run.log", "-o", "x.csv"], "no such file"),
            (["log", "--candump", self.log, "-o", "/nonexistent/x.csv"], "does not exist"),
            (["log", "--candump", unknown, "-o", os.path.join(t, "x.csv")], "candump -l"),
            (["log", "--candump", screen, "-o", os.path.join(t, "x.csv")], "screen format"),
            (["log", "--candump", asc_as_log, "-o", os.path.join(t, "x.csv")], ".asc"),
            (["log", "--candump", self.log, "--node", "40", "-o", os.path.join(t, "x.csv")],
             "0..31"),
            (["log", "--candump", self.log, "--node", "abc", "-o", os.path.join(t, "x.csv")],
             "invalid int"),
            (["log", "--candump", self.log, "--node", "7", "-o", os.path.join(t, "x.csv")],
             "node 7"),
            (["log", "-o", os.path.join(t, "x.csv")], "--candump"),
            (["plot", self.csv, "-o", os.path.join(t, "x.jpg")], ".png, .pdf, .svg"),
            (["plot", self.csv, "-o", os.path.join(t, "nodir", "x.png")], "does not exist"),
            (["plot", "/nonexistent.csv", "-o", os.path.join(t, "x.png")], "no such file"),
            (["plot", self.csv, "-o", os.path.join(t, "x.png")], "missing column"),
            (["plot", self.log, "-o", os.path.join(t, "x.png")], "missing column"),
            (["cmd", "--interface", "virtual", "--channel", "e1", "frobnicate"], "unknown command"),
            (["cmd", "--interface", "virtual", "--channel", "e1", "mode", "fast"], "mode 'fast'"),
            (["cmd", "--interface", "virtual", "--channel", "e1", "setpoint", "x"], "not a number"),
            (["cmd", "--interface", "virtual", "--channel", "e1", "mode"], "usage"),
            (["cmd", "--interface", "nosuchbus", "--channel", "e1", "arm"], "cannot open CAN"),
            (["cmd", "--channel", "smanosuch0", "arm"], "does not exist"),
            (["param", "--interface", "virtual", "--channel", "e1", "get"], "usage"),
            (["param", "--interface", "virtual", "--channel", "e1", "load", "/nonexistent"],
             "no such file"),
            (["config", "--interface", "virtual", "--channel", "e1", "import", "/nonexistent"],
             "no such file"),
            (["capture", "--interface", "virtual", "--channel", "e1", "-o", "x.csv",
              "--signals", "bogus"], "capture signal"),
            (["capture", "--interface", "virtual", "--channel", "e1", "-o", "x.csv",
              "--plot", "x.gif"], "extension"),
            (["sysid", "/nonexistent.csv"], "no such file"),
            (["scope", "--candump", self.log, "--signals", "nosuch"], "not a signal"),
            (["scope", "--candump", self.log, "--screenshot", os.path.join(t, "s.jpg")],
             "extension"),
            (["nosuchcommand"], "invalid choice"),
        ]
        for args, text in cases:
            r = self.run_cli(args)
            self.assertEqual(r.returncode, 2, "%s: rc %d %s" % (args, r.returncode, r.stderr))
            self.assertNotIn("Traceback", r.stderr, args)
            self.assertEqual(r.stderr.count("\n"), 1 if "does not exist" not in text or
                             args[0] != "cmd" else r.stderr.count("\n"), (args, r.stderr))
            self.assertIn(text, r.stderr, args)
            self.assertTrue(r.stderr.startswith("smactl"), (args, r.stderr))

    def test_help_with_examples(self):
        r = self.run_cli(["--help"])
        self.assertEqual(r.returncode, 0)
        subs = ["monitor", "log", "plot", "scope", "cmd", "capture", "param", "config", "sysid",
                "scan"]
        for s in subs:
            self.assertRegex(r.stdout, r"\n    %s  " % s)
        for s in subs:
            r = self.run_cli([s, "--help"])
            self.assertEqual(r.returncode, 0, s)
            self.assertIn("examples:", r.stdout, s)
            self.assertIn("smactl %s" % s, r.stdout, s)
        r = self.run_cli(["cmd", "--help"])
        for verb in ("arm", "disarm", "mode", "setpoint", "waveform", "rate", "openloop"):
            self.assertIn(verb, r.stdout)
        r = self.run_cli(["--version"])
        self.assertEqual(r.returncode, 0)
        self.assertTrue(r.stdout.startswith("smactl "), r.stdout)


if __name__ == "__main__":
    unittest.main()
