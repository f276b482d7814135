"""Telemetry frames of one node -> rows keyed by CSV column (the columns
and units of sma_sim's CSV, docs/protocol.md "smactl")."""

from .common import protocol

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
TELEMETRY = ("tlm_fd", "tlm_force", "tlm_power", "tlm_pos", "heartbeat", "status", "tlm_raw")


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
    """Turns frames of one node into rows (dicts keyed by CSV column).

    Time: a row's t_s is the frame's timestamp (bus or log) counted from
    the first frame fed, rounded to the microsecond (a candump log's
    resolution), so a log recorded with epoch timestamps gives the same
    rows as one starting at 0; absolute=True keeps the timestamps as they
    are (epoch seconds on a live SocketCAN bus). tlm_fd rows sit on the
    board's control ticks: the first frame's time, then 1/rate per tick
    (its sequence counter, so lost frames leave their ticks empty)."""

    def __init__(self, proto, node, rate_hz, absolute=False):
        self.p = proto
        self.node = node
        self.rate = float(rate_hz)
        self.absolute = absolute
        self.origin = None
        self.seq = {}
        self.t0 = None
        self.status = {}
        self.counters = {}
        self.last = {}
        self.unknown = 0
        self.malformed = []        # (where, reason) of frames with a bad length
        self.other_nodes = 0
        self.nodes_seen = {}       # node -> telemetry frames (every node on the bus)
        self.where = None          # callable: position of the current frame (line N)
        self.t_last = None

    def time(self, ts):
        """A frame timestamp -> t_s."""
        if self.origin is None:
            self.origin = ts
        if self.absolute:
            return ts
        return round(ts - self.origin, 6)

    def tracker(self, name):
        if name not in self.seq:
            bits = [s for s in self.p.by_name[name].header if s.name == "seq"][0].bits
            self.seq[name] = SeqTracker(bits)
        return self.seq[name]

    def feed(self, ts, cid, data):
        """Rows completed by this frame (list)."""
        t = self.time(ts)
        self.t_last = t
        m = self.p.message_of(cid)
        if m is None:
            self.unknown += 1
            return []
        if not m.broadcast:
            nd = self.p.node_of(cid)
            if m.name in TELEMETRY:
                self.nodes_seen[nd] = self.nodes_seen.get(nd, 0) + 1
            if nd != self.node:
                self.other_nodes += 1
                return []
        try:
            _, v = self.p.decode(cid, data)
        except protocol.DecodeError as exc:
            self.unknown += 1
            self.malformed.append((self.where() if self.where else "frame", str(exc)))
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
                self.t0 = t - (n - 1) / self.rate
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
                r["t_s"] = t
                r["seq"] = int(v["seq"])
                return [r]
            return []
        self.last.setdefault("_other", []).append((m.name, v))
        return []

    def lost_total(self):
        return sum(t.lost for t in self.seq.values())

    def absent_message(self):
        """Why there are no rows: the nodes that are on the log instead."""
        others = sorted(n for n in self.nodes_seen if n != self.node)
        if not others:
            return "no telemetry frames from node %d (none from any node)" % self.node
        return ("no telemetry frames from node %d; the log has node%s %s (--node %d)"
                % (self.node, "s" if len(others) > 1 else "",
                   ", ".join(str(n) for n in others), others[0]))

    def report(self):
        lines = []
        for name, t in sorted(self.seq.items()):
            lines.append("%s: %d frames, %d lost in %d gaps" % (name, t.frames, t.lost, len(t.gaps)))
            for after, n in t.gaps[:10]:
                lines.append("  gap after seq %d: %d frames" % (after, n))
            if len(t.gaps) > 10:
                lines.append("  ... %d more gaps" % (len(t.gaps) - 10))
        if self.malformed:
            lines.append("%d frames of node %d with a wrong length skipped" % (
                len(self.malformed), self.node))
            for where, why in self.malformed[:10]:
                lines.append("  %s: %s" % (where, why))
        if not self.seq:
            lines.append(self.absent_message())
        return lines
