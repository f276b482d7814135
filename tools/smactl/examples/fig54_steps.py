#!/usr/bin/python3
"""Thesis fig. 5.4 on a board through smactl's Python API: single-wire
force steps from a 0.01 N rest level to 1, 2 and 3 N (thesis 5.2.1;
host_sim/scenarios/fig5.4.scn), recorded and plotted.

    fig54_steps.py --interface socketcan --channel vcan1 --fd [--node 1] -o fig54.png
    fig54_steps.py --interface socketcan --channel vcan0 -o fig54.png   (classic CAN)
    fig54_steps.py --interface slcan --channel COM3 --bitrate 1000000 -o fig54.png

Against the simulator: `sma_sim run --can vcan0 ...` on one side (docs/socketcan.md),
this script on the other. The board must be calibrated (arming is refused
otherwise, docs/calibration.md). It arms the board, plays the waveform
program "step 0 0.01 1; step 0 1 2; step 0 0.01 4; ..." (the board plays it without bus
jitter), records the telemetry, disarms and plots force and reference,
error and heating power, and prints each step's rise time (to 98 %).
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from smactl import Board, Refused, UserError  # noqa: E402

# 1 s at rest, then each step held 2 s and 4 s back at rest (fig5.4.scn)
REST_N = 0.01
STEPS_N = (1.0, 2.0, 3.0)
PROGRAM = "; ".join(["step 0 %g 1" % REST_N] + [
    "step 0 %g 2; step 0 %g 4" % (f, REST_N) for f in STEPS_N])


def rise_times(t, f, ref):
    """Seconds from each step's start to 98 % of the step."""
    import numpy as np
    out = []
    up = np.flatnonzero((ref[1:] > ref[:-1] + 0.5))
    for i in up:
        target = ref[i + 1]
        after = np.flatnonzero((t > t[i]) & (f >= REST_N + 0.98 * (target - REST_N)))
        out.append((target, t[after[0]] - t[i + 1] if after.size else float("nan")))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--interface", default="socketcan", help="python-can interface")
    ap.add_argument("--channel", required=True)
    ap.add_argument("--fd", action="store_true")
    ap.add_argument("--bitrate", type=int)
    ap.add_argument("--node", type=int, default=1)
    ap.add_argument("-o", "--output", default="fig54.png", help=".png, .pdf or .svg")
    a = ap.parse_args(argv)
    total = 1.0 + 6.0 * len(STEPS_N)
    try:
        with Board(a.interface, a.channel, fd=a.fd, node=a.node, bitrate=a.bitrate) as b:
            b.disarm()
            b.mode("single")
            b.reference(REST_N)
            b.arm()
            try:
                b.waveform(PROGRAM, repeat=1)
                data = b.stream(total + 0.5, keepalive=0.2)
            finally:
                b.disarm()
    except (UserError, Refused) as exc:
        sys.stderr.write("fig54_steps: error: %s\n" % exc)
        return 2
    t = data["t_s"]
    if t.size < 100:
        sys.stderr.write("fig54_steps: error: %d telemetry rows: is the stream on "
                         "(smactl cmd rate TLM_FD 1, or TLM_FORCE on classic CAN)?\n" % t.size)
        return 1
    for target, tr in rise_times(t, data["fm_l_n"], data["f_ref_n"]):
        print("step to %g N: rise time %.3f s" % (target, tr))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    ax[0].plot(t, data["fm_l_n"], label="force (measured)")
    ax[0].plot(t, data["f_ref_n"], "k--", label="reference")
    ax[0].set_ylabel("Force (N)")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[1].plot(t, data["f_ref_n"] - data["fm_l_n"], color="tab:purple")
    ax[1].set_ylabel("Error (N)")
    ax[2].plot(t, data["p_l_w"], color="tab:red")
    ax[2].set_ylabel("Power (W)")
    ax[2].set_xlabel("Time (s)")
    fig.suptitle("fig. 5.4 steps, node %d on %s/%s" % (a.node, a.interface, a.channel))
    fig.tight_layout()
    fig.savefig(a.output)
    print("wrote %s (%d rows, %d frames lost)" % (a.output, t.size,
                                                  b.last_decoder.lost_total()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
