"""smactl log: telemetry of one node -> CSV (a row per control tick on the
CAN FD stream, per decimated sample on classic streams)."""

import csv
import os
import shutil
import subprocess
import sys

from .common import (PROG, REPO, AtomicFile, Progress, UserError, check_output, fmt,
                     fmt_time, warn)
from .decode import CSV_COLUMNS, Decoder
from .frames import LogSource, bus_frames, candump_line, open_bus

REPLAY_FRAMES = ("tlm_raw", "replay_cmd", "replay_blob")


class Source:
    """The frames of --candump LOG or of a live bus, with what is needed
    to report on them afterwards."""

    def __init__(self, a, proto, filters=None, raw=None):
        self.log = self.bus = None
        self.raw = raw
        if getattr(a, "candump", None):
            self.log = LogSource(a.candump)
            self.it = iter(self.log)
        elif getattr(a, "channel", None):
            self.bus = open_bus(a.interface, a.channel, a.fd, getattr(a, "bitrate", None),
                                getattr(a, "data_bitrate", None), filters=filters, proto=proto,
                                node=a.node)
            self.it = bus_frames(self.bus, a.duration, raw)
        else:
            raise UserError("give --candump LOG or a bus (--interface ... --channel ...)")

    def __iter__(self):
        return self.it

    def where(self):
        return self.log.where() if self.log else "frame"

    def position(self):
        return self.log.position() if self.log else None

    def size(self):
        return self.log.size if self.log else None

    def close(self):
        if self.bus is not None:
            self.bus.shutdown()
            self.bus = None

    def report(self):
        for line in (self.log.report() if self.log else []):
            warn(line)


def decode_rows(a, proto, src, progress_what, on_row):
    """Feed every frame of src to a Decoder; on_row(row) per row. Returns
    the decoder; progress on stderr for long work."""
    dec = Decoder(proto, a.node, a.rate, absolute=getattr(a, "abs_time", False))
    dec.where = src.where
    prog = Progress(progress_what, getattr(a, "quiet", False), src.size())
    n = 0
    try:
        for ts, cid, data, _fd in src:
            for r in dec.feed(ts, cid, data):
                on_row(r)
            n += 1
            if n & 1023 == 0:
                prog.tick(n, dec.t_last, src.position())
    except KeyboardInterrupt:
        pass
    finally:
        src.close()
    return dec


def row_cells(r):
    return [fmt_time(r["t_s"])] + [fmt(r.get(c, float("nan"))) for c in CSV_COLUMNS[1:]]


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


def log_replay(a, proto):
    """The replay stream (TLM_RAW): every frame to `sma_sim replay`, which
    reruns the board's core and writes every signal of every tick."""
    if a.output == "-":
        raise UserError("--replay writes a file: give -o FILE")
    sim = find_sma_sim(a)
    ids = set(proto.by_name[n].can_id(a.node) for n in REPLAY_FRAMES)
    src = Source(a, proto)
    p = subprocess.Popen([sim, "replay", "--candump", "-", "--node", str(a.node),
                          "--csv", a.output], stdin=subprocess.PIPE, stderr=subprocess.PIPE,
                         universal_newlines=True)
    # sma_sim replay reads from the pipe as fast as it reruns the core, so
    # the frames read here are the work done (progress as log's and plot's)
    prog = Progress("log --replay", getattr(a, "quiet", False), src.size())
    n = seen = 0
    t_first = None
    try:
        for ts, cid, data, fd in src:
            if t_first is None:
                t_first = ts
            if cid in ids:
                p.stdin.write(candump_line(ts, cid, data, fd))
                n += 1
            seen += 1
            if seen & 1023 == 0:
                prog.tick(seen, ts - t_first, src.position())
    except KeyboardInterrupt:
        pass
    except BrokenPipeError:
        pass        # sma_sim stopped reading (a fatal error): its stderr says why
    finally:
        src.close()
        try:
            p.stdin.close()
        except BrokenPipeError:
            pass
    sys.stderr.write(p.stderr.read())   # a few lines: its summary, or why it failed
    rc = p.wait()
    src.report()
    warn("%d replay-stream frames of node %d handed to %s replay (exit %d)" % (n, a.node, sim, rc))
    return rc


def cmd_log(a, proto):
    if getattr(a, "replay", False):
        return log_replay(a, proto)
    check_output(a.output, None, "-o")
    raw = None
    if getattr(a, "raw", None):
        check_output(a.raw, (".log",), "--raw")
        raw = AtomicFile(a.raw)
    src = Source(a, proto, raw=raw.f if raw else None)
    out = None if a.output == "-" else AtomicFile(a.output)
    fh = sys.stdout if out is None else out.f
    w = csv.writer(fh, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    rows = [0]

    def on_row(r):
        w.writerow(row_cells(r))
        rows[0] += 1
    try:
        dec = decode_rows(a, proto, src, "log", on_row)
    except BaseException:
        for f in (out, raw):
            if f is not None:
                f.discard()
        raise
    if raw is not None:
        raw.commit()
    src.report()
    if rows[0] == 0 and src.log is not None and not dec.nodes_seen.get(a.node):
        # the node asked for is not on this log: a user's mistake
        if out is not None:
            out.discard()
        raise UserError("%s: %s; nothing written" % (a.candump, dec.absent_message()))
    if out is not None:
        out.commit()
    warn("%d rows%s" % (rows[0], "" if a.output == "-" else " -> %s" % a.output))
    for line in dec.report():
        warn(line)
    raw_n = [n for n, _ in dec.last.get("_other", []) if n == "tlm_raw"]
    if raw_n:
        warn("%d tlm_raw frames (the replay stream): log --replay reruns the board's core on "
             "them for every signal of every tick" % len(raw_n))
    lossy = dec.lost_total() or (src.log is not None and src.log.bad) or dec.malformed
    return 1 if lossy else 0
