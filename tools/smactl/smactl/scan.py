"""smactl scan: every board on a bus, one row each, from its heartbeat and
its answer to IDENTIFY (docs/protocol.md "Boards on a bus").

scan listens for LISTEN_S seconds: each board's heartbeat (10 Hz, always
on) gives its node, state and fault. A broadcast IDENTIFY at the start is
answered by every board with identify (version, protocol, build id), uid_lo
and uid_hi (the MCU's 96-bit unique ID, the board's serial number). A board
seen only by its heartbeat (its answer lost, or it booted after the
broadcast) is asked again at its own node. Two boards at one node show as a
conflict (their UIDs differ).
"""

import sys
import time

from .common import UserError
from .frames import open_bus

# 12 heartbeat periods (protocol.yaml heartbeat rate_hz 10): a board that
# is up shows in the first 0.1 s; the rest is margin for a laptop whose
# receive thread is descheduled.
LISTEN_S = 1.2
IDENT_MSGS = ("identify", "uid_lo", "uid_hi")


class Scan:
    """What the frames of a bus say about its boards, node by node."""

    def __init__(self, proto):
        self.proto = proto
        self.nodes = {}

    def _node(self, n):
        return self.nodes.setdefault(n, {"node": n, "hb": None, "ident": None, "lo": None,
                                         "hi": None, "uids": set(), "t_hb": None})

    def feed(self, ts, cid, data):
        """One received frame; returns the message name it was, or None."""
        m = self.proto.message_of(cid)
        if m is None or m.name not in ("heartbeat",) + IDENT_MSGS:
            return None
        try:
            _, v = self.proto.decode(cid, data)
        except Exception:   # a frame of the wrong length: not this protocol's board
            return None
        r = self._node(self.proto.node_of(cid))
        if m.name == "heartbeat":
            r["hb"], r["t_hb"] = v, ts
        elif m.name == "identify":
            r["ident"] = v
        elif m.name == "uid_lo":
            r["lo"] = v
        else:
            r["hi"] = v
            if r["lo"] is not None:
                r["uids"].add(uid_text(r["lo"], r["hi"]))
        return m.name

    def unidentified(self):
        return sorted(n for n, r in self.nodes.items()
                      if r["ident"] is None or r["lo"] is None or r["hi"] is None)

    def rows(self):
        """One dict per node, by node: node, version, build, serial, state,
        fault, note."""
        out = []
        for n in sorted(self.nodes):
            r = self.nodes[n]
            i, hb = r["ident"], r["hb"]
            row = {"node": n, "version": "?", "build": "?", "serial": "?", "state": "?",
                   "fault": "?", "note": ""}
            notes = []
            if i is not None:
                row["version"] = "%d.%d.%d" % (i["ver_major"], i["ver_minor"], i["ver_patch"])
                row["build"] = "%08x" % i["build_id"]
                if i["proto"] != self.proto.version:
                    notes.append("protocol %d, this smactl %d" % (i["proto"], self.proto.version))
            else:
                notes.append("no answer to IDENTIFY")
            if r["lo"] is not None and r["hi"] is not None:
                row["serial"] = uid_text(r["lo"], r["hi"])
            if hb is not None:
                row["state"] = self.proto.enum_name("state", hb["state"])
                row["fault"] = self.proto.enum_name("fault", hb["fault"])
            else:
                notes.append("no heartbeat")
            if len(r["uids"]) > 1:
                notes.append("CONFLICT: %d boards answer at this node" % len(r["uids"]))
            row["note"] = "; ".join(notes)
            out.append(row)
        return out


def uid_text(lo, hi):
    """The UID as 24 hex digits, word 2 first (U_ID[95:0], as ST's tools
    print it)."""
    return "%08X%08X%08X" % (hi["w2"], lo["w1"], lo["w0"])


COLUMNS = (("node", 4), ("version", 8), ("build", 8), ("serial", 24), ("state", 8),
           ("fault", 10))


def table(rows):
    """The rows as text: a header, then one line per board (a note, if
    any, in parentheses at its end)."""
    lines = ["node  " + "  ".join("%-*s" % (w, c) for c, w in COLUMNS[1:]).rstrip()]
    for r in rows:
        line = "%4d  " % r["node"] + "  ".join("%-*s" % (w, r[c]) for c, w in COLUMNS[1:])
        line = line.rstrip()
        if r["note"]:
            line += "  (" + r["note"] + ")"
        lines.append(line)
    return "\n".join(lines) + "\n"


def _recv_until(bus, sc, end):
    while True:
        left = end - time.monotonic()
        if left <= 0:
            return
        msg = bus.recv(timeout=left)
        if msg is None:
            return
        if msg.is_error_frame or msg.is_extended_id:
            continue
        sc.feed(msg.timestamp, msg.arbitration_id, bytes(msg.data))


def run(bus, proto, listen_s=LISTEN_S, timeout=0.5):
    """Scan a python-can bus: a Scan with what it found."""
    import can
    sc = Scan(proto)
    cid, data = proto.encode("bcast", {"cmd": "IDENTIFY"})
    bus.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))
    _recv_until(bus, sc, time.monotonic() + listen_s)
    for n in sc.unidentified():
        if sc.nodes[n]["hb"] is None:
            continue
        cid, data = proto.encode("command", {"cmd": "IDENTIFY"}, n)
        bus.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))
    if sc.unidentified():
        _recv_until(bus, sc, time.monotonic() + timeout)
    return sc


def cmd_scan(a, proto):
    if a.listen <= 0 or a.listen > 60:
        raise UserError("--listen %g: expected seconds in (0, 60]" % a.listen)
    names = ("heartbeat",) + IDENT_MSGS
    bus = open_bus(a.interface, a.channel, a.fd, a.bitrate, a.data_bitrate, filters=names,
                   proto=proto, any_node=True)
    try:
        sc = run(bus, proto, a.listen, a.timeout)
    finally:
        bus.shutdown()
    rows = sc.rows()
    if not rows:
        sys.stderr.write("smactl: no board on %s: no heartbeat and no answer to IDENTIFY "
                         "within %g s\n" % (a.channel, a.listen))
        return 1
    sys.stdout.write(table(rows))
    return 0
