#!/usr/bin/python3
"""smactl: the laptop tool for smadrive boards on a CAN bus.

    smactl.py monitor [SOURCE] [--node N] [--duration S]
    smactl.py log     [SOURCE] [--node N] -o RUN.csv [--duration S] [--rate HZ]
    smactl.py plot    (RUN.csv | --candump LOG | live SOURCE) -o RUN.png [--duration S]
    smactl.py cmd     BUS [--node N] (mode NAME | setpoint VALUE | arm | disarm | clear |
                      estop | tare | keepalive | waveform SHAPE AMP OFFSET PERIOD [--seg K]
                      | rate STREAM DIV)
    smactl.py cmd     BUS waveform "sine 2 1 0.5; ramp 1 0 2" [--repeat N] | --file PROG
    smactl.py capture BUS -o CAP.csv [--signals fm_l,fm_r] [--trigger rising:fm_l:2.5]
                      [--pre PCT] [--div D] [--plot CAP.png]
    smactl.py param   BUS [--node N] (list | get KEY | set KEY VALUE | save FILE | load FILE)
    smactl.py config  BUS [--node N] (show | save | load | export FILE | import FILE | diff FILE)

SOURCE is a candump log (--candump FILE, e.g. written by
`sma_sim run ... --candump FILE`) or a live bus (BUS options); BUS is
--interface socketcan|virtual|... --channel can0 [--fd]. Frame layouts come
from tools/can/protocol.yaml (the one protocol definition); parameter keys
from firmware/core/ctl_params.h (a key's index is its number on the bus).

`log` writes one CSV row per control tick (CAN FD tlm_fd stream) or per
decimated sample (classic streams), with the units in the column names like
sma_sim's CSV (plant-only columns f_l_n, f_r_n, f_diff_n are nan: the board
does not know them), and reports on stderr the frames received and every
sequence gap (lost frames). Exit status: 0 ok, 1 a board refused a request
or frames were lost, 2 bad input.

Runs on Debian's /usr/bin/python3 with python3-yaml, python3-can (live
buses only), python3-numpy and python3-matplotlib (plot only).
"""

import argparse
import csv
import math
import os
import shutil
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
for _p in (os.path.join(REPO, "tools", "can"), os.path.join(REPO, "tools", "plot")):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import protocol  # noqa: E402
import sysid  # noqa: E402  (smactl sysid, tools/smactl/sysid.py)

PROG = "smactl"

CSV_COLUMNS = [
    "t_s", "mode", "f_ref_n", "theta_ref_deg", "f_l_n", "f_r_n", "fm_l_n", "fm_r_n",
    "f_diff_n", "p_l_w", "p_r_w", "i_l_a", "i_r_a", "r_l_ohm", "r_r_ohm", "theta_deg",
    "fault", "fraw_l_n", "fraw_r_n", "pmax_l_w", "pmax_r_w", "p_diff_w", "p_as_w",
    "p_ao_w", "limits", "seq",
]
# tlm_fd sample signal -> CSV column
FD_MAP = {
    "f_ref": "f_ref_n", "theta_ref": "theta_ref_deg", "fm_l": "fm_l_n", "fm_r": "fm_r_n",
    "p_l": "p_l_w", "p_r": "p_r_w", "i_l": "i_l_a", "i_r": "i_r_a", "r_l": "r_l_ohm",
    "r_r": "r_r_ohm", "theta": "theta_deg", "fraw_l": "fraw_l_n", "fraw_r": "fraw_r_n",
    "pmax_l": "pmax_l_w", "pmax_r": "pmax_r_w", "p_diff": "p_diff_w", "p_as": "p_as_w",
    "p_ao": "p_ao_w", "limits": "limits",
}
CLASSIC_MAP = {
    "tlm_force": {"f_ref": "f_ref_n", "fm_l": "fm_l_n", "fm_r": "fm_r_n", "limits": "limits"},
    "tlm_power": {"p_l": "p_l_w", "p_r": "p_r_w", "p_diff": "p_diff_w", "mode": "mode",
                  "fault": "fault"},
    "tlm_pos": {"theta": "theta_deg", "theta_ref": "theta_ref_deg", "r_l": "r_l_ohm",
                "r_r": "r_r_ohm"},
}


class UserError(Exception):
    """Reported as one line, exit status 2."""


# ------------------------------------------------------------------ frame sources

def read_candump(path):
    """Yield (timestamp, can_id, data bytes, is_fd) from a candump -l log."""
    if not os.path.exists(path):
        raise UserError("%s: no such file" % path)
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                ts, _iface, frame = line.split()
                ts = float(ts.strip("()"))
                cid, sep, rest = frame.partition("#")
                fd = rest.startswith("#")
                if fd:
                    rest = rest[2:]          # '#' and the flags nibble
                yield ts, int(cid, 16), bytes.fromhex(rest), fd
            except ValueError:
                raise UserError("%s:%d: not a candump log line: %r" % (path, lineno, line))


def ip_link_hint(channel, fd):
    """The commands that create a missing SocketCAN interface."""
    if channel and channel.startswith("vcan"):
        return ("create it with:\n  sudo modprobe vcan\n  sudo ip link add dev %s type vcan\n"
                "  sudo ip link set %s%s up" % (channel, channel, " mtu 72" if fd else ""))
    return ("bring it up with:\n  sudo ip link set %s type can bitrate 1000000%s\n"
            "  sudo ip link set %s up\n(or a virtual bus: sudo ip link add dev vcan0 type vcan)"
            % (channel, " dbitrate 5000000 fd on" if fd else "", channel))


def open_bus(a, filters=None):
    """A python-can bus. filters: message names to receive only (a kernel
    filter, so a slow client on a busy bus still finds its answers)."""
    try:
        import can
    except ImportError:
        raise UserError("python-can is missing (apt-get install python3-can)")
    if not a.channel:
        raise UserError("no CAN channel: give --channel (e.g. --channel vcan0)")
    kw = {"interface": a.interface, "channel": a.channel}
    if a.fd:
        kw["fd"] = True
    if a.interface == "virtual":
        kw["receive_own_messages"] = False
    if filters:
        proto = protocol.Protocol(a.protocol)
        mask = (1 << 11) - 1
        kw["can_filters"] = [{"can_id": proto.by_name[n].can_id(a.node), "can_mask": mask,
                              "extended": False} for n in filters]
    try:
        bus = can.Bus(**kw)
    except Exception as exc:  # python-can raises many types
        msg = "cannot open CAN %s/%s: %s" % (a.interface, a.channel, exc)
        if a.interface == "socketcan":
            missing = not os.path.exists("/sys/class/net/%s" % a.channel)
            if missing or "No such device" in str(exc) or "Errno 19" in str(exc):
                msg = "CAN interface %s does not exist; %s" % (
                    a.channel, ip_link_hint(a.channel, a.fd))
        raise UserError(msg)
    sock = getattr(bus, "socket", None)
    if sock is not None:
        # A large receive buffer (capped by net.core.rmem_max unless root)
        # lets a client that is briefly descheduled catch up without loss.
        import socket
        for opt in (getattr(socket, "SO_RCVBUFFORCE", 33), socket.SO_RCVBUF):
            try:
                sock.setsockopt(socket.SOL_SOCKET, opt, 8 << 20)
                break
            except OSError:
                continue
    return bus


def bus_frames(bus, duration):
    end = None if duration is None else time.monotonic() + duration
    while end is None or time.monotonic() < end:
        msg = bus.recv(timeout=0.05)
        if msg is None:
            continue
        if msg.is_extended_id or msg.is_error_frame or msg.is_remote_frame:
            continue
        yield msg.timestamp, msg.arbitration_id, bytes(msg.data), bool(msg.is_fd)


def source_frames(a):
    if getattr(a, "candump", None):
        return read_candump(a.candump), None
    if getattr(a, "channel", None) is None:
        raise UserError("give --candump FILE or a bus (--interface ... --channel ...)")
    bus = open_bus(a)
    return bus_frames(bus, a.duration), bus


# ------------------------------------------------------------------ decoding

class SeqTracker:
    """Counts sequence gaps of one stream (seq wraps at 2^bits)."""

    def __init__(self, bits):
        self.mod = 1 << bits
        self.last = None
        self.frames = 0
        self.lost = 0
        self.gaps = []            # (after_seq, n_lost)
        self.unwrapped = 0

    def feed(self, seq):
        self.frames += 1
        if self.last is None:
            self.unwrapped = 0
        else:
            d = (seq - self.last) % self.mod
            if d == 0:
                d = self.mod          # a full wrap lost, or a duplicate
            if d > 1:
                self.lost += d - 1
                self.gaps.append((self.last, d - 1))
            self.unwrapped += d
        self.last = seq
        return self.unwrapped


class Decoder:
    """Turns frames of one node into rows (dicts keyed by CSV column)."""

    def __init__(self, proto, node, rate_hz):
        self.p = proto
        self.node = node
        self.rate = float(rate_hz)
        self.seq = {}
        self.t0 = None
        self.status = {}
        self.counters = {}
        self.last = {}
        self.unknown = 0
        self.other_nodes = 0

    def tracker(self, name):
        if name not in self.seq:
            bits = [s for s in self.p.by_name[name].header if s.name == "seq"][0].bits
            self.seq[name] = SeqTracker(bits)
        return self.seq[name]

    def feed(self, ts, cid, data):
        """Rows completed by this frame (list)."""
        m = self.p.message_of(cid)
        if m is None:
            self.unknown += 1
            return []
        if not m.broadcast and self.p.node_of(cid) != self.node:
            self.other_nodes += 1
            return []
        try:
            _, v = self.p.decode(cid, data)
        except protocol.DecodeError:
            self.unknown += 1
            return []
        if m.name == "heartbeat":
            self.status = v
            return []
        if m.name == "status":
            self.counters = v
            return []
        if m.name == "tlm_fd":
            tr = self.tracker("tlm_fd")
            u = tr.feed(int(v["seq"]))
            n = len(m.samples)
            if self.t0 is None:
                # the frame goes out on the tick of its last sample
                self.t0 = ts - (n - 1) / self.rate
            rows = []
            for k in range(n):
                r = {c: v["%s_%d" % (s, k)] for s, c in FD_MAP.items()}
                r["t_s"] = self.t0 + (n * u + k) / self.rate
                r["mode"] = v["mode"]
                r["fault"] = v["fault"]
                r["seq"] = int(v["seq"])
                rows.append(r)
            self.last.update(rows[-1])
            return rows
        if m.name in CLASSIC_MAP:
            self.tracker(m.name).feed(int(v["seq"]))
            for s, c in CLASSIC_MAP[m.name].items():
                self.last[c] = v[s]
            if m.name == "tlm_force":
                r = dict(self.last)
                r["t_s"] = ts
                r["seq"] = int(v["seq"])
                return [r]
            return []
        self.last.setdefault("_other", []).append((m.name, v))
        return []

    def lost_total(self):
        return sum(t.lost for t in self.seq.values())

    def report(self):
        lines = []
        for name, t in sorted(self.seq.items()):
            lines.append("%s: %d frames, %d lost in %d gaps" % (name, t.frames, t.lost, len(t.gaps)))
            for after, n in t.gaps[:10]:
                lines.append("  gap after seq %d: %d frames" % (after, n))
            if len(t.gaps) > 10:
                lines.append("  ... %d more gaps" % (len(t.gaps) - 10))
        if not self.seq:
            lines.append("no telemetry frames from node %d" % self.node)
        return lines


def fmt(v):
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return "%.9g" % v
    return str(v)


# ------------------------------------------------------------------ commands

REPLAY_FRAMES = ("tlm_raw", "replay_cmd", "replay_blob")


def find_sma_sim(a):
    """sma_sim for `log --replay`: --sim, $SMA_SIM, PATH, or this tree's host build."""
    if a.sim is not None:
        if not os.access(a.sim, os.X_OK):
            raise UserError("--sim %s: not an executable sma_sim" % a.sim)
        return a.sim
    for p in (os.environ.get("SMA_SIM"), shutil.which("sma_sim"),
              os.path.join(REPO, "build", "host", "host_sim", "sma_sim")):
        if p and os.access(p, os.X_OK):
            return p
    raise UserError("sma_sim not found for --replay: build the host tree (cmake --preset host "
                    "&& cmake --build --preset host) or give --sim PATH")


def candump_line(ts, cid, data, fd):
    return "(%.6f) can0 %03X#%s%s\n" % (ts, cid, "#1" if fd else "", data.hex().upper())


def log_replay(a, proto):
    """The replay stream (TLM_RAW): every frame to `sma_sim replay`, which
    reruns the board's core and writes every signal of every tick."""
    if a.output == "-":
        raise UserError("--replay writes a file: give -o FILE")
    sim = find_sma_sim(a)
    ids = set(proto.by_name[n].can_id(a.node) for n in REPLAY_FRAMES)
    frames, bus = source_frames(a)
    p = subprocess.Popen([sim, "replay", "--candump", "-", "--node", str(a.node),
                          "--csv", a.output], stdin=subprocess.PIPE, stderr=subprocess.PIPE,
                         universal_newlines=True)
    n = 0
    try:
        for ts, cid, data, fd in frames:
            if cid in ids:
                p.stdin.write(candump_line(ts, cid, data, fd))
                n += 1
    except KeyboardInterrupt:
        pass
    except BrokenPipeError:
        pass        # sma_sim stopped reading (a fatal error): its stderr says why
    finally:
        if bus is not None:
            bus.shutdown()
        try:
            p.stdin.close()
        except BrokenPipeError:
            pass
    sys.stderr.write(p.stderr.read())   # a few lines: its summary, or why it failed
    rc = p.wait()
    sys.stderr.write("%s: %d replay-stream frames of node %d handed to %s replay (exit %d)\n"
                     % (PROG, n, a.node, sim, rc))
    return rc


def cmd_log(a, proto):
    if getattr(a, "replay", False):
        return log_replay(a, proto)
    frames, bus = source_frames(a)
    dec = Decoder(proto, a.node, a.rate)
    out = sys.stdout if a.output == "-" else open(a.output, "w", newline="")
    w = csv.writer(out, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    rows = 0
    try:
        for ts, cid, data, _fd in frames:
            for r in dec.feed(ts, cid, data):
                w.writerow([fmt(r.get(c, float("nan"))) for c in CSV_COLUMNS])
                rows += 1
    except KeyboardInterrupt:
        pass
    finally:
        if bus is not None:
            bus.shutdown()
        if out is not sys.stdout:
            out.close()
    sys.stderr.write("%s: %d rows\n" % (PROG, rows))
    for line in dec.report():
        sys.stderr.write("%s: %s\n" % (PROG, line))
    raw = [n for n, _ in dec.last.get("_other", []) if n == "tlm_raw"]
    if raw:
        sys.stderr.write("%s: %d tlm_raw frames (the replay stream): log --replay reruns the "
                         "board's core on them for every signal of every tick\n"
                         % (PROG, len(raw)))
    return 1 if dec.lost_total() else 0


def status_line(proto, st):
    if not st:
        return "no heartbeat yet"
    lim = int(st.get("limits", 0))
    names = ["PID_SAT", "RAPID_L", "RAPID_R", "ANTIOVERLOAD", "ANTISLACK", "POS_SAT"]
    flags = ",".join(n for i, n in enumerate(names) if lim & (1 << i)) or "-"
    return "state %-8s mode %-8s fault %-10s limits %-20s uptime %8.2f s  isr %5.1f %%" % (
        proto.enum_name("state", st["state"]), proto.enum_name("mode", st["mode"]),
        proto.enum_name("fault", st["fault"]), flags, st["uptime"], st["isr_load"])


def cmd_monitor(a, proto):
    frames, bus = source_frames(a)
    dec = Decoder(proto, a.node, a.rate)
    shown = ["fm_l_n", "fm_r_n", "f_ref_n", "p_l_w", "p_r_w", "i_l_a", "i_r_a",
             "r_l_ohm", "r_r_ohm", "theta_deg"]
    last_print = None
    live = bus is not None and sys.stdout.isatty()
    try:
        for ts, cid, data, _fd in frames:
            dec.feed(ts, cid, data)
            if last_print is None or ts - last_print >= a.every:
                last_print = ts
                vals = "  ".join("%s %8.4g" % (c, dec.last.get(c, float("nan"))) for c in shown)
                c = dec.counters
                rx = ("rx ok %d refused %d ignored %d  board dropped %d" % (
                    c["rx_ok"], c["rx_refused"], c["rx_ignored"], c["tlm_dropped"])
                      if c else "no status frame yet")
                text = "%10.3f  %s\n            %s  lost %d\n            %s" % (
                    ts, status_line(proto, dec.status), vals, dec.lost_total(), rx)
                sys.stdout.write(("\x1b[2J\x1b[H" if live else "") + text + "\n")
                sys.stdout.flush()
    except KeyboardInterrupt:
        pass
    finally:
        if bus is not None:
            bus.shutdown()
    return 0


def cmd_plot(a, proto):
    import tempfile
    import sma_plot
    tmp = None
    path = a.csv
    try:
        if path is None:
            fd, tmp = tempfile.mkstemp(suffix=".csv", prefix="smactl_")
            os.close(fd)
            la = argparse.Namespace(**vars(a))
            la.output = tmp
            rc = cmd_log(la, proto)
            if rc not in (0, 1):
                return rc
            path = tmp
        columns = sma_plot.read_run(path)
        layout = sma_plot.dominant_mode(columns["mode"])
        d = sma_plot.derive(columns, a.postfilter)
        d = sma_plot.crop(d, a.tmin, a.tmax)
        src = a.csv or a.candump or ("%s/%s" % (a.interface, a.channel))
        title = a.title or "%s (%s mode)" % (os.path.basename(src),
                                             sma_plot.MODE_NAMES.get(layout, "?"))
        fig = sma_plot.make_figure(d, layout, title, a.postfilter)
        sma_plot.write_png(fig, a.plot_output)
    except sma_plot.PlotError as exc:
        raise UserError(str(exc))
    finally:
        if tmp is not None:
            os.unlink(tmp)
    return 0


def send(bus, proto, name, values, node):
    import can
    cid, data = proto.encode(name, values, node)
    m = proto.by_name[name]
    bus.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False,
                         is_fd=m.fd, bitrate_switch=m.fd))
    return cid


def wait_for(bus, proto, name, node, timeout, req_func=None):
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


def _ack_result(proto, v):
    err = proto.enum_name("proto_err", v["err"])
    if v["err"] != 0:
        sys.stderr.write("%s: refused: %s (detail %d)\n" % (PROG, err, v["detail"]))
        return 1
    print("ok")
    return 0


def cmd_cmd(a, proto):
    bus = open_bus(a, filters=["ack"])
    try:
        what = a.what
        node = a.node
        if what in ("arm", "disarm", "clear", "estop", "tare", "keepalive"):
            c = {"clear": "CLEAR_FAULTS"}.get(what, what.upper())
            if a.broadcast:
                send(bus, proto, "bcast", {"cmd": c}, node)
                return 0
            name, values = "command", {"cmd": c}
        elif what == "mode":
            name, values = "set_mode", {"mode": a.args[0].upper()}
        elif what == "setpoint":
            name, values = "setpoint", {"ref": float(a.args[0])}
        elif what == "waveform" and a.seg is None:
            return waveform_program(bus, proto, a)
        elif what == "waveform":
            if len(a.args) != 4:
                raise UserError("waveform --seg K needs SHAPE AMP OFFSET PERIOD")
            shape, amp, off, period = a.args[:4]
            name, values = "waveform", {"shape": shape.upper(), "seg": a.seg,
                                        "amplitude": float(amp), "offset": float(off),
                                        "period": float(period), "repeat": a.repeat}
        elif what == "rate":
            name, values = "stream_rate", {"stream": a.args[0].upper(), "div": int(a.args[1])}
        else:
            raise UserError("unknown command %r" % what)
        try:
            cid = send(bus, proto, name, values, node)
        except (KeyError, ValueError, IndexError) as exc:
            raise UserError("%s: %s" % (what, exc))
        if a.no_wait:
            return 0
        _, v = wait_for(bus, proto, "ack", node, a.timeout, req_func=cid >> proto.node_bits)
        return _ack_result(proto, v)
    finally:
        bus.shutdown()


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


def waveform_program(bus, proto, a):
    """Send a whole program: its segments 0..n-1, then the OFF frame that
    publishes it (the board starts it whole at its next tick, so the
    sequence plays without bus jitter). Every frame is acknowledged."""
    if a.file:
        try:
            with open(a.file) as f:
                text = f.read()
        except OSError as exc:
            raise UserError("%s: %s" % (a.file, exc.strerror))
    else:
        text = " ".join(a.args)
    segs = parse_waveform(text, proto)
    frames = [{"shape": sh, "seg": k, "amplitude": amp, "offset": off, "period": dur,
               "repeat": 0} for k, (sh, amp, off, dur) in enumerate(segs)]
    frames.append({"shape": "OFF", "seg": len(segs), "amplitude": 0.0, "offset": 0.0,
                   "period": 0.001, "repeat": a.repeat})
    for v in frames:
        try:
            cid = send(bus, proto, "waveform", v, a.node)
        except (KeyError, ValueError) as exc:
            raise UserError("waveform segment %d: %s" % (v["seg"], exc))
        if a.no_wait:
            continue
        _, r = wait_for(bus, proto, "ack", a.node, a.timeout, req_func=cid >> proto.node_bits)
        if r["err"] != 0:
            sys.stderr.write("%s: waveform segment %d refused: %s\n" % (
                PROG, v["seg"], proto.enum_name("proto_err", r["err"])))
            return 1
    print("ok: %s" % ("generator stopped" if not segs else "%d segments, repeat %s" % (
        len(segs), a.repeat or "forever")))
    return 0


# ------------------------------------------------------------------ capture

CAP_TO_FD = {"F_REF": "f_ref", "FM_L": "fm_l", "FM_R": "fm_r", "FRAW_L": "fraw_l",
             "FRAW_R": "fraw_r", "THETA": "theta", "THETA_REF": "theta_ref", "P_L": "p_l",
             "P_R": "p_r", "P_DIFF": "p_diff", "I_L": "i_l", "I_R": "i_r", "R_L": "r_l",
             "R_R": "r_r"}


def cap_signal(proto, name):
    """(enum value, tlm_fd Signal) of a capture signal name like fm_l."""
    key = name.strip().upper()
    if key not in CAP_TO_FD:
        raise UserError("capture signal %r: one of %s" % (
            name, ", ".join(v for v in CAP_TO_FD.values())))
    sig = [x for x in proto.by_name["tlm_fd"].samples[0] if x.base == CAP_TO_FD[key]][0]
    return proto.enums["cap_sig"][key], sig


def capture_setup(proto, a):
    names = [x.strip() for x in a.signals.split(",") if x.strip()]
    trig = a.trigger.split(":")
    kind = trig[0].upper()
    if kind not in proto.enums["cap_trig"]:
        raise UserError("--trigger %r: immediate, fault, rising:SIGNAL:LEVEL or "
                        "falling:SIGNAL:LEVEL" % a.trigger)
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
    cfg.update({"trigger": kind, "level": level, "pre_pct": a.pre, "div": a.div,
                "pace": a.pace})
    return cfg, sigs


def capture_readout(bus, proto, a, info):
    """Read the frozen buffer (CAPTURE_READ); again when a frame was lost.
    Returns the word list."""
    nch, n = int(info["nch"]), int(info["n_samples"])
    total = (n * nch + 2) // 3
    # The board's buffer stays frozen, so every readout sends the same
    # frames: a frame lost in one readout is taken from the next.
    words = [None] * (total * 3)
    got = 0
    for attempt in range(1, a.retries + 1):
        cid = send(bus, proto, "command", {"cmd": "CAPTURE_READ"}, a.node)
        _, r = wait_for(bus, proto, "ack", a.node, a.timeout, req_func=cid >> proto.node_bits)
        if r["err"] != 0:
            raise UserError("CAPTURE_READ refused: %s" % proto.enum_name("proto_err", r["err"]))
        before = got
        last = time.monotonic()
        t0 = last
        while got < total and time.monotonic() - last < a.timeout:
            msg = bus.recv(timeout=0.1)
            if msg is None:
                continue
            m = proto.message_of(msg.arbitration_id)
            if m is None or m.name != "capture_data" or proto.node_of(msg.arbitration_id) != a.node:
                continue
            _, v = proto.decode(msg.arbitration_id, bytes(msg.data))
            k = int(v["seq"])
            if k < total and words[3 * k] is None:
                words[3 * k:3 * k + 3] = [v["w0"], v["w1"], v["w2"]]
                got += 1
            last = time.monotonic()
            if got % 2000 == 0:
                sys.stderr.write("%s: capture readout %d/%d frames\n" % (PROG, got, total))
        lost = total - got
        sys.stderr.write("%s: readout %d: %d new frames in %.1f s, %d of %d still missing\n" % (
            PROG, attempt, got - before, time.monotonic() - t0, lost, total))
        if lost == 0:
            return words[:n * nch]
    raise UserError("capture readout lost frames %d times (see --retries)" % a.retries)


def cmd_capture(a, proto):
    cfg, sigs = capture_setup(proto, a)
    bus = open_bus(a, filters=["ack", "capture_info", "capture_data"])
    try:
        for name, values in (("capture_cfg", cfg), ("command", {"cmd": "CAPTURE_ARM"})):
            cid = send(bus, proto, name, values, a.node)
            _, r = wait_for(bus, proto, "ack", a.node, a.timeout, req_func=cid >> proto.node_bits)
            if r["err"] != 0:
                raise UserError("%s refused: %s" % (name, proto.enum_name("proto_err", r["err"])))
        sys.stderr.write("%s: armed (%s trigger), waiting up to %g s\n" % (
            PROG, a.trigger, a.wait))
        end = time.monotonic() + a.wait
        info = None
        while time.monotonic() < end:
            name, v = wait_for(bus, proto, "capture_info", a.node,
                               max(0.01, end - time.monotonic()))
            if proto.enum_name("cap_state", v["state"]) == "DONE":
                info = v
                break
            sys.stderr.write("%s: capture %s\n" % (PROG, proto.enum_name("cap_state", v["state"])))
        if info is None:
            raise UserError("the capture did not finish within %g s (no trigger?)" % a.wait)
        words = capture_readout(bus, proto, a, info)
    finally:
        bus.shutdown()
    nch, pre = int(info["nch"]), int(info["pre"])
    cols = ["t_s", "tick"] + [FD_MAP[s.base] for _, s in sigs]
    rows = []
    for k in range(int(info["n_samples"])):
        row = [(k - pre) * a.div / a.rate, (int(info["tick0"]) + k * a.div) & 0xFFFFFF]
        for c, (_, s) in enumerate(sigs):
            raw = words[k * nch + c]
            row.append(float("nan") if raw == -32768 and s.base in ("r_l", "r_r")
                       else raw * s.scale)
        rows.append(row)
    with open(a.output, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(x) for x in r])
    sys.stderr.write("%s: %d samples of %d signals -> %s (t_s = 0 at the trigger; tick = low 24 "
                     "bits of the control tick)\n" % (PROG, len(rows), nch, a.output))
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(len(sigs), 1, sharex=True, figsize=(8, 2.2 * len(sigs)),
                               squeeze=False)
        t = [r[0] for r in rows]
        for c, (_, s) in enumerate(sigs):
            ax[c][0].plot(t, [r[2 + c] for r in rows], lw=0.8)
            ax[c][0].axvline(0.0, color="r", lw=0.6)
            ax[c][0].set_ylabel("%s [%s]" % (s.base, s.unit))
        ax[-1][0].set_xlabel("time from trigger [s]")
        fig.tight_layout()
        fig.savefig(a.plot, dpi=120)
        sys.stderr.write("%s: plot -> %s\n" % (PROG, a.plot))
    return 0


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


def cmd_param(a, proto):
    if a.what == "list" and a.channel is None:
        for r in proto.params:
            print("%3d %-20s %12g  %-10s [%g, %g]%s" % (
                proto.params.index(r), r["key"], r["def"], r["unit"], r["min"], r["max"],
                " int" if r["integer"] else ""))
        return 0
    bus = open_bus(a, filters=["ack", "param_rsp"])
    try:
        if a.what in ("list", "save"):
            lines = []
            for i, r in enumerate(proto.params):
                v = param_request(bus, proto, a.node, i, "GET", 0.0, a.timeout)
                lines.append("%s = %.9g" % (r["key"], v["value"]))
            if a.what == "list":
                print("\n".join(lines))
            else:
                with open(a.args[0], "w") as f:
                    f.write("# smadrive parameter profile (smactl param save)\n")
                    f.write("\n".join(lines) + "\n")
            return 0
        if a.what == "get":
            v = param_request(bus, proto, a.node, a.args[0], "GET", 0.0, a.timeout)
            print("%s = %.9g" % (a.args[0], v["value"]))
            return 0
        if a.what in ("set", "load"):
            if a.what == "set":
                pairs = [(a.args[0], a.args[1])]
            else:
                pairs = read_profile(a.args[0])
            for key, text in pairs:
                try:
                    val = float(text)
                except ValueError:
                    raise UserError("%s = %r: not a number" % (key, text))
                v = param_request(bus, proto, a.node, key, "SET", val, a.timeout)
                if v["err"] != 0:
                    r = proto.params[param_index(proto, key)]
                    blamed = int(v.get("bad_key", 255))
                    other = ""
                    if blamed < len(proto.params) and proto.params[blamed]["key"] != key:
                        # The set as a whole fails: the board names the key
                        # that no longer fits (e.g. filter.wc for a rate).
                        # Its value is a courtesy: no answer still leaves
                        # the refusal itself to report.
                        try:
                            bv = "%.9g" % param_request(bus, proto, a.node, blamed, "GET", 0.0,
                                                        a.timeout)["value"]
                        except UserError:
                            bv = "?"
                        other = "; the set would make %s = %s invalid" % (
                            proto.params[blamed]["key"], bv)
                    sys.stderr.write("%s: %s = %s refused: %s (%d); valid range [%g, %g] %s%s\n" % (
                        PROG, key, text, proto.enum_name("prm_err", v["err"]), v["err"],
                        r["min"], r["max"], r["unit"], other))
                    return 1
                print("%s = %.9g" % (key, v["value"]))
                if key == "ctl.rate_hz":
                    # Boot-time value (docs/protocol.md): stored, not live.
                    print("%s: note: ctl.rate_hz takes effect at the next boot "
                          "(param save, then reset the board)" % PROG)
            return 0
        raise UserError("unknown param command %r" % a.what)
    finally:
        bus.shutdown()


def read_profile(path):
    pairs = []
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            k, sep, v = line.partition("=")
            if not sep:
                raise UserError("%s:%d: expected key = value" % (path, lineno))
            pairs.append((k.strip(), v.strip()))
    return pairs


# ------------------------------------------------------------------ config

def config_request(bus, proto, node, op, timeout):
    """config_req -> config_rsp values (dict)."""
    send(bus, proto, "config_req", {"op": op}, node)
    name, v = wait_for(bus, proto, "config_rsp", node, timeout)
    if name == "ack":
        raise UserError("config request refused: %s" % proto.enum_name("proto_err", v["err"]))
    return v


def config_line(proto, node, v):
    slot = v["live_slot"]
    if slot is None or slot == 255 or (isinstance(slot, float) and math.isnan(slot)):
        where = "no stored record (compiled defaults)"
    else:
        where = "slot %d live, sequence %d, layout %d" % (int(slot), int(v["seq"]), int(v["layout"]))
    cal = "yes" if int(v["calibrated"]) else "NO (arming refused until a calibration is saved)"
    line = "node %d: %s; calibrated: %s; last save/load: %s" % (
        node, where, cal, proto.enum_name("cfg_status", v["status"]))
    if int(v["migrated"]):
        line += "; %d keys migrated from another layout" % int(v["migrated"])
    return line


def config_read_all(bus, proto, node, timeout):
    """Every parameter's value on the board, in table order: [(key, value)]."""
    out = []
    for i, r in enumerate(proto.params):
        v = param_request(bus, proto, node, i, "GET", 0.0, timeout)
        out.append((r["key"], float(v["value"])))
    return out


def config_profile(proto, path):
    """A profile's (key, value, text) list, every key and value checked
    against the table (range, whole number) before anything is sent."""
    import struct
    if not os.path.exists(path):
        raise UserError("%s: no such file" % path)
    out = []
    for key, text in read_profile(path):
        try:
            idx = [r["key"] for r in proto.params].index(key)
        except ValueError:
            raise UserError("%s: %s: unknown parameter key (see 'smactl param list')" % (path, key))
        r = proto.params[idx]
        try:
            val = float(text)
        except ValueError:
            raise UserError("%s: %s = %r: not a number" % (path, key, text))
        val = struct.unpack("<f", struct.pack("<f", val))[0]   # the board's float32
        if not math.isfinite(val) or not r["min"] <= val <= r["max"] or (
                r["integer"] and val != int(val)):
            raise UserError("%s: %s = %s: out of range; valid range [%g, %g] %s%s" % (
                path, key, text, r["min"], r["max"], r["unit"],
                " (whole number)" if r["integer"] else ""))
        out.append((key, val, text))
    return out


def f32(x):
    import struct
    return struct.pack("<f", float(x))


def cmd_config(a, proto):
    what, node = a.what, a.node
    if what in ("export", "import", "diff") and len(a.args) != 1:
        raise UserError("config %s needs one FILE" % what)
    if what in ("show", "save", "load") and a.args:
        raise UserError("config %s takes no argument" % what)
    profile = config_profile(proto, a.args[0]) if what in ("import", "diff") else None
    bus = open_bus(a, filters=["ack", "param_rsp", "config_rsp"])
    try:
        if what == "show":
            print(config_line(proto, node, config_request(bus, proto, node, "INFO", a.timeout)))
            return 0
        if what == "save":
            before = config_request(bus, proto, node, "INFO", a.timeout)
            v = param_request(bus, proto, node, 0, "SAVE", 0.0, a.timeout)
            after = config_request(bus, proto, node, "INFO", a.timeout)
            st = proto.enum_name("cfg_status", after["status"])
            if v["err"] != 0 or st != "OK" or (
                    int(before["calibrated"]) and int(after["seq"]) == int(before["seq"])):
                why = proto.enum_name("prm_err", v["err"]) if v["err"] != 0 else st
                bad = "" if v.get("bad_key", 255) == 255 else " (%s)" % proto.params[v["bad_key"]]["key"]
                sys.stderr.write("%s: save refused: %s%s; the previous configuration stands\n" % (
                    PROG, why, bad))
                sys.stderr.write("%s: %s\n" % (PROG, config_line(proto, node, after)))
                return 1
            print("saved: " + config_line(proto, node, after))
            return 0
        if what == "load":
            v = config_request(bus, proto, node, "LOAD", a.timeout)
            st = proto.enum_name("cfg_status", v["status"])
            if st != "OK":
                sys.stderr.write("%s: load refused: %s; live parameters unchanged\n" % (PROG, st))
                return 1
            print("loaded: " + config_line(proto, node, v))
            return 0
        if what == "export":
            info = config_request(bus, proto, node, "INFO", a.timeout)
            values = config_read_all(bus, proto, node, a.timeout)
            with open(a.args[0], "w") as f:
                f.write("# smadrive configuration profile (smactl config export)\n")
                f.write("# %s\n" % config_line(proto, node, info))
                for key, val in values:
                    f.write("%s = %.9g\n" % (key, val))
            print("exported %d parameters to %s" % (len(values), a.args[0]))
            return 0
        if what == "diff":
            board = dict(config_read_all(bus, proto, node, a.timeout))
            n = 0
            for key, val, text in profile:
                if f32(board[key]) != f32(val):
                    print("%-20s board %.9g  file %s" % (key, board[key], text))
                    n += 1
            print("%d of %d parameters differ" % (n, len(profile)))
            return 1 if n else 0
        if what == "import":
            for key, val, text in profile:
                v = param_request(bus, proto, node, key, "SET", val, a.timeout)
                if v["err"] != 0:
                    r = proto.params[param_index(proto, key)]
                    sys.stderr.write("%s: %s = %s refused: %s (%d); valid range [%g, %g] %s; "
                                     "the keys before it were set, nothing saved\n" % (
                                         PROG, key, text, proto.enum_name("prm_err", v["err"]),
                                         v["err"], r["min"], r["max"], r["unit"]))
                    return 1
            print("imported %d parameters (live, not saved: smactl config save)" % len(profile))
            return 0
        raise UserError("unknown config command %r" % what)
    finally:
        bus.shutdown()


# ------------------------------------------------------------------ CLI

def parse_args(argv):
    ap = argparse.ArgumentParser(prog=PROG, description="smadrive CAN tool")
    sub = ap.add_subparsers(dest="command", required=True)

    def bus_opts(p):
        p.add_argument("--interface", default="socketcan", help="python-can interface")
        p.add_argument("--channel", help="e.g. can0, vcan0")
        p.add_argument("--fd", action="store_true", help="CAN FD bus")
        p.add_argument("--node", type=int, default=1, help="board node id 0..31")
        p.add_argument("--protocol", default=protocol.DEFAULT_PATH)

    def src_opts(p):
        bus_opts(p)
        p.add_argument("--candump", help="read frames from a candump log instead of a bus")
        p.add_argument("--duration", type=float, help="stop a live capture after S seconds")
        p.add_argument("--rate", type=float, default=5000.0, help="control rate, Hz")

    p = sub.add_parser("monitor")
    src_opts(p)
    p.add_argument("--every", type=float, default=0.5, help="seconds between table updates")
    p = sub.add_parser("log")
    src_opts(p)
    p.add_argument("-o", "--output", required=True)
    p.add_argument("--replay", action="store_true",
                   help="the replay stream (stream_rate TLM_RAW 1): rerun the board's core "
                        "with sma_sim replay, every signal of every tick")
    p.add_argument("--sim", help="sma_sim for --replay (default: $SMA_SIM, PATH, this tree's build)")
    p = sub.add_parser("plot")
    src_opts(p)
    p.add_argument("csv", nargs="?", help="a CSV written by smactl log or sma_sim")
    p.add_argument("-o", "--output", dest="plot_output", required=True)
    p.add_argument("--title")
    p.add_argument("--postfilter", action="store_true")
    p.add_argument("--tmin", type=float)
    p.add_argument("--tmax", type=float)
    p = sub.add_parser("cmd")
    bus_opts(p)
    p.add_argument("what")
    p.add_argument("args", nargs="*")
    p.add_argument("--seg", type=int, default=None,
                   help="waveform: send one raw segment K instead of a whole program")
    p.add_argument("--repeat", type=int, default=0, help="waveform: repetitions, 0 = forever")
    p.add_argument("--file", help="waveform: read the program from FILE")
    p.add_argument("--broadcast", action="store_true", help="id 0x000: every board")
    p.add_argument("--no-wait", action="store_true")
    p.add_argument("--timeout", type=float, default=1.0)
    p = sub.add_parser("capture", help="arm the board's capture buffer, read it out to CSV")
    bus_opts(p)
    p.add_argument("-o", "--output", required=True, help="CSV (units in the column names)")
    p.add_argument("--signals", default="fm_l,fm_r,f_ref", help="1-3 of " +
                   ",".join(CAP_TO_FD.values()))
    p.add_argument("--trigger", default="immediate",
                   help="immediate | fault | rising:SIGNAL:LEVEL | falling:SIGNAL:LEVEL")
    p.add_argument("--pre", type=int, default=10, help="%% of the buffer before the trigger")
    p.add_argument("--div", type=int, default=1, help="record every DIV-th tick")
    p.add_argument("--pace", type=int, default=2, help="readout: a frame every PACE ticks")
    p.add_argument("--rate", type=float, default=5000.0, help="control rate, Hz")
    p.add_argument("--wait", type=float, default=30.0, help="seconds to wait for the trigger")
    p.add_argument("--timeout", type=float, default=1.0, help="seconds of silence = no answer")
    p.add_argument("--retries", type=int, default=3, help="readouts to try when frames are lost")
    p.add_argument("--plot", help="also write a PNG of the capture")
    p = sub.add_parser("param")
    bus_opts(p)
    p.add_argument("what", choices=["list", "get", "set", "save", "load"])
    p.add_argument("args", nargs="*")
    p.add_argument("--timeout", type=float, default=1.0)
    p = sub.add_parser("config", help="the board's stored configuration (flash)")
    bus_opts(p)
    p.add_argument("what", choices=["show", "save", "load", "export", "import", "diff"])
    p.add_argument("args", nargs="*")
    p.add_argument("--timeout", type=float, default=2.0, help="a save takes about 50 ms")
    sysid.add_parser(sub, bus_opts, src_opts)
    a = ap.parse_args(argv)
    if not 0 <= a.node <= 31:
        ap.error("--node %d: expected 0..31" % a.node)
    return a


def main(argv=None):
    try:
        a = parse_args(argv)
        proto = protocol.Protocol(a.protocol)
        return {"log": cmd_log, "monitor": cmd_monitor, "plot": cmd_plot, "cmd": cmd_cmd,
                "param": cmd_param, "config": cmd_config, "capture": cmd_capture, "sysid": sysid.cmd_sysid}[a.command](a, proto)
    except UserError as exc:
        sys.stderr.write("%s: error: %s\n" % (PROG, exc))
        return 2
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
