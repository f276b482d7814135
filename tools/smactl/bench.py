#!/usr/bin/python3
"""smactl's long-run figures, printed (not asserted: a shared core decides
them): `plot` of an hour's CSV at the full 5 kHz control rate (seconds and
peak RSS of the plotting process), and `log` throughput in frames/s on a
candump log of sma_sim.

    SMA_SIM=build/host/host_sim/sma_sim tools/smactl/bench.py [--minutes 60] [--keep DIR]

The hour is 10 s of fig6.22 decoded by smactl, repeated with t_s running on
(18 million rows at 5 kHz, about 3 GB).
"""

import argparse
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SMACTL = os.path.join(HERE, "smactl.py")
PY = "/usr/bin/python3"


def child(args):
    """Run smactl in a child: (seconds, peak RSS of that child in MB, rc, stderr)."""
    t0 = time.monotonic()
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    r = subprocess.run([PY, SMACTL] + args, capture_output=True, text=True)
    dt = time.monotonic() - t0
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    # ru_maxrss of children is the largest of any child so far: run the
    # small jobs after the big one, or read it as an upper bound
    return dt, max(peak, before) / 1024.0, r.returncode, r.stderr


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--minutes", type=float, default=60.0)
    ap.add_argument("--keep", help="folder for the files (default: a temporary one)")
    a = ap.parse_args()
    sim = os.environ.get("SMA_SIM") or shutil.which("sma_sim")
    if not sim:
        sys.stderr.write("bench: set SMA_SIM to the sma_sim binary\n")
        return 2
    tmp = a.keep or tempfile.mkdtemp(prefix="smactl_bench_")
    try:
        log = os.path.join(tmp, "run60.log")
        subprocess.run([sim, "run", "--scenario", "fig6.22", "--duration", "60", "--candump",
                        log, "--quiet"], check=True)
        seg = os.path.join(tmp, "seg.csv")
        subprocess.run([PY, SMACTL, "log", "--candump", log, "-o", seg, "--quiet"],
                       check=True, capture_output=True)
        with open(seg) as f:
            head = f.readline()
            body = [l.split(",", 1) for l in f][:50000]     # 10 s at 5 kHz
        span = 10.0
        hour = os.path.join(tmp, "hour.csv")
        reps = int(round(a.minutes * 60.0 / span))
        t0 = time.monotonic()
        with open(hour, "w") as g:
            g.write(head)
            for k in range(reps):
                off = k * span
                g.write("".join("%.6f,%s" % (float(t) + off, rest) for t, rest in body))
        rows = reps * len(body)
        print("bench: wrote %s: %d rows (%.0f min at 5 kHz), %.2f GB in %.0f s" % (
            hour, rows, a.minutes, os.path.getsize(hour) / 1e9, time.monotonic() - t0))
        dt, rss, rc, err = child(["plot", hour, "-o", os.path.join(tmp, "hour.png"), "--quiet"])
        print("bench: plot of %.0f min: %.1f s, peak RSS %.0f MB, exit %d%s" % (
            a.minutes, dt, rss, rc, "" if rc == 0 else ": " + err.strip()))
        n = sum(1 for _ in open(log))
        dt, rss2, rc, err = child(["log", "--candump", log, "-o", os.path.join(tmp, "o.csv"),
                                   "--quiet"])
        print("bench: log of 60 s candump (%d frames): %.1f s, %.0f frames/s, exit %d" % (
            n, dt, n / dt, rc))
    finally:
        if not a.keep:
            shutil.rmtree(tmp, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
