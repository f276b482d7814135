"""smactl sysid: a wire's power -> force model from a frequency sweep
(thesis 4.2, eq. 4.1-4.8, fig. 4.12; docs/sysid.md).

    smactl.py sysid --candump LOG [--node N] [--scn FILE | --freqs LIST] [-o PREFIX]
    smactl.py sysid RUN.csv [--scn FILE | --freqs LIST] [-o PREFIX]
    smactl.py sysid --channel can0 [--fd] [--node N] --mean W [--freqs LIST]
                    [--b0 W] [--bmax W] [-o PREFIX]

Offline: the telemetry of a recorded run (a candump log, decoded with
proto/protocol.yaml exactly as `smactl log` does, or a CSV) is fitted by
tools/sysid/sma_sysid.py: least-squares amplitude and phase per spot
frequency, the firmware's filter removed, G(s) = K/(T s + 1) (--poles N:
more poles) with 95 % confidence intervals, a Bode CSV and plot, and a PID
starting point.  The telemetry's quantisation (fm_l, i_l scales of the
stream) is the resolution term of each point's standard error.

Live: programs the board's sweep (`sweep` frames, firmware/core/ctl_sweep.h)
around the open-loop setpoint a = --mean W with 4.2.2's amplitude schedule
(tools/sysid/make_sweep.py: b = min(b0 |jwT+1|, 0.8 a, bmax)), settle and
record cycles from sma_sysid's settle_time / record_time, sends keepalives
while it records the telemetry, then fits as offline.  The board must be
armed; the supervisor and the power ceilings stay in force in open loop.

Prints `K=<k> N/W T=<t> s` first, then the intervals.  Bad input (no sine,
frequencies beyond the log's sample rate, too few cycles, no telemetry)
prints one line and exits with status 2.
"""

import csv
import math
import os
import sys
import tempfile
import time

from . import common  # noqa: F401  (puts tools/sysid on the path)
import sma_sysid  # noqa: E402
import make_sweep  # noqa: E402

PROG = "smactl"


class _Err(Exception):
    pass


def add_parser(sub, bus_opts, src_opts, **kw):
    """Register `sysid` on smactl's subparsers (bus_opts / src_opts are
    smactl's option groups)."""
    p = sub.add_parser("sysid", help="power -> force model from a frequency sweep (thesis 4.2)",
                       **kw)
    src_opts(p)
    p.add_argument("csv", nargs="?", help="a CSV written by smactl log or sma_sim run --csv")
    p.add_argument("--scn", help="the scenario that drove a simulated run (segment times)")
    p.add_argument("--freqs", help="spot frequencies, Hz, comma-separated (offline: checked "
                   "against the log; live: the schedule, default fig. 4.12's)")
    p.add_argument("--settle", type=float, help="seconds discarded per frequency "
                   "(default max(4 s, 1 cycle), tools/sysid/sma_sysid.py)")
    p.add_argument("--poles", type=int, default=1, help="poles of G, 1-3 (default 1)")
    p.add_argument("--every", type=int, default=1, help="keep every Nth telemetry sample")
    p.add_argument("-o", "--out", dest="sysid_out", help="output prefix: PREFIX_telemetry.csv (live), "
                   "PREFIX_bode.csv, PREFIX_bode.png (default: the input's path without extension)")
    p.add_argument("--mean", type=float, help="live: mean power a, W (open loop)")
    p.add_argument("--b0", type=float, default=0.05, help="live: low-frequency power amplitude, W")
    p.add_argument("--bmax", type=float, help="live: cap on the power amplitude, W (default 0.8 a)")
    p.add_argument("--timeout", type=float, default=1.0, help="live: seconds to wait for an ACK")
    return p


def _freqs(text):
    if text is None:
        return None
    try:
        v = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise _Err("--freqs: expected comma-separated numbers: %s" % text)
    if not v or any(not (f > 0.0 and math.isfinite(f)) for f in v):
        raise _Err("--freqs: frequencies must be positive: %s" % text)
    return v


def _scale(proto, msg, sig):
    for s in proto.by_name[msg].signals:
        if s.name == sig:
            return s.scale
    raise _Err("protocol: %s has no signal %s" % (msg, sig))


def decode_to_csv(ctl, proto, frames, node, rate, every, out_csv, quiet):
    """Telemetry frames -> smactl log's CSV (every Nth row). Returns (rows,
    FD stream seen, lost frames)."""
    dec = ctl.Decoder(proto, node, rate)
    prog = ctl.Progress("sysid", quiet)
    rows = k = nframes = 0
    t_last = time.monotonic()
    with open(out_csv, "w", newline="") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(ctl.CSV_COLUMNS)
        for ts, cid, data, _fd in frames:
            nframes += 1
            for r in dec.feed(ts, cid, data):
                if k % every == 0:
                    w.writerow(ctl.row_cells(r))
                    rows += 1
                k += 1
            if nframes & 1023 == 0:
                prog.tick(nframes, dec.t_last)
    if not dec.seq:
        raise _Err("no telemetry frames from node %d: nothing to identify" % node)
    return rows, "tlm_fd" in dec.seq, dec.lost_total()


def schedule(freqs, mean_w, b0, bmax, rate):
    """The live sweep: (f played, b, settle cycles, record cycles) per spot
    frequency.  Amplitudes by make_sweep.power_sweep (4.2.2's rule),
    durations by sma_sysid.settle_time / record_time in whole cycles; the
    board plays rate / round(rate / f) (ctl_sweep.h)."""
    _, segs, _ = make_sweep.power_sweep(freqs, mean_power=mean_w, b0=b0, bmax=bmax)
    out = []
    for (_, _, b, f) in segs:
        if 4.0 * f > rate:
            raise _Err("%g Hz is above a quarter of the %g Hz control rate: the board refuses it"
                       % (f, rate))
        per = max(1, int(round(rate / f)))
        fp = rate / per
        out.append((fp, b, int(math.ceil(sma_sysid.settle_time(f) * fp - 1e-9)),
                    int(round(sma_sysid.record_time(f) * fp))))
    return out


def _ack(ctl, bus, proto, node, cid, timeout):
    _, v = ctl.wait_for(bus, proto, "ack", node, timeout, req_func=cid >> proto.node_bits)
    if v["err"] != 0:
        raise _Err("board refused %s: %s (detail %d)" % (proto.message_of(cid).name,
                                                         proto.enum_name("proto_err", v["err"]),
                                                         v["detail"]))


def live(ctl, a, proto, freqs, prefix):
    if a.mean is None or not (a.mean > 0.0):
        raise _Err("live sysid needs --mean W (the open-loop mean power a > 0)")
    sched = schedule(freqs or make_sweep.POWER_FREQS, a.mean, a.b0, a.bmax, a.rate)
    bus = ctl.open_bus(a.interface, a.channel, a.fd, a.bitrate, a.data_bitrate)
    frames = []
    try:
        node = a.node
        for name, values in (("set_mode", {"mode": "OPENLOOP"}), ("setpoint", {"ref": a.mean})):
            _ack(ctl, bus, proto, node, ctl.send(bus, proto, name, values, node), a.timeout)
        for i, (f, b, ns, nr) in enumerate(sched):
            vals = {"point": i, "settle": ns, "freq": f, "amplitude": b, "record": nr}
            try:
                cid = ctl.send(bus, proto, "sweep", vals, node)
            except ValueError as exc:
                raise _Err("sweep point %d: %s" % (i, exc))
            _ack(ctl, bus, proto, node, cid, a.timeout)
        total = sum((ns + nr) / f for f, _, ns, nr in sched)
        if not a.quiet:
            sys.stderr.write("%s: sysid: %d spot frequencies %g-%g Hz around %g W, %.0f s\n"
                             % (PROG, len(sched), sched[0][0], sched[-1][0], a.mean, total))
        cid = ctl.send(bus, proto, "sweep", {"point": len(sched), "record": 0}, node)
        _ack(ctl, bus, proto, node, cid, a.timeout)
        end = time.monotonic() + total + 0.5
        next_ka = next_msg = 0.0
        while time.monotonic() < end:
            now = time.monotonic()
            if now >= next_ka:   # the supervisor's keepalive (sup.keepalive_s)
                ctl.send(bus, proto, "command", {"cmd": "KEEPALIVE"}, node)
                next_ka = now + 0.2
            if not a.quiet and now >= next_msg:
                sys.stderr.write("%s: sysid: recording, %.0f s left\n" % (PROG, end - now))
                next_msg = now + 10.0
            msg = bus.recv(timeout=0.05)
            if msg is not None and not (msg.is_extended_id or msg.is_error_frame):
                frames.append((msg.timestamp, msg.arbitration_id, bytes(msg.data), bool(msg.is_fd)))
    finally:
        bus.shutdown()
    return frames


def cmd_sysid(a, proto):
    from . import _sysid_ctl as ctl   # smactl's decoder and bus helpers
    try:
        return _run(ctl, a, proto)
    except (_Err, sma_sysid.SysidError, ctl.UserError) as exc:
        sys.stderr.write("%s: error: %s\n" % (PROG, exc))
        return 2
    except OSError as exc:
        sys.stderr.write("%s: error: %s\n" % (PROG, exc))
        return 2


def _run(ctl, a, proto):
    if not 1 <= a.poles <= 3:
        raise _Err("--poles must be 1, 2 or 3")
    if a.every < 1:
        raise _Err("--every must be >= 1")
    if sum(x is not None for x in (a.csv, a.candump, a.channel)) != 1:
        raise _Err("give one of: RUN.csv, --candump LOG, a live bus (--channel ...)")
    freqs = _freqs(a.freqs)
    # Resolution of the force and of the input (sma_sysid's quarter-code
    # term): the load cell's ADC step in a host_sim CSV; the telemetry's
    # scale when the values came over CAN (tlm_fd: fm_l 2^-10 N, i_l
    # 2^-10 A; classic: tlm_force fm_l 2^-11 N, tlm_power p_l 2^-8 W).
    lsb, in_lsb = sma_sysid.LSB_N, 0.0
    tmp = None
    if a.csv:
        src, csv_path = a.csv, a.csv
    else:
        src = a.candump or "%s_%s" % (a.interface, a.channel)
        prefix0 = a.sysid_out or os.path.splitext(src)[0]
        sma_sysid.make_prefix_dir(prefix0)
        if a.candump:
            # Offline the decoded telemetry is scratch (bad input leaves
            # nothing behind); a live recording is kept.
            tmp = tempfile.TemporaryDirectory(prefix="smactl_sysid_")
            csv_path = os.path.join(tmp.name, "telemetry.csv")
        else:
            csv_path = prefix0 + "_telemetry.csv"
        if a.candump:
            frames = ctl.read_candump(a.candump)
        else:
            frames = live(ctl, a, proto, freqs, prefix0)
        rows, fd, lost = decode_to_csv(ctl, proto, frames, a.node, a.rate, a.every, csv_path, a.quiet)
        if fd:
            lsb = max(lsb, _scale(proto, "tlm_fd", "fm_l_0"))
            in_lsb = _scale(proto, "tlm_fd", "i_l_0")
        else:
            lsb = max(lsb, _scale(proto, "tlm_force", "fm_l"))
            in_lsb = _scale(proto, "tlm_power", "p_l")
        if not a.quiet:
            sys.stderr.write("%s: sysid: %d telemetry rows (%s), %d frames lost -> %s\n"
                             % (PROG, rows, "CAN FD" if fd else "classic", lost, csv_path))
    prefix = a.sysid_out or os.path.splitext(src)[0]
    sma_sysid.make_prefix_dir(prefix)
    try:
        res = sma_sysid.analyse(csv_path, kind="power", scn=a.scn,
                                freqs=freqs if not a.channel else None,
                                settle=a.settle, poles=a.poles, rate=a.rate, lsb=lsb, in_lsb=in_lsb)
    finally:
        if tmp is not None:
            tmp.cleanup()
    sma_sysid.write_bode_csv(prefix + "_bode.csv", res)
    sma_sysid.plot_bode(prefix + "_bode.png", res)
    print(sma_sysid.report(res))
    if not a.quiet:
        print("wrote %s_bode.csv, %s_bode.png" % (prefix, prefix))
    return 0
