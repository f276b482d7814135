"""Board: one smadrive board on a python-can bus (docs/smactl_api.md).

    from smactl import Board
    with Board(interface="socketcan", channel="can0", fd=True, node=1) as b:
        b.mode("single"); b.arm(); b.reference(1.5)
        data = b.stream(2.0)          # dict column -> numpy array
        b.disarm()

Every request waits for the board's ACK (docs/protocol.md); a refusal
raises Refused (the board's reason), silence raises UserError.
"""

import time

from .common import UserError, protocol
from .decode import CSV_COLUMNS, Decoder
from .frames import bus_frames, open_bus


class Refused(Exception):
    """The board answered with an error: .err is its name (proto_err)."""

    def __init__(self, what, err, detail=0):
        Exception.__init__(self, "%s refused: %s (detail %d)" % (what, err, detail))
        self.err, self.detail = err, detail


def send(bus, proto, name, values, node):
    import can
    cid, data = proto.encode(name, values, node)
    m = proto.by_name[name]
    bus.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False,
                         is_fd=m.fd, bitrate_switch=m.fd))
    return cid


def wait_for(bus, proto, name, node, timeout, req_func=None):
    """The next `name` frame of node (or an ACK with an error), within timeout."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        msg = bus.recv(timeout=max(0.0, end - time.monotonic()))
        if msg is None:
            break
        m = proto.message_of(msg.arbitration_id)
        if m is None or proto.node_of(msg.arbitration_id) != node:
            continue
        if m.name == "ack" and name != "ack":
            _, v = proto.decode(msg.arbitration_id, bytes(msg.data))
            if v["err"] != 0 and (req_func is None or v["req_func"] == req_func):
                return m.name, v
            continue
        if m.name == name:
            _, v = proto.decode(msg.arbitration_id, bytes(msg.data))
            if req_func is None or name != "ack" or v["req_func"] == req_func:
                return m.name, v
    raise UserError("no %s from node %d within %g s" % (name, node, timeout))


def param_index(proto, key):
    for i, r in enumerate(proto.params):
        if r["key"] == key:
            return i
    raise UserError("%s: unknown parameter key (see 'smactl param list')" % key)


def param_request(bus, proto, node, key, op, value, timeout):
    idx = param_index(proto, key) if isinstance(key, str) else key
    if not 0 <= idx < len(proto.params):
        raise UserError("parameter index %d: this table has %d keys" % (idx, len(proto.params)))
    h = protocol.key_hash16(proto.params[idx]["key"])
    send(bus, proto, "param_req", {"key": idx, "op": op, "key_hash": h, "value": value}, node)
    end = time.monotonic() + timeout
    while True:
        name, v = wait_for(bus, proto, "param_rsp", node, max(0.0, end - time.monotonic()))
        if name == "ack":
            raise UserError("request refused: %s" % proto.enum_name("proto_err", v["err"]))
        if int(v["key"]) == idx and int(v["key_hash8"]) == (h & 0xFF):
            break  # the answer to this request (not a stale one)
    if v["err"] == proto.enums["prm_err"]["UNKNOWN_KEY"] and op in ("GET", "SET"):
        raise UserError("%s: the board does not know this key at index %d (its firmware has "
                        "another parameter table)" % (proto.params[idx]["key"], idx))
    return v


def config_request(bus, proto, node, op, timeout):
    """config_req -> config_rsp values (dict)."""
    send(bus, proto, "config_req", {"op": op}, node)
    name, v = wait_for(bus, proto, "config_rsp", node, timeout)
    if name == "ack":
        raise UserError("config request refused: %s" % proto.enum_name("proto_err", v["err"]))
    return v


WAVE_SYNTAX = ("a program is segments 'SHAPE AMP OFFSET SECONDS' separated by ';' or lines "
               "(SHAPE step|ramp|sine|trapezoid; AMP and OFFSET in the mode's unit), "
               "or 'off' to stop the generator")


def parse_waveform(text, proto):
    """A waveform program from text: [(shape, amp, off, seconds)], [] = off."""
    segs = []
    for n, part in enumerate(text.replace("\n", ";").split(";"), 1):
        part = part.split("#")[0].strip()
        if not part:
            continue
        tok = part.split()
        if len(tok) == 1 and tok[0].lower() == "off":
            return []
        if len(tok) != 4:
            raise UserError("waveform segment %d %r: %s" % (n, part, WAVE_SYNTAX))
        shape = tok[0].upper()
        if shape not in proto.enums["wave_shape"] or shape == "OFF":
            raise UserError("waveform segment %d: unknown shape %r; %s" % (n, tok[0], WAVE_SYNTAX))
        try:
            amp, off, dur = (float(x) for x in tok[1:])
        except ValueError:
            raise UserError("waveform segment %d %r: not numbers; %s" % (n, part, WAVE_SYNTAX))
        segs.append((shape, amp, off, dur))
    if not segs:
        raise UserError("empty waveform program; " + WAVE_SYNTAX)
    if len(segs) > 15:
        raise UserError("waveform: %d segments, the board holds 15" % len(segs))
    return segs


class Board:
    """One board (node) on a python-can bus: requests and telemetry."""

    def __init__(self, interface="socketcan", channel=None, fd=False, node=1, bitrate=None,
                 data_bitrate=None, protocol_path=None, timeout=1.0, rate_hz=5000.0,
                 filters=None, bus=None):
        if not 0 <= int(node) <= 31:
            raise UserError("node %d: expected 0..31" % node)
        self.proto = protocol.Protocol(protocol_path or protocol.DEFAULT_PATH)
        self.node = int(node)
        self.timeout = float(timeout)
        self.rate = float(rate_hz)
        self.interface, self.channel, self.fd = interface, channel, fd
        self.bus = bus if bus is not None else open_bus(
            interface, channel, fd, bitrate, data_bitrate, filters=filters, proto=self.proto,
            node=self.node)

    # -- plumbing
    def close(self):
        if self.bus is not None:
            self.bus.shutdown()
            self.bus = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def send(self, name, values, node=None):
        """Send one protocol message (no wait); returns its CAN id."""
        try:
            return send(self.bus, self.proto, name, values, self.node if node is None else node)
        except (KeyError, ValueError, IndexError) as exc:
            raise UserError("%s: %s" % (name, exc))

    def wait_for(self, name, timeout=None, req_func=None):
        return wait_for(self.bus, self.proto, name, self.node,
                        self.timeout if timeout is None else timeout, req_func)

    def request(self, name, values):
        """Send and wait for the ACK; Refused on an error answer. Returns the ACK."""
        cid = self.send(name, values)
        _, v = self.wait_for("ack", req_func=cid >> self.proto.node_bits)
        if v["err"] != 0:
            raise Refused(name, self.proto.enum_name("proto_err", v["err"]), int(v["detail"]))
        return v

    # -- commands (docs/protocol.md "Commands")
    def command(self, cmd, broadcast=False):
        """ARM, DISARM, CLEAR_FAULTS, ESTOP, TARE, KEEPALIVE, CAPTURE_ARM, ..."""
        if broadcast:
            self.send("bcast", {"cmd": cmd.upper()})
            return None
        return self.request("command", {"cmd": cmd.upper()})

    def arm(self):
        return self.command("ARM")

    def disarm(self):
        return self.command("DISARM")

    def estop(self):
        return self.command("ESTOP")

    def clear_faults(self):
        return self.command("CLEAR_FAULTS")

    def tare(self):
        return self.command("TARE")

    def keepalive(self):
        return self.command("KEEPALIVE")

    def mode(self, name):
        """off, single, diff, pos, openloop (docs/protocol.md set_mode)."""
        return self.request("set_mode", {"mode": name.upper()})

    def reference(self, value):
        """The mode's set-point (N, deg or W)."""
        return self.request("setpoint", {"ref": float(value)})

    def stream_rate(self, stream, div):
        return self.request("stream_rate", {"stream": stream.upper(), "div": int(div)})

    def waveform(self, program, repeat=0):
        """A waveform program: text ("sine 2 1 0.5; ramp 1 0 2"), a list of
        (shape, amplitude, offset, seconds), or "off". Sent whole: its
        segments, then the OFF frame that publishes it (the board starts it
        at its next tick). repeat 0 = forever. Returns the segment count."""
        segs = parse_waveform(program, self.proto) if isinstance(program, str) else [
            (str(s).upper(), float(a), float(o), float(d)) for s, a, o, d in program]
        if len(segs) > 15:
            raise UserError("waveform: %d segments, the board holds 15" % len(segs))
        frames = [{"shape": sh, "seg": k, "amplitude": amp, "offset": off, "period": dur,
                   "repeat": 0} for k, (sh, amp, off, dur) in enumerate(segs)]
        frames.append({"shape": "OFF", "seg": len(segs), "amplitude": 0.0, "offset": 0.0,
                       "period": 0.001, "repeat": repeat})
        for v in frames:
            try:
                self.request("waveform", v)
            except Refused as exc:
                raise Refused("waveform segment %d" % v["seg"], exc.err, exc.detail)
        return len(segs)

    # -- parameters and configuration (docs/protocol.md param_req, config_req)
    def param_get(self, key):
        return float(param_request(self.bus, self.proto, self.node, key, "GET", 0.0,
                                   self.timeout)["value"])

    def param_set(self, key, value):
        """Set a live parameter; Refused(err) when the board refuses it."""
        v = param_request(self.bus, self.proto, self.node, key, "SET", float(value), self.timeout)
        if v["err"] != 0:
            raise Refused("%s = %s" % (key, value), self.proto.enum_name("prm_err", v["err"]),
                          int(v.get("bad_key", 255)))
        return float(v["value"])

    def params(self):
        """Every parameter's live value: dict key -> value (table order)."""
        return {r["key"]: self.param_get(i) for i, r in enumerate(self.proto.params)}

    def config_info(self):
        return config_request(self.bus, self.proto, self.node, "INFO", self.timeout)

    def config_load(self):
        return config_request(self.bus, self.proto, self.node, "LOAD", self.timeout)

    def config_save(self):
        """Store the live parameters in flash; Refused when the board keeps the old record."""
        v = param_request(self.bus, self.proto, self.node, 0, "SAVE", 0.0, self.timeout)
        if v["err"] != 0:
            raise Refused("save", self.proto.enum_name("prm_err", v["err"]))
        return self.config_info()

    # -- capture buffer
    def capture(self, signals=("fm_l", "fm_r", "f_ref"), trigger="immediate", pre=10, div=1,
                pace=2, wait=30.0, retries=3, progress=None):
        """Arm the board's capture buffer, wait for it, read it out: dict
        with t_s (0 at the trigger), tick and one numpy array per signal."""
        from . import capture
        return capture.run(self, signals, trigger, pre, div, pace, wait, retries, progress)

    # -- telemetry
    def frames(self, duration=None):
        """(timestamp, can_id, data, is_fd) of the bus for duration s."""
        return bus_frames(self.bus, duration)

    def stream(self, duration, columns=None, absolute=False, keepalive=None):
        """Telemetry for duration seconds as numpy arrays: dict column ->
        array (CSV columns, docs/protocol.md "smactl"; t_s from the first
        frame). keepalive: seconds between KEEPALIVE commands (the
        supervisor's sup.keepalive_s), None for none."""
        import numpy as np
        dec = Decoder(self.proto, self.node, self.rate, absolute=absolute)
        cols = list(columns or CSV_COLUMNS)
        acc = {c: [] for c in cols}
        end = time.monotonic() + duration
        next_ka = 0.0
        while time.monotonic() < end:
            if keepalive is not None and time.monotonic() >= next_ka:
                self.send("command", {"cmd": "KEEPALIVE"})
                next_ka = time.monotonic() + keepalive
            msg = self.bus.recv(timeout=0.02)
            if msg is None or msg.is_error_frame or msg.is_extended_id:
                continue
            for r in dec.feed(msg.timestamp, msg.arbitration_id, bytes(msg.data)):
                for c in cols:
                    acc[c].append(r.get(c, float("nan")))
        self.last_decoder = dec
        return {c: np.asarray(v, dtype=float) for c, v in acc.items()}
