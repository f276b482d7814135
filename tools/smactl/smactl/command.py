"""smactl cmd: one request to a board (through Board), waiting for its ACK."""

import sys

from .board import Board, Refused
from .common import PROG, UserError

VERBS = {
    "arm": "ARM: start driving the wires (needs a calibration, docs/calibration.md)",
    "disarm": "DISARM: heating off",
    "clear": "CLEAR_FAULTS: leave FAULT once the cause is gone",
    "estop": "ESTOP: latch the emergency stop",
    "tare": "TARE: zero the load cells (disarmed)",
    "keepalive": "KEEPALIVE: the supervisor's heartbeat from the host",
    "mode": "mode NAME: off | single | diff | pos | openloop",
    "setpoint": "setpoint VALUE: the mode's reference (N, deg or W)",
    "waveform": "waveform PROGRAM | --file FILE | --seg K SHAPE AMP OFFSET PERIOD",
    "rate": "rate STREAM DIV: a telemetry stream's divider (0 = off)",
}


def board_of(a, filters=("ack",)):
    return Board(a.interface, a.channel, a.fd, a.node, getattr(a, "bitrate", None),
                 getattr(a, "data_bitrate", None), a.protocol, a.timeout,
                 filters=list(filters))


def _nargs(a, n, usage):
    if len(a.args) != n:
        raise UserError("cmd %s: usage: smactl cmd %s" % (a.what, usage))


def cmd_cmd(a, proto):
    what = a.what
    if what not in VERBS:
        raise UserError("unknown command %r; one of %s" % (what, ", ".join(VERBS)))
    if what == "mode":
        _nargs(a, 1, "mode NAME (off, single, diff, pos, openloop)")
        if a.args[0].upper() not in proto.enums["mode"]:
            raise UserError("mode %r: one of %s" % (a.args[0], ", ".join(
                m.lower() for m in proto.enums["mode"])))
    if what == "setpoint":
        _nargs(a, 1, "setpoint VALUE")
        try:
            float(a.args[0])
        except ValueError:
            raise UserError("setpoint %r: not a number" % a.args[0])
    if what == "rate":
        _nargs(a, 2, "rate STREAM DIV")
    if what == "waveform" and a.file is None and a.seg is None and not a.args:
        raise UserError("cmd waveform: give a program (\"sine 2 1 0.5; ramp 1 0 2\"), "
                        "--file FILE or --seg K SHAPE AMP OFFSET PERIOD")
    b = board_of(a)
    try:
        if a.no_wait:
            b.request = lambda name, values: b.send(name, values)
        if what in ("arm", "disarm", "clear", "estop", "tare", "keepalive"):
            b.command({"clear": "CLEAR_FAULTS"}.get(what, what.upper()), broadcast=a.broadcast)
        elif what == "mode":
            b.mode(a.args[0])
        elif what == "setpoint":
            b.reference(float(a.args[0]))
        elif what == "waveform" and a.seg is None:
            if a.file:
                try:
                    with open(a.file) as f:
                        text = f.read()
                except OSError as exc:
                    raise UserError("%s: %s" % (a.file, exc.strerror))
            else:
                text = " ".join(a.args)
            n = b.waveform(text, a.repeat)
            if not a.no_wait:
                print("ok: %s" % ("generator stopped" if not n else "%d segments, repeat %s" % (
                    n, a.repeat or "forever")))
            return 0
        elif what == "waveform":
            if len(a.args) != 4:
                raise UserError("waveform --seg K needs SHAPE AMP OFFSET PERIOD")
            shape, amp, off, period = a.args[:4]
            try:
                vals = {"shape": shape.upper(), "seg": a.seg, "amplitude": float(amp),
                        "offset": float(off), "period": float(period), "repeat": a.repeat}
            except ValueError:
                raise UserError("waveform --seg: AMP OFFSET PERIOD must be numbers")
            b.request("waveform", vals)
        elif what == "rate":
            try:
                div = int(a.args[1])
            except ValueError:
                raise UserError("rate DIV %r: not a whole number" % a.args[1])
            b.stream_rate(a.args[0], div)
    except Refused as exc:
        sys.stderr.write("%s: refused: %s (detail %d)\n" % (PROG, exc.err, exc.detail))
        return 1
    finally:
        b.close()
    if not a.no_wait and not a.broadcast:
        print("ok")
    return 0
