#!/usr/bin/env python3
"""smactl's decode rate (>= 20 000 frames/s on one core, docs/protocol.md
"smactl"): sma_sim writes 10 s of fig6.22 as a candump log (CAN FD, full
rate, and classic, 1 kHz streams); the frames are read into memory first,
then fed through smactl's Decoder (the code `smactl log`, `monitor` and `plot` run), timed
with the process CPU clock so a busy machine does not make it look slower.

Prints the figure; it checks that every frame decoded into the right number
of rows, not a time: the rate is a measurement (docs/protocol.md lists it).

    SMA_SIM=build/host/host_sim/sma_sim bench_decode.py
"""

import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tools", "smactl"))
sys.path.insert(0, os.path.join(REPO, "proto"))

import protocol  # noqa: E402
import smactl  # noqa: E402

DURATION_S = 10.0
RATE_HZ = 5000


def bench(sim, mode, tmp):
    log = os.path.join(tmp, "%s.log" % mode)
    subprocess.run([sim, "run", "--scenario", "fig6.22", "--duration", "%g" % DURATION_S,
                    "--candump", log, "--can-mode", mode, "--quiet"], check=True)
    frames = list(smactl.read_candump(log))
    proto = protocol.Protocol()
    best = None
    for _ in range(3):          # best of 3: the figure a free core gives
        dec = smactl.Decoder(proto, 1, RATE_HZ)
        rows = 0
        t0 = time.process_time()
        for ts, cid, data, _fd in frames:
            rows += len(dec.feed(ts, cid, data))
        dt = time.process_time() - t0
        best = dt if best is None else min(best, dt)
    want = int(DURATION_S * RATE_HZ) if mode == "fd" else int(DURATION_S * 1000)
    if rows != want or dec.lost_total() != 0 or dec.unknown != 0:
        sys.stderr.write("bench_decode: %s: %d rows (want %d), %d lost, %d unknown\n"
                         % (mode, rows, want, dec.lost_total(), dec.unknown))
        return None
    rate = len(frames) / best
    print("bench_decode: %-7s %6d frames -> %6d rows in %.3f s CPU: %8.0f frames/s "
          "(%.0f rows/s) on one core" % (mode, len(frames), rows, best, rate, rows / best))
    return rate


def main():
    sim = os.environ.get("SMA_SIM")
    if not sim or not os.access(sim, os.X_OK):
        sys.stderr.write("bench_decode: error: set SMA_SIM to the sma_sim binary\n")
        return 2
    with tempfile.TemporaryDirectory(prefix="sma_bench_") as tmp:
        rates = [bench(sim, m, tmp) for m in ("fd", "classic")]
    if None in rates:
        return 1
    print("bench_decode: docs/protocol.md asks >= 20000 frames/s: FD %s, classic %s" % (
        "met" if rates[0] >= 20000 else "NOT met", "met" if rates[1] >= 20000 else "NOT met"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
