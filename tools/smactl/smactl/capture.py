"""smactl capture: the board's capture buffer (every tick of up to 3
signals around a trigger) read out to CSV (docs/protocol.md capture_cfg)."""

import csv
import sys
import time

from .common import PROG, AtomicFile, UserError, check_output, fmt, save_figure, PLOT_EXTS

CAP_TO_FD = {"F_REF": "f_ref", "FM_L": "fm_l", "FM_R": "fm_r", "FRAW_L": "fraw_l",
             "FRAW_R": "fraw_r", "THETA": "theta", "THETA_REF": "theta_ref", "P_L": "p_l",
             "P_R": "p_r", "P_DIFF": "p_diff", "I_L": "i_l", "I_R": "i_r", "R_L": "r_l",
             "R_R": "r_r"}
TRIGGERS = "immediate | fault | rising:SIGNAL:LEVEL | falling:SIGNAL:LEVEL"


def cap_signal(proto, name):
    """(enum value, tlm_fd Signal) of a capture signal name like fm_l."""
    key = name.strip().upper()
    if key not in CAP_TO_FD:
        raise UserError("capture signal %r: one of %s" % (
            name, ", ".join(v for v in CAP_TO_FD.values())))
    sig = [x for x in proto.by_name["tlm_fd"].samples[0] if x.base == CAP_TO_FD[key]][0]
    return proto.enums["cap_sig"][key], sig


def capture_setup(proto, signals, trigger, pre, div, pace):
    names = [x.strip() for x in signals if x.strip()]
    trig = trigger.split(":")
    kind = trig[0].upper()
    if kind not in proto.enums["cap_trig"]:
        raise UserError("--trigger %r: %s" % (trigger, TRIGGERS))
    level = 0
    if kind in ("RISING", "FALLING"):
        if len(trig) != 3:
            raise UserError("--trigger %s needs SIGNAL:LEVEL (e.g. %s:fm_l:2.5)" % (
                trig[0], trig[0]))
        # the board's level trigger watches the first signal: put it first
        tname = trig[1].strip().lower()
        names = [tname] + [n for n in names if n.lower() != tname]
        _, ts = cap_signal(proto, tname)
        try:
            lv = float(trig[2])
        except ValueError:
            raise UserError("--trigger level %r: not a number" % trig[2])
        level = int(round(lv / ts.scale))
        if not -32768 <= level <= 32767:
            raise UserError("--trigger level %g %s: outside the signal's 16-bit range" % (
                lv, ts.unit))
    if not 1 <= len(names) <= 3:
        raise UserError("--signals: 1 to 3 signals, comma-separated (with a level trigger's "
                        "signal: it is recorded too)")
    sigs = [cap_signal(proto, n) for n in names]
    cfg = {"sig%d" % k: (sigs[k][0] if k < len(sigs) else proto.enums["cap_sig"]["NONE"])
           for k in range(3)}
    cfg.update({"trigger": kind, "level": level, "pre_pct": pre, "div": div, "pace": pace})
    return cfg, sigs


def readout(b, info, retries, say):
    """Read the frozen buffer (CAPTURE_READ); again when a frame was lost."""
    proto = b.proto
    nch, n = int(info["nch"]), int(info["n_samples"])
    total = (n * nch + 2) // 3
    # The board's buffer stays frozen, so every readout sends the same
    # frames: a frame lost in one readout is taken from the next.
    words = [None] * (total * 3)
    got = 0
    for attempt in range(1, retries + 1):
        b.command("CAPTURE_READ")
        before = got
        last = time.monotonic()
        t0 = last
        while got < total and time.monotonic() - last < b.timeout:
            msg = b.bus.recv(timeout=0.1)
            if msg is None:
                continue
            m = proto.message_of(msg.arbitration_id)
            if m is None or m.name != "capture_data" or proto.node_of(msg.arbitration_id) != b.node:
                continue
            _, v = proto.decode(msg.arbitration_id, bytes(msg.data))
            k = int(v["seq"])
            if k < total and words[3 * k] is None:
                words[3 * k:3 * k + 3] = [v["w0"], v["w1"], v["w2"]]
                got += 1
            last = time.monotonic()
            if got % 2000 == 0:
                say("capture readout %d/%d frames" % (got, total))
        lost = total - got
        say("readout %d: %d new frames in %.1f s, %d of %d still missing" % (
            attempt, got - before, time.monotonic() - t0, lost, total))
        if lost == 0:
            return words[:n * nch]
    raise UserError("capture readout lost frames %d times (see --retries)" % retries)


def run(b, signals, trigger, pre, div, pace, wait, retries, say=None):
    """Board.capture: dict t_s, tick, and one numpy array per signal."""
    import numpy as np
    say = say or (lambda text: None)
    proto = b.proto
    if isinstance(signals, str):
        signals = signals.split(",")
    cfg, sigs = capture_setup(proto, signals, trigger, pre, div, pace)
    b.request("capture_cfg", cfg)
    b.command("CAPTURE_ARM")
    say("armed (%s trigger), waiting up to %g s" % (trigger, wait))
    end = time.monotonic() + wait
    info = None
    while time.monotonic() < end:
        name, v = b.wait_for("capture_info", max(0.01, end - time.monotonic()))
        if name == "capture_info" and proto.enum_name("cap_state", v["state"]) == "DONE":
            info = v
            break
        say("capture %s" % proto.enum_name("cap_state", v.get("state", -1)))
    if info is None:
        raise UserError("the capture did not finish within %g s (no trigger?)" % wait)
    words = readout(b, info, retries, say)
    nch, pre_n, ns = int(info["nch"]), int(info["pre"]), int(info["n_samples"])
    k = np.arange(ns)
    out = {"t_s": (k - pre_n) * div / b.rate,
           "tick": (int(info["tick0"]) + k * div) & 0xFFFFFF, "_signals": [s for _, s in sigs]}
    from .decode import FD_MAP
    for c, (_, s) in enumerate(sigs):
        raw = np.array(words[c::nch][:ns], dtype=float)
        val = raw * s.scale
        if s.base in ("r_l", "r_r"):
            val[raw == -32768] = np.nan
        out[FD_MAP[s.base]] = val
    return out


def cmd_capture(a, proto):
    check_output(a.output, (".csv",), "-o")
    if a.plot:
        check_output(a.plot, PLOT_EXTS, "--plot")
    capture_setup(proto, a.signals.split(","), a.trigger, a.pre, a.div, a.pace)  # before the bus
    from .command import board_of
    b = board_of(a, ["ack", "capture_info", "capture_data"])
    b.rate = a.rate
    try:
        res = b.capture(a.signals, a.trigger, a.pre, a.div, a.pace, a.wait, a.retries,
                        progress=lambda text: sys.stderr.write("%s: %s\n" % (PROG, text)))
    finally:
        b.close()
    from .decode import FD_MAP
    sigs = res["_signals"]
    cols = ["t_s", "tick"] + [FD_MAP[s.base] for s in sigs]
    out = AtomicFile(a.output)
    w = csv.writer(out.f, lineterminator="\n")
    w.writerow(cols)
    for k in range(len(res["t_s"])):
        w.writerow([fmt(float(res["t_s"][k])), str(int(res["tick"][k]))] +
                   [fmt(float(res[c][k])) for c in cols[2:]])
    out.commit()
    sys.stderr.write("%s: %d samples of %d signals -> %s (t_s = 0 at the trigger; tick = low 24 "
                     "bits of the control tick)\n" % (PROG, len(res["t_s"]), len(sigs), a.output))
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(len(sigs), 1, sharex=True, figsize=(8, 2.2 * len(sigs)),
                               squeeze=False)
        for c, s in enumerate(sigs):
            ax[c][0].plot(res["t_s"], res[cols[2 + c]], lw=0.8)
            ax[c][0].axvline(0.0, color="r", lw=0.6)
            ax[c][0].set_ylabel("%s [%s]" % (s.base, s.unit))
        ax[-1][0].set_xlabel("time from trigger [s]")
        fig.tight_layout()
        save_figure(fig, a.plot)
        sys.stderr.write("%s: plot -> %s\n" % (PROG, a.plot))
    return 0
