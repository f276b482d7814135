#!/usr/bin/env python3
"""The Python API's example and a live `smactl log` against host_sim's
virtual board on a real SocketCAN bus (docs/socketcan.md, docs/smactl_api.md).

Through tools/vm/run.sh (natively where this kernel has vcan, else in the
small qemu VM), on the classic bus (SMA_CAN_CLASSIC), one boot:

  - `sma_sim run --can vcan0 --can-mode classic --scenario fig5.4` (the
    scenario's set-up: pulley locked, anti-slack and anti-overload off;
    tlm_force and tlm_power at 200 Hz, tlm_pos off, so that two Python
    readers under TCG keep up), candump -L recording the bus;
  - tools/smactl/examples/fig54_steps.py --interface socketcan --channel
    vcan0 -o fig54.png: arms the board, plays fig. 5.4's steps as a
    waveform program, records, plots, prints each step's rise time;
  - while it streams (after its DISARM, ARM and first KEEPALIVE are on the
    bus): `smactl log --channel vcan0 --duration 4 -o live.csv`.

On the host, the checks:
  - the example exits 0; fig54.png is a PNG (signature, > 20 kB) that
    decodes to an image that is not blank; it prints three rise times, to
    1, 2 and 3 N, each within RISE_TOL of the thesis's (simulated) 0.1 /
    0.2 / 0.33 s; the same rise times from candump's frames on the board's
    own ticks (tlm_force's sequence counter) printed beside them;
  - live.csv: t_s strictly increasing; its rows are consecutive tlm_force
    frames of candump's log (sequence and values), none lost; t_s of every
    row equals the frame's candump stamp minus the stamp of the first frame
    smactl read, within STAMP_TOL; that first frame is on candump's log, and
    no tlm_force frame lies between it and the first row (so t_s[0] is
    "near 0": at most one stream gap); the rows span LOG_S within SPAN_TOL;
  - `smactl plot live.csv -o live.png` exits 0 and writes a PNG.

    SMA_SIM=build/host/host_sim/sma_sim /usr/bin/python3 tests/socketcan/test_example.py
    [SMA_SOCKETCAN_OUT=DIR] [SMA_SOCKETCAN_REUSE=1: re-check DIR, no bus]

Exit 77 (CTest SKIP) when run.sh finds neither vcan nor a VM.
"""

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
SMACTL = os.path.join(REPO, "tools", "smactl", "smactl.py")
EXAMPLE = os.path.join(REPO, "tools", "smactl", "examples", "fig54_steps.py")
PY = "/usr/bin/python3"
sys.path.insert(0, os.path.join(REPO, "proto"))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))
from sma_pytest import candump_frames  # noqa: E402

NODE = 1
DIV = 25                 # tlm_force, tlm_power at 5000 / 25 = 200 Hz
RATE_HZ = 5000.0
STREAMS = "tlm_force=%d,tlm_power=%d,tlm_pos=0" % (DIV, DIV)
LOG_S = 4.0              # smactl log --duration
CMD_FUNC, FORCE_FUNC, HB_FUNC = 0x10, 0x08, 0x01

# Thesis 5.2.1, fig. 5.4 (a), simulated: 0-98 % rise of single-wire steps
# from 0.01 N (host_sim/scenarios/fig5.4.scn); host_sim's own run on every
# tick gives 0.097 / 0.202 / 0.325 s (docs/results.md).
THESIS_RISE = {1.0: 0.10, 2.0: 0.20, 3.0: 0.33}
# The example's rise times are differences of two frames' bus stamps at
# 200 Hz: each end is quantized to the 5 ms stream period (10 ms together),
# and sma_sim's real-time pacing under TCG delays frames by a varying
# amount (test_bus measured lags up to 181 ms, mostly in the first second;
# within one rise the lag changes by a few tens of ms at most). The thesis's
# own simulated-measured spread is 0.04 s (3 N: 0.33 vs 0.29 s). Hence
# 0.05 s: the thesis's spread, with the quantization inside it; a wrong
# plant, loop or time base (a 1 N step at 0.2 s, a 2x time scale) is far out.
# Measured here: 0.096 / 0.205 / 0.326 s.
RISE_TOL = 0.05
# On the board's ticks (candump's frames, tlm_force's sequence): only the
# 5 ms stream period at each end, against host_sim's own 0.097 / 0.202 /
# 0.325 s, which are within 5 ms of the thesis's values: 0.015 s.
TICK_RISE_TOL = 0.015
# t_s against candump: both readers get the kernel's one receive stamp of
# each frame (skb tstamp, set once per frame on vcan); candump prints it in
# us, smactl rounds t_s to the us: 1 us each.
STAMP_TOL = 2e-6
# smactl log reads LOG_S s of monotonic time from its first read; its rows
# span less by the backlog Python has not read when the time is up (its
# socket queue under TCG with the example also reading) plus up to one
# stream period at each end (5 ms). Measured here, in the VM: 3.999 s. The
# bound allows a backlog of 0.3 s: sma_sim's own frames lag their ticks by
# up to 181 ms under TCG (test_bus), a reader as much again.
SPAN_TOL = 0.3


def _stop(p, sig=signal.SIGTERM, timeout=30):
    if p.poll() is None:
        p.send_signal(sig)
    try:
        p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()


def _wait_frames(iface, cid, n, timeout):
    """candump -n N on one id: True once N frames came, False after timeout s."""
    try:
        r = subprocess.run(["candump", "-n", str(n), "%s,%03X:7FF" % (iface, cid)],
                           capture_output=True, timeout=timeout)
        return r.returncode == 0
    except subprocess.TimeoutExpired:
        return False


def inside(out):
    sim = os.environ["SMA_SIM"]
    iface = os.environ.get("SMA_CAN_CLASSIC", "vcan0")
    ev = {"iface": iface}
    for f in ("fig54.png", "live.csv"):
        if os.path.exists(os.path.join(out, f)):
            os.unlink(os.path.join(out, f))
    dump_f = open(os.path.join(out, "bus.log"), "w")
    dump = subprocess.Popen(["candump", "-L", "-r", str(8 << 20), iface], stdout=dump_f,
                            stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    board = subprocess.Popen([sim, "run", "--scenario", "fig5.4", "--duration", "400",
                              "--can", iface, "--can-mode", "classic", "--stream", STREAMS,
                              "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ex = None
    try:
        ev["up"] = _wait_frames(iface, (HB_FUNC << 5) | NODE, 1, 60)
        t = time.time()
        ex_out = open(os.path.join(out, "example.out"), "w")
        ex_err = open(os.path.join(out, "example.err"), "w")
        # matplotlib's cache in the scratch directory (the guest's $HOME is
        # the host's, read-only)
        env = dict(os.environ, MPLCONFIGDIR=os.environ.get("TMPDIR", "/tmp"))
        ex = subprocess.Popen([PY, EXAMPLE, "--interface", "socketcan", "--channel", iface,
                               "--node", str(NODE), "-o", os.path.join(out, "fig54.png")],
                              stdout=ex_out, stderr=ex_err, env=env)
        # DISARM, ARM, then the stream's first KEEPALIVE (the mode and the
        # set-point are other messages): the example is recording.
        ev["streaming"] = _wait_frames(iface, (CMD_FUNC << 5) | NODE, 3, 120)
        ev["example_streaming_after_s"] = time.time() - t
        t = time.time()
        try:
            p = subprocess.run([PY, SMACTL, "log", "--channel", iface, "--node", str(NODE),
                                "--duration", "%g" % LOG_S, "--quiet",
                                "-o", os.path.join(out, "live.csv")],
                               capture_output=True, text=True, timeout=120)
            ev["log"] = {"rc": p.returncode, "out": p.stdout, "err": p.stderr}
        except subprocess.TimeoutExpired:
            ev["log"] = {"rc": "timeout", "out": "", "err": ""}
        ev["log_wall_s"] = time.time() - t
        try:
            ev["example_rc"] = ex.wait(timeout=200)
        except subprocess.TimeoutExpired:
            ev["example_rc"] = "timeout"
        ev["example_wall_s"] = time.time() - t + ev["example_streaming_after_s"]
        ex_out.close()
        ex_err.close()
    finally:
        if ex is not None and ex.poll() is None:
            ex.kill()
        _stop(board)
        ev["sim_rc"] = board.returncode
        ev["sim_err"] = board.stderr.read().decode(errors="replace")[-2000:]
        time.sleep(0.3)
        _stop(dump, signal.SIGINT, 10)
        dump_f.close()
    with open(os.path.join(out, "example.json"), "w") as f:
        json.dump(ev, f, indent=1)
    return 0


def png_ok(path, what, expect):
    ok = os.path.exists(path)
    size = os.path.getsize(path) if ok else 0
    with open(path, "rb") if ok else open(os.devnull, "rb") as f:
        sig = f.read(8)
    expect(ok and sig == b"\x89PNG\r\n\x1a\n" and size > 20000,
           "%s is a PNG of %d bytes (> 20 kB)" % (what, size))
    if not (ok and sig == b"\x89PNG\r\n\x1a\n"):
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.image
    import numpy as np
    img = matplotlib.image.imread(path)[..., :3]
    # pixels not background (the figure's white): the axes, lines, labels
    ink = float(np.mean(np.any(img < 0.9, axis=-1)))
    colours = len(np.unique((img * 255).astype(np.uint8).reshape(-1, 3), axis=0))
    expect(img.shape[0] > 300 and img.shape[1] > 400 and ink > 0.01 and colours > 10,
           "%s decodes to %dx%d px, %.1f %% not white, %d colours (not blank)" % (
               what, img.shape[1], img.shape[0], 100 * ink, colours))


def check(out):
    import protocol
    import numpy as np
    proto = protocol.Protocol()
    with open(os.path.join(out, "example.json")) as f:
        ev = json.load(f)
    fails = []

    def expect(ok, what):
        print("test_example: %s %s" % ("ok  " if ok else "FAIL", what))
        if not ok:
            fails.append(what)

    print("test_example: example on the bus after %.1f s, log took %.1f s, example %.1f s" % (
        ev.get("example_streaming_after_s", -1), ev.get("log_wall_s", -1),
        ev.get("example_wall_s", -1)))
    expect(ev["up"], "the board's heartbeat on %s" % ev["iface"])
    ex_out = open(os.path.join(out, "example.out")).read()
    ex_err = open(os.path.join(out, "example.err")).read()
    print("test_example: fig54_steps.py printed:\n" + ex_out + ex_err)
    expect(ev["streaming"], "the example sent DISARM, ARM and a KEEPALIVE")
    expect(ev["example_rc"] == 0, "fig54_steps.py exit status %s" % ev["example_rc"])
    png_ok(os.path.join(out, "fig54.png"), "fig54.png", expect)
    printed = {float(m.group(1)): float(m.group(2)) for m in
               re.finditer(r"step to ([0-9.]+) N: rise time ([0-9.nan]+) s", ex_out)}

    # the same rises on the board's ticks, from candump's frames
    fr = [(t, i, bytes.fromhex(d)) for t, i, d in candump_frames(os.path.join(out, "bus.log"))]
    fcid = (FORCE_FUNC << 5) | NODE
    force = [(t, proto.decode(c, d)[1]) for t, c, d in fr if c == fcid]
    seq = np.array([v["seq"] for _, v in force], dtype=int)
    ticks = np.concatenate([[0], np.cumsum((np.diff(seq) - 1) % 256 + 1)]) * DIV
    lost = int(np.sum((np.diff(seq) - 1) % 256)) if seq.size > 1 else 0
    ref = np.array([v["f_ref"] for _, v in force])
    fm = np.array([v["fm_l"] for _, v in force])
    tick_rise = {}
    for i in np.flatnonzero(ref[1:] > ref[:-1] + 0.5):
        target = ref[i + 1]
        hit = np.flatnonzero((np.arange(ref.size) > i) & (fm >= 0.01 + 0.98 * (target - 0.01)))
        tick_rise[round(float(target), 3)] = ((ticks[hit[0]] - ticks[i + 1]) / RATE_HZ
                                              if hit.size else float("nan"))
    print("test_example: candump: %d tlm_force frames, %d lost (sequence gaps)" % (
        len(force), lost))
    expect(sorted(printed) == [1.0, 2.0, 3.0], "the example printed rise times to 1, 2, 3 N: %s"
           % sorted(printed))
    for target, thesis in sorted(THESIS_RISE.items()):
        r = printed.get(target, float("nan"))
        rt = tick_rise.get(target, float("nan"))
        expect(abs(r - thesis) <= RISE_TOL,
               "%g N step: rise %.3f s printed (bus stamps), thesis %.2f s, |diff| %.3f <= %.3f"
               % (target, r, thesis, abs(r - thesis), RISE_TOL))
        expect(abs(rt - thesis) <= TICK_RISE_TOL,
               "%g N step: rise %.3f s on the board's ticks (candump), thesis %.2f s, "
               "|diff| %.3f <= %.3f" % (target, rt, thesis, abs(rt - thesis), TICK_RISE_TOL))

    # --- the live log
    lg = ev["log"]
    print("test_example: smactl log (rc %s): %s" % (lg["rc"], lg["err"].strip()))
    expect(lg["rc"] == 0, "smactl log --duration %g exit status %s" % (LOG_S, lg["rc"]))
    rows = []
    path = os.path.join(out, "live.csv")
    if os.path.exists(path):
        with open(path) as f:
            rows = list(csv.DictReader(f))
    expect(len(rows) > 0.8 * LOG_S * RATE_HZ / DIV, "live.csv: %d rows (%.0f expected)" % (
        len(rows), LOG_S * RATE_HZ / DIV))
    if len(rows) < 2:
        return 1
    ts = np.array([float(r["t_s"]) for r in rows])
    dts = np.diff(ts)
    expect(bool(np.all(dts > 0)), "t_s strictly increasing (smallest step %.6f s, largest %.6f s)"
           % (dts.min(), dts.max()))
    # rows -> consecutive tlm_force frames on candump's log
    rseq = [int(r["seq"]) for r in rows]
    rfm = np.array([float(r["fm_l_n"]) for r in rows])
    fseq = [v["seq"] for _, v in force]
    ffm = np.array([v["fm_l"] for _, v in force])
    n = len(rows)
    starts = [j for j in range(len(force) - n + 1)
              if fseq[j:j + n] == rseq and np.all(np.abs(ffm[j:j + n] - rfm) <= 1e-3)]
    expect(len(starts) == 1, "the rows are %d consecutive tlm_force frames of candump's log "
           "(sequence and fm_l): %d match%s" % (n, len(starts), "" if len(starts) == 1 else "es"))
    if len(starts) != 1:
        return 1
    j = starts[0]
    stamps = np.array([t for t, _ in force[j:j + n]])
    first = stamps[0] - ts[0]          # the stamp of the first frame smactl read
    near = [t for t, _, _ in fr if abs(t - first) <= STAMP_TOL]
    between = [t for t, _ in force if first + STAMP_TOL < t < stamps[0] - STAMP_TOL]
    gaps = np.diff([t for t, _ in force])
    expect(len(near) >= 1 and not between,
           "t_s[0] = %.6f s: smactl's first frame is on candump's log at that offset, no "
           "tlm_force frame before the first row (largest tlm_force gap on the bus %.3f s)"
           % (ts[0], gaps.max()))
    d = ts - (stamps - first)
    expect(float(np.max(np.abs(d))) <= STAMP_TOL,
           "t_s - (candump stamp - first stamp): worst %.1f us over %d rows (<= %.0f us)"
           % (1e6 * np.max(np.abs(d)), n, 1e6 * STAMP_TOL))
    span = ts[-1] - ts[0]
    expect(abs(span - LOG_S) <= SPAN_TOL, "the rows span %.3f s of bus time, --duration %g "
           "(|diff| %.3f <= %.2f)" % (span, LOG_S, abs(span - LOG_S), SPAN_TOL))
    # --- smactl plot on the host
    png = os.path.join(out, "live.png")
    if os.path.exists(png):
        os.unlink(png)
    p = subprocess.run([PY, SMACTL, "plot", path, "-o", png, "--quiet"], capture_output=True,
                       text=True, timeout=300)
    expect(p.returncode == 0, "smactl plot live.csv -o live.png: exit status %d %s" % (
        p.returncode, p.stderr.strip()))
    png_ok(png, "live.png", expect)
    print("test_example: %s" % ("FAIL (%d)" % len(fails) if fails else "PASS"))
    return 1 if fails else 0


def main():
    from sma_pytest import vm_main
    return vm_main("test_example", __file__, inside, check, "example.json", 360)


if __name__ == "__main__":
    sys.exit(main())
