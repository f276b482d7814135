#!/usr/bin/env python3
"""host_sim's virtual board on a real Linux SocketCAN stack (docs/socketcan.md,
"What `socketcan/bus` checks").

capture.py runs through tools/vm/run.sh (natively where this kernel has
vcan, otherwise in the small qemu VM) and records with candump what
sma_sim --can sends and what can-utils and smactl send to it; the checks
below run here, on the host, on those records:

  fd / classic  armed over the bus (cansend ARM), the board's frames on the
                bus are exactly those it recorded itself (sma_sim --candump
                of the same run); smactl decodes them with no frame lost
                (10 s at full rate on CAN FD, the 1 kHz streams on classic
                CAN) to the run's CSV within half an LSB, each row matched
                to the CSV's row at its time (the board's, through the
                frames both epoch-stamped logs share), not its index; the
                frame rate
                measured from candump's time stamps matches the streams'
                and the bus load it implies is within the limits
  raw           the replay stream (TLM_RAW) alone on the FD bus for 10 s:
                no tlm_raw frame lost, the frames identical to the board's
                own record, and `sma_sim replay` of the bus log reproduces
                every CSV row of the run exactly (the same text in every
                column both have), every keyframe it reaches equal to its
                own state; the measured load within the computed <= 30 %
  mode          stream_rate, smactl `cmd mode single` and a cansend set_mode
                OFF are acknowledged, and the heartbeats then report the mode
  keepalive     while keepalives flow no KEEPALIVE fault; once the bus goes
                silent the heartbeat reports fault 13 within sup.keepalive_s
                plus one heartbeat period (in the board's time)

    SMA_SIM=build/host/host_sim/sma_sim /usr/bin/python3 tests/socketcan/test_bus.py
    [SMA_SOCKETCAN_OUT=DIR] [SMA_SOCKETCAN_PHASES=fd,raw,classic,mode,keepalive,capture]
    [SMA_SOCKETCAN_REUSE=1: check the records already in DIR, capture nothing]
    [SMA_SOCKETCAN_TIMING=0: measure the frame rates but do not check them]

Exit status 77 (CTest SKIP) only when tools/vm/run.sh finds neither vcan
nor a VM it can run.
"""

import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(REPO, "proto"))
sys.path.insert(0, os.path.join(REPO, "tools", "smactl"))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))

import busload  # noqa: E402
import capture  # noqa: E402
import protocol  # noqa: E402
import smactl  # noqa: E402
from sma_pytest import find_sim, read_csv, run_smactl  # noqa: E402
import test_busload  # noqa: E402

RUNNER = os.path.join(REPO, "tools", "vm", "run.sh")
PROTO = protocol.Protocol()
NODE = capture.NODE
RATE_HZ = 5000.0            # ctl.rate_hz default (sma_sim params)
TICK_S = 1.0 / RATE_HZ
HB_PERIOD_S = 1.0 / PROTO.by_name["heartbeat"].rate_hz
KEEPALIVE_FAULT = PROTO.enums["fault"]["KEEPALIVE"]
MODE = PROTO.enums["mode"]
# Frame-rate tolerance: sma_sim paces itself to the wall clock (it sleeps
# whenever it is more than 1 ms ahead), so a run that keeps real time
# matches the stream rate to the pacing jitter over 10 s. Measured under
# TCG on this 2-core machine at load averages of 8 to 13 (other builds):
# the frames lag their ideal times by up to 181 ms (1.08 s with ASan), in
# the first second, and then catch up; over the last 9 s the least-squares
# rate was within 0.6 % in every run. 2 % passes that and fails a board
# that falls behind real time (a CSV row written every tick under TCG ran
# 10 s in 14 s: -29 %).
RATE_TOL = 0.02
# SMA_SOCKETCAN_TIMING=0 (the sanitize preset): rates are measured and
# printed but not checked; an ASan build under TCG keeps real time only
# loosely (measured: its frames up to 1.1 s late mid-run, 6 % off over 9 s).
TIMING = os.environ.get("SMA_SOCKETCAN_TIMING", "1") != "0"
OUT = os.environ.get("SMA_SOCKETCAN_OUT") or tempfile.mkdtemp(prefix="socketcan_")
PHASES = os.environ.get("SMA_SOCKETCAN_PHASES", "fd,raw,classic,mode,keepalive,capture").split(",")



SIM = find_sim()
MAN = {}


def read_log(path):
    return list(smactl.read_candump(path))


def rel_us(frames):
    """Each frame's time in us from its log's first frame. The stamps are
    epoch time (candump -L's and sma_sim --candump's, docs/protocol.md
    "host_sim as a virtual board"); two epoch doubles differ by their
    microseconds to within 0.25 us, so the rounding is exact."""
    t0 = frames[0][0]
    return [int(round((f[0] - t0) * 1e6)) for f in frames]




def lsq_rate(ts):
    """Frames per second: least-squares slope of index against time stamp."""
    n = len(ts)
    mt = sum(ts) / n
    mi = (n - 1) / 2.0
    sxy = sum((t - mt) * (i - mi) for i, t in enumerate(ts))
    sxx = sum((t - mt) ** 2 for t in ts)
    return sxy / sxx


def decoded(frames, name):
    """[(index in frames, values)] of one message from node NODE."""
    m = PROTO.by_name[name]
    cid = m.can_id(NODE)
    return [(i, PROTO.decode(c, d)[1]) for i, (_, c, d, _) in enumerate(frames) if c == cid]


def phase(name):
    ev = MAN.get("phases", {}).get(name)
    if ev is None:
        raise unittest.SkipTest("phase %s not run (SMA_SOCKETCAN_PHASES)" % name)
    if "error" in ev:
        raise AssertionError("capture phase %s failed: %s" % (name, ev["error"]))
    return ev


def board_frames(frames):
    """The frames the board sent (its tx messages), without the laptop's."""
    out = []
    for f in frames:
        m = PROTO.message_of(f[1])
        if m is not None and m.dir == "tx" and PROTO.node_of(f[1]) == NODE:
            out.append(f)
    return out


def check_armed(tc, frames, ev):
    """The phase's cansend ARM went out, was acknowledged, and the board
    left DISARMED: on a bus only the laptop arms it."""
    tc.assertEqual(ev["cansend_arm"]["rc"], 0, ev["cansend_arm"]["stderr"])
    cid = PROTO.by_name["command"].can_id(NODE)
    arm = [i for i, (_, c, d, _) in enumerate(frames)
           if c == cid and d == bytes([PROTO.enums["command"]["ARM"]])]
    tc.assertEqual(len(arm), 1, "ARM frames on the bus")
    func = PROTO.by_name["command"].func
    acks = [(k, v) for k, v in decoded(frames, "ack") if k > arm[0] and v["req_func"] == func]
    tc.assertTrue(acks, "no ack to ARM")
    k, v = acks[0]
    tc.assertEqual(v["err"], 0, "ARM refused: %s" % PROTO.enum_name("proto_err", v["err"]))
    states = [v["state"] for i, v in decoded(frames, "heartbeat") if i > k]
    tc.assertTrue(states, "no heartbeat after the ARM ack")
    st = PROTO.enums["state"]
    tc.assertIn(states[0], (st["ARMED"], st["RUNNING"]),
                "state after ARM: %s" % PROTO.enum_name("state", states[0]))
    return k


class Stream:
    """Checks shared by the FD and the classic stream."""
    name = None
    mode = None
    tlm = None           # the stream's frames, in their order within a sample

    @classmethod
    def setUpClass(cls):
        cls.ev = phase(cls.name)
        cls.log = os.path.join(OUT, cls.name + ".log")
        cls.frames = read_log(cls.log)
        cls.ref = read_log(os.path.join(OUT, cls.name + ".board.log"))
        _, cls.sim_rows = read_csv(os.path.join(OUT, cls.name + ".csv"))
        # CSV rows by tick (--every N: one row per N ticks)
        cls.csv_by_tick = {int(round(float(r["t_s"]) * RATE_HZ)): r for r in cls.sim_rows}
        cls.dec_csv = os.path.join(OUT, cls.name + "_smactl.csv")
        cls.rc, _, cls.err = run_smactl(["log", "--candump", cls.log, "--node", str(NODE),
                                         "-o", cls.dec_csv])
        _, cls.rows = read_csv(cls.dec_csv)

    def board_us(self):
        """The board's time (us, its log's) of each of smactl's rows of the
        bus log, from the row's t_s (the bus log's time from its first
        frame): the board's frames on the bus are its log's, one for one
        (test_frames_identical_to_sma_sim_candump), so a frame's bus time
        names its board time. A tlm_fd row sits on the grid smactl lays
        from the first tlm_fd frame's bus time; a classic row at its
        tlm_force frame's bus time (rows with one stamp in stamp order)."""
        stamps = rel_us(self.frames)
        bus_t = [t for t, f in zip(stamps, self.frames)
                 if PROTO.message_of(f[1]) is not None and PROTO.message_of(f[1]).dir == "tx"
                 and PROTO.node_of(f[1]) == NODE]
        bus = board_frames(self.frames)
        ref_t = rel_us(self.ref)
        cid = PROTO.by_name[self.tlm[-1]].can_id(NODE)
        pairs = [(bt, rt) for bt, rt, f in zip(bus_t, ref_t, bus) if f[1] == cid]
        rows_us = [int(round(float(r["t_s"]) * 1e6)) for r in self.rows]
        if self.name == "fd":
            off = pairs[0][0] - pairs[0][1]
            return [t - off for t in rows_us]
        at = {}
        for bt, rt in pairs:
            at.setdefault(bt, []).append(rt)
        return [at[t].pop(0) if at.get(t) else None for t in rows_us]

    def test_board_ran(self):
        self.assertEqual(self.ev["sim_rc"], 0, "sma_sim --can failed: see %s.sim.err" % self.name)
        with open(os.path.join(OUT, self.name + ".sim.err")) as f:
            err = f.read()
        self.assertNotIn("refused by the socket", err)   # nothing dropped at the sender
        self.assertEqual(self.ev["candump_rc"], 0, self.ev.get("candump_err"))

    def test_armed_over_can(self):
        check_armed(self, self.frames, self.ev)

    def test_frames_identical_to_sma_sim_candump(self):
        got = [(c, d) for _, c, d, _ in board_frames(self.frames)]
        want = [(c, d) for _, c, d, _ in self.ref]
        for k, (g, w) in enumerate(zip(got, want)):
            if g != w:
                self.fail("frame %d differs: bus %03X#%s, sma_sim --candump %03X#%s"
                          % (k, g[0], g[1].hex(), w[0], w[1].hex()))
        self.assertEqual(len(got), len(want), "frames on the bus vs written by --candump")
        fd_flags = [fd for _, _, _, fd in board_frames(self.frames)]
        self.assertEqual(fd_flags, [fd for _, _, _, fd in self.ref], "FD/BRS flags")

    def test_lossless(self):
        n = int(capture.STREAM_S * RATE_HZ) // self.ticks_per_frame
        for name in self.tlm:
            seqs = [v["seq"] for _, v in decoded(self.frames, name)]
            self.assertEqual(len(seqs), n, "%s frames in %g s" % (name, capture.STREAM_S))
            self.assertEqual(seqs[0], 0, "%s: the first frame was not captured" % name)
            self.assertIn("%s: %d frames, 0 lost in 0 gaps" % (name, n), self.err)
        self.assertEqual(self.rc, 0, self.err)
        self.assertEqual(len(self.rows), n * self.rows_per_frame)

    def test_values_match_csv(self):
        cols = self.compare_columns()
        worst = {}
        compared = 0
        board = self.board_us()
        self.assertNotIn(None, board, "a row whose frame is not on the bus")
        ticks = [t * RATE_HZ / 1e6 for t in board]
        self.assertLessEqual(max(abs(t - round(t)) for t in ticks), 1e-3, "rows between ticks")
        ticks = [int(round(t)) for t in ticks]
        # on the board's ticks from the first, a frame's samples stride apart
        self.assertEqual(ticks[0], 0, "the first row's tick")
        self.assertEqual(set(b - a for a, b in zip(ticks, ticks[1:])), {self.csv_stride},
                         "ticks between consecutive rows")
        for j, (r, tick) in enumerate(zip(self.rows, ticks)):
            s = self.csv_by_tick.get(tick)   # the CSV row at the row's board time
            if s is None:
                continue
            compared += 1
            for col, scale in cols.items():
                a, b = float(r[col]), float(s[col])
                if math.isnan(b):
                    self.assertTrue(math.isnan(a), "%s row %d: %r, CSV nan" % (col, j, a))
                    continue
                # half an LSB of the frame's field, plus the CSV's 6-digit print
                tol = scale / 2 + abs(b) * 1e-5 + 1e-9
                self.assertLessEqual(abs(a - b), tol, "%s row %d (tick %d): bus %r, CSV %r"
                                     % (col, j, tick, a, b))
                worst[col] = max(worst.get(col, 0.0), abs(a - b) / scale)
        # --every 10: a tenth of the ticks (FD), a half of the samples (classic)
        self.assertGreaterEqual(compared, len(self.rows) * self.csv_stride
                                // self.ev["csv_every"] - 1)
        moving = [c for c in cols if len(set(s[c] for s in self.sim_rows)) > 10]
        self.assertGreaterEqual(len(moving), 6, "the run hardly moves (board not armed?): "
                                "%s" % moving)
        sys.stderr.write("\n%s: %d of %d rows compared with the CSV; worst |error| in LSB: "
                         "%s\n" % (self.name, compared, len(self.rows),
            ", ".join("%s %.2f" % (c, w) for c, w in sorted(worst.items()) if w > 0)))

    def test_rate_and_bus_load(self):
        load = 0.0
        nominal = 0.0
        lines = []
        for name in self.tlm + ["heartbeat"]:
            m = PROTO.by_name[name]
            ts = [self.frames[i][0] for i, _ in decoded(self.frames, name)]
            want = (m.rate_hz if name == "heartbeat"
                    else RATE_HZ / self.ticks_per_frame)
            # the first tenth (1 s) is the start-up transient: sma_sim's first
            # ticks under TCG (and ASan) run late, then catch up
            got = lsq_rate(ts[len(ts) // 10:])
            if TIMING:
                self.assertLessEqual(abs(got / want - 1.0), RATE_TOL, "%s: %.2f frames/s "
                                     "measured, %.2f expected" % (name, got, want))
            lag = [t - ts[0] - k / want for k, t in enumerate(ts)]
            lines.append("%s %.2f/s (expected %.0f, lag %+.1f..%+.1f ms)"
                         % (name, got, want, 1e3 * min(lag), 1e3 * max(lag)))
            load += got * self.frame_time(m)
            nominal += want * self.frame_time(m)
        sys.stderr.write("\n%s: measured %s; bus load %.2f %% measured, %.2f %% computed "
                         "(%s)\n" % (self.name, "; ".join(lines), 100 * load, 100 * nominal,
                                     self.load_note))
        # Where the load limit holds (classic, 60 %) it holds for the streams'
        # rates (test_busload.py); what the bus carried matches those rates
        # within the rate tolerance.
        if self.load_limit is not None:
            self.assertLessEqual(nominal, self.load_limit)
        if not TIMING:
            self.skipTest("SMA_SOCKETCAN_TIMING=0: measured rates printed, not checked")
        self.assertLessEqual(abs(load / nominal - 1.0), RATE_TOL)


@unittest.skipIf(SIM is None, "sma_sim not found")
class FdStream(Stream, unittest.TestCase):
    name = "fd"
    mode = "fd"
    tlm = ["tlm_fd"]
    ticks_per_frame = len(PROTO.by_name["tlm_fd"].samples)     # 2
    rows_per_frame = ticks_per_frame
    csv_stride = 1
    # At the board's 1/5 Mbit/s the full-rate stream takes 42.5 %, over the
    # 30 % limit (test_busload.py, docs/protocol.md "Bus load"): no limit
    # is claimed; what is checked is that the bus carried the computed load.
    load_limit = None
    load_note = "1/%g Mbit/s, worst-case stuffing; the 30 %% limit is not met" % (
        test_busload.FD_DATA_BPS_BOARD / 1e6)

    @staticmethod
    def frame_time(m):
        if m.fd:
            return busload.fd_frame_time_s(m.dlc, test_busload.FD_NOMINAL_BPS,
                                           test_busload.FD_DATA_BPS_BOARD)
        return busload.classic_frame_time_s(m.dlc, test_busload.FD_NOMINAL_BPS)

    def compare_columns(self):
        m = PROTO.by_name["tlm_fd"]
        cols = {smactl.FD_MAP[s.base]: s.scale for s in m.samples[0]}
        cols["mode"] = cols["fault"] = 1.0
        return cols


@unittest.skipIf(SIM is None, "sma_sim not found")
class ClassicStream(Stream, unittest.TestCase):
    name = "classic"
    mode = "classic"
    tlm = ["tlm_power", "tlm_pos", "tlm_force"]
    ticks_per_frame = 5          # svc_stream.c's default divider: 1 kHz at 5 kHz
    rows_per_frame = 1           # one row per sample, on tlm_force
    csv_stride = 5
    load_limit = test_busload.LIMIT_CLASSIC
    load_note = "1 Mbit/s, worst-case stuffing"

    @staticmethod
    def frame_time(m):
        return busload.classic_frame_time_s(m.dlc, test_busload.CLASSIC_BPS)

    def compare_columns(self):
        cols = {}
        for name, sigs in smactl.CLASSIC_MAP.items():
            m = PROTO.by_name[name]
            for s in m.signals:
                if s.name in sigs:
                    cols[sigs[s.name]] = s.scale
        return cols


@unittest.skipIf(SIM is None, "sma_sim not found")
class RawStream(unittest.TestCase):
    """The replay stream: the board sends every tick's core inputs, the
    laptop reruns the core (sma_sim replay) and gets every signal exactly."""
    name = "raw"

    @classmethod
    def setUpClass(cls):
        cls.ev = phase(cls.name)
        cls.frames = read_log(os.path.join(OUT, cls.name + ".log"))
        cls.ref = read_log(os.path.join(OUT, cls.name + ".board.log"))
        _, cls.sim_rows = read_csv(os.path.join(OUT, cls.name + ".csv"))
        cls.rep_csv = os.path.join(OUT, cls.name + "_replay.csv")
        p = subprocess.run([SIM, "replay", "--candump", os.path.join(OUT, cls.name + ".log"),
                            "--node", str(NODE), "--csv", cls.rep_csv],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                           universal_newlines=True, timeout=300)
        cls.rep_rc, cls.rep_err = p.returncode, p.stderr
        cls.rep_rows = read_csv(cls.rep_csv)[1] if p.returncode == 0 else []

    test_board_ran = Stream.test_board_ran
    test_armed_over_can = Stream.test_armed_over_can
    test_frames_identical_to_sma_sim_candump = Stream.test_frames_identical_to_sma_sim_candump

    def test_lossless(self):
        n = int(capture.STREAM_S * RATE_HZ) // len(PROTO.by_name["tlm_raw"].samples)
        seqs = [v["seq"] for _, v in decoded(self.frames, "tlm_raw")]
        self.assertEqual(len(seqs), n, "tlm_raw frames in %g s" % capture.STREAM_S)
        self.assertEqual(seqs, [k % 65536 for k in range(n)], "tlm_raw sequence")
        self.assertEqual(decoded(self.frames, "tlm_fd"), [], "tlm_fd was turned off")

    def test_replay_equals_csv(self):
        self.assertEqual(self.rep_rc, 0, self.rep_err)
        sys.stderr.write("\nraw: %s" % self.rep_err)
        checked = re.search(r"(\d+) checked", self.rep_err)
        # the replay starts at the first keyframe (after the parameter set's
        # 4 parts, one every 2 ticks) and then runs every tick to the end
        n = int(capture.STREAM_S * RATE_HZ)
        self.assertGreaterEqual(len(self.rep_rows), n - 2 * 4 - 3)
        self.assertIn(" 0 tlm_raw frames lost", self.rep_err)
        self.assertIn(" 0 differed", self.rep_err)
        self.assertIsNotNone(checked, self.rep_err)
        self.assertGreaterEqual(int(checked.group(1)), int(capture.STREAM_S) - 1,
                                "keyframes compared with the replay")
        # sma_sim's CSV row k is tick k + the settle ticks (fig6.22: 3 s)
        settle_s = None
        with open(os.path.join(REPO, "host_sim", "scenarios", capture.SCENARIO + ".scn")) as f:
            for line in f:
                part = line.split("#")[0].split("=")
                if len(part) == 2 and part[0].strip() == "settle":
                    settle_s = float(part[1])
        offset = int(round(settle_s * RATE_HZ))
        by_tick = {int(r["tick"]): r for r in self.rep_rows}
        cols = [c for c in self.rep_rows[0] if c in self.sim_rows[0] and c != "t_s"]
        self.assertGreaterEqual(len(cols), 22, cols)
        compared = 0
        for r in self.sim_rows:
            tick = int(round(float(r["t_s"]) * RATE_HZ)) + offset
            q = by_tick.get(tick)
            if q is None:
                continue
            compared += 1
            diff = [c for c in cols if q[c] != r[c]]
            self.assertEqual(diff, [], "tick %d: replay %s, CSV %s" % (
                tick, [q[c] for c in diff], [r[c] for c in diff]))
        self.assertGreaterEqual(compared, len(self.sim_rows) - 2)
        moving = [c for c in cols if len(set(r[c] for r in self.sim_rows)) > 10]
        self.assertGreaterEqual(len(moving), 10, moving)
        sys.stderr.write("raw: %d CSV rows x %d columns identical to the replay's "
                         "(%d replayed ticks)\n" % (compared, len(cols), len(self.rep_rows)))

    def test_rate_and_bus_load(self):
        span = [f[0] for f in self.frames]
        dur = span[-1] - span[0]
        load = 0.0
        lines = []
        for name in ("tlm_raw", "replay_blob", "replay_cmd", "heartbeat", "status"):
            m = PROTO.by_name[name]
            k = len(decoded(self.frames, name))
            lines.append("%s %.1f/s" % (name, k / dur))
            load += k / dur * FdStream.frame_time(m)
        computed = test_busload.figures(PROTO)["raw_5k_at_5M"]
        sys.stderr.write("\nraw: measured %s over %.1f s; bus load %.2f %% measured, %.2f %% "
                         "computed (1/5 Mbit/s, worst-case stuffing; limit: <= 30 %%)\n"
                         % ("; ".join(lines), dur, 100 * load, 100 * computed))
        self.assertLessEqual(computed, test_busload.LIMIT_FD)
        # the computed budget allows 10 command changes a second and one
        # keyframe; what the bus carried stays inside it (upper bound: the
        # rate tolerance) and near it: tlm_raw alone is 98.6 % of it, so
        # twice the rate tolerance plus 1 % of the bus (the unused command
        # budget and keyframe parts are 0.2 %) bounds it from below
        if TIMING:
            self.assertLessEqual(load, computed * (1 + RATE_TOL))
            self.assertGreater(load, computed * (1 - 2 * RATE_TOL) - 0.01)


def scenario_settle_s(name):
    """The scenario's settle time (s): the ticks the board runs before the
    log's first row, which its heartbeat's uptime (from boot) includes."""
    with open(os.path.join(REPO, "host_sim", "scenarios", name + ".scn")) as f:
        for line in f:
            part = line.split("#")[0].split("=")
            if len(part) == 2 and part[0].strip() == "settle":
                return float(part[1])
    raise AssertionError("%s.scn has no settle line" % name)


def board_time(frames):
    """The board's time (s) around each frame of a classic-bus log, from the
    tlm_force stream (its sample j is tick 5 j, i.e. j ms; the heartbeat's
    0.1 s would be too coarse): lo[i], hi[i] are the board times of the
    tlm_force frames just before and just after frame i (None at the ends)."""
    cid = PROTO.by_name["tlm_force"].can_id(NODE)
    t = []
    j = -1
    last = None
    for _, c, d, _ in frames:
        if c == cid:
            seq = PROTO.decode(c, d)[1]["seq"]
            j = seq if last is None else j + ((seq - last) % 256)
            last = seq
        t.append(j)
    lo = [(k * 5) * TICK_S if k >= 0 else None for k in t]
    hi = [None] * len(frames)
    nxt = None
    for i in range(len(frames) - 1, -1, -1):
        c = frames[i][1]
        if c == cid:
            nxt = t[i] * 5 * TICK_S
        hi[i] = nxt
    return lo, hi


@unittest.skipIf(SIM is None, "sma_sim not found")
class ModeCommand(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.ev = phase("mode")
        cls.frames = read_log(os.path.join(OUT, "mode.log"))
        cls.hb = decoded(cls.frames, "heartbeat")
        cls.acks = decoded(cls.frames, "ack")
        cls.armed = None

    def setUp(self):
        if self.armed is None:
            type(self).armed = check_armed(self, self.frames, self.ev)

    def sent(self, name):
        m = PROTO.by_name[name]
        return [i for i, (_, c, _, _) in enumerate(self.frames) if c == m.can_id(NODE)]

    def ack_after(self, i, func):
        for k, v in self.acks:
            if k > i and v["req_func"] == func:
                return k, v
        self.fail("no ack to func 0x%02x after frame %d" % (func, i))

    def modes_between(self, a, b):
        return [v["mode"] for k, v in self.hb if a < k < b]

    def test_stream_rate_acked_and_obeyed(self):
        self.assertEqual(self.ev["cansend_rate"]["rc"], 0, self.ev["cansend_rate"]["stderr"])
        (i,) = self.sent("stream_rate")
        k, v = self.ack_after(i, PROTO.by_name["stream_rate"].func)
        self.assertEqual(v["err"], 0, "stream_rate refused: %s" % v)
        fd = decoded(self.frames, "tlm_fd")
        after = [v for j, v in fd if j > k][1:]      # the batch in progress may be old
        self.assertGreater(len(after), 10)
        div = self.ev["fd_div"]
        for a, b in zip(after, after[1:]):
            # a frame holds 2 samples div ticks apart: consecutive frames 2 div apart
            self.assertEqual((b["tick"] - a["tick"]) % 256, (2 * div) % 256)
            self.assertEqual((b["seq"] - a["seq"]) % 65536, 1)

    def test_smactl_sets_mode_single(self):
        r = self.ev["smactl_mode"]
        self.assertEqual(r["rc"], 0, "smactl cmd mode single: %s" % r["stderr"])
        self.assertEqual(r["stdout"].strip(), "ok")
        sets = self.sent("set_mode")
        self.assertEqual(len(sets), 2, "set_mode frames on the bus")
        i = sets[0]
        self.assertEqual(self.frames[i][2], bytes([MODE["SINGLE"]]))
        # armed, before the command: the scenario's mode (fig6.22: DIFF),
        # so that the change is visible
        before = self.modes_between(self.armed, i)
        self.assertGreaterEqual(len(before), 3, "heartbeats between ARM and set_mode")
        self.assertEqual(set(before), {MODE["DIFF"]}, "armed fig6.22 runs in DIFF mode")
        k, v = self.ack_after(i, PROTO.by_name["set_mode"].func)
        self.assertEqual(v["err"], 0, "set_mode SINGLE refused: %s" % v)
        self.assertLess(k, sets[1])
        during = self.modes_between(k, sets[1])
        self.assertTrue(during, "no heartbeat between the two mode commands")
        self.assertEqual(set(during), {MODE["SINGLE"]},
                         "heartbeats after smactl's set_mode SINGLE was acknowledged: %s "
                         "(host_sim must apply set_mode over --can)" % during)

    def test_cansend_sets_mode_off(self):
        self.assertEqual(self.ev["cansend_off"]["rc"], 0, self.ev["cansend_off"]["stderr"])
        i = self.sent("set_mode")[1]
        self.assertEqual(self.frames[i][2], bytes([MODE["OFF"]]))
        k, v = self.ack_after(i, PROTO.by_name["set_mode"].func)
        self.assertEqual(v["err"], 0, "set_mode OFF refused: %s" % v)
        after = self.modes_between(k, len(self.frames))
        self.assertGreaterEqual(len(after), 3, "heartbeats after set_mode OFF")
        self.assertEqual(set(after), {MODE["OFF"]},
                         "heartbeats after cansend's set_mode OFF was acknowledged: %s "
                         "(host_sim must apply set_mode over --can)" % after)


@unittest.skipIf(SIM is None, "sma_sim not found")
class Keepalive(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.ev = phase("keepalive")
        cls.K = cls.ev["keepalive_s"]
        cls.frames = read_log(os.path.join(OUT, "keepalive.log"))
        cls.lo, cls.hi = board_time(cls.frames)
        # board time from the telemetry counts from the log's first tick;
        # the heartbeat's uptime from boot, the settle time earlier
        cls.hb = [(i, dict(v, uptime=v["uptime"] - scenario_settle_s(capture.SCENARIO)))
                  for i, v in decoded(cls.frames, "heartbeat")]
        node_id = PROTO.by_name["command"].can_id(NODE)
        cls.ka = [i for i, (_, c, d, _) in enumerate(cls.frames)
                  if c in (node_id, PROTO.broadcast_id) and d == b"\x00"]
        cls.ka_seen = [i for i in cls.ka if cls.lo[i] is not None]

    def test_armed_over_can(self):
        check_armed(self, self.frames, self.ev)

    def test_sender_and_board_ran(self):
        self.assertEqual(self.ev["cangen_node"]["rc"], 0, self.ev["cangen_node"]["stderr"])
        self.assertEqual(self.ev["cangen_bcast"]["rc"], 0, self.ev["cangen_bcast"]["stderr"])
        n = capture.KEEPALIVE_EACH
        self.assertEqual(len(self.ka), 2 * n, "keepalive frames on the bus")
        # the board's clock from the telemetry agrees with its heartbeats
        for i, v in self.hb:
            if self.lo[i] is not None and self.hi[i] is not None:
                self.assertLessEqual(self.lo[i] - TICK_S, v["uptime"] + 0.005)
                self.assertLessEqual(v["uptime"] - 0.005, self.hi[i] + TICK_S)
        # telemetry lossless, or the board time above is wrong
        rc, _, err = run_smactl(["log", "--candump", os.path.join(OUT, "keepalive.log"),
                                 "--node", str(NODE), "-o", os.devnull])
        self.assertIn("tlm_force: ", err)
        self.assertNotRegex(err, r"tlm_force: \d+ frames, [1-9]")

    def test_no_fault_while_keepalives_flow(self):
        last = self.ka[-1]
        # In the board's time, no two keepalives may be K apart, else this
        # run cannot tell (a starved VM): measured gaps are reported.
        gaps = [self.hi[b] - self.lo[a] for a, b in zip(self.ka_seen, self.ka_seen[1:])
                if self.hi[b] is not None]
        self.assertTrue(gaps)
        self.assertLess(max(gaps), self.K, "keepalives %.3f s apart in the board's time: "
                        "the VM starved the sender, the run proves nothing" % max(gaps))
        bad = [(self.frames[i][0], v["uptime"]) for i, v in self.hb
               if i < last and v["fault"] == KEEPALIVE_FAULT]
        self.assertFalse(bad, "KEEPALIVE fault while keepalives flowed (node first, then "
                              "broadcast): at (wall, uptime) %s" % bad[:3])
        n_hb = len([1 for i, _ in self.hb if i < last])
        self.assertGreaterEqual(n_hb, 40, "heartbeats while keepalives flowed")
        sys.stderr.write("\nkeepalive: %d keepalives, largest gap %.3f s in the board's time "
                         "(sent every %.3f s)\n" % (len(self.ka), max(gaps),
                                                   capture.KEEPALIVE_GAP_MS / 1e3))

    def test_silent_bus_trips_keepalive(self):
        last = self.ka[-1]
        a, b = self.lo[last], self.hi[last]
        self.assertIsNotNone(a)
        self.assertIsNotNone(b, "no telemetry after the last keepalive")
        tripped = [(i, v) for i, v in self.hb if i > last and v["fault"] == KEEPALIVE_FAULT]
        after = [v for i, v in self.hb if i > last]
        self.assertTrue(tripped, "no heartbeat with fault KEEPALIVE (13) in %.2f s of silence "
                        "(sup.keepalive_s = %g; faults seen: %s; host_sim must count CAN "
                        "keepalives)" % (capture.SILENT_S, self.K,
                                         sorted(set(v["fault"] for v in after))))
        i, v = tripped[0]
        # The board took the last keepalive between board times a and b; the
        # fault latches keepalive_s later (sup_supervisor.c: age >= ticks)
        # and the next heartbeat (every 0.1 s) reports it; +-1 tick for
        # where in the tick the frame was read.
        lo_b = a + self.K - TICK_S
        hi_b = b + self.K + HB_PERIOD_S + TICK_S
        self.assertGreaterEqual(v["uptime"] + 0.005, lo_b, "fault too early")
        self.assertLessEqual(v["uptime"] - 0.005, hi_b, "fault too late")
        # latched: every later heartbeat still reports it
        self.assertEqual(set(w["fault"] for k, w in self.hb if k >= i), {KEEPALIVE_FAULT})
        sys.stderr.write("\nkeepalive: last keepalive at board time %.3f..%.3f s, fault 13 "
                         "reported at %.2f s (%.3f s later; bound %.3f..%.3f s)\n"
                         % (a, b, v["uptime"], v["uptime"] - a, lo_b - a, hi_b - a))


class CaptureReadback(unittest.TestCase):
    """Classic CAN: the board's capture buffer, read back by smactl capture,
    equals sma_sim's own CSV of the same run within quantisation (half an
    LSB of the capture word, the tlm_fd scale, plus the CSV's printing);
    TARE sent while disarmed is answered OK once done."""

    @classmethod
    def setUpClass(cls):
        cls.ev = phase("capture")
        cls.frames = read_log(os.path.join(OUT, "capture.log"))

    def test_tare_acked_when_done(self):
        acks = [v for _, v in decoded(self.frames, "ack") if v["req_func"] == 0x10]
        self.assertTrue(acks, "no ACK for a command frame")
        self.assertEqual(acks[0]["err"], 0, "TARE refused: %r" % acks[0])

    def test_status_counters(self):
        st = [v for _, v in decoded(self.frames, "status")]
        self.assertGreaterEqual(len(st), 2, "status at 1 Hz")
        self.assertEqual(st[-1]["rx_refused"], 0)
        self.assertGreaterEqual(st[-1]["rx_ok"], 4)   # TARE, ARM, capture_cfg, ARM capture

    def test_capture_equals_csv(self):
        r = self.ev["smactl_capture"]
        self.assertEqual(r["rc"], 0, r["stderr"])
        head, cap = read_csv(os.path.join(OUT, "capture.cap.csv"))
        _, sim = read_csv(os.path.join(OUT, "capture.csv"))
        every = self.ev["csv_every"]
        cols = ["fm_l_n", "f_ref_n", "theta_deg"]
        self.assertEqual(head, ["t_s", "tick"] + cols)
        self.assertEqual(len(cap), 32768 // 3)
        lsb = {c: [x for x in PROTO.by_name["tlm_fd"].samples[0]
                   if smactl.FD_MAP[x.base] == c][0].scale for c in cols}
        ticks = [int(x["tick"]) for x in cap]
        # consecutive ticks: the buffer holds every tick, none lost
        self.assertEqual([b - a for a, b in zip(ticks, ticks[1:])], [1] * (len(ticks) - 1))
        # The sim CSV has no tick column: row k is control tick k + n_settle,
        # the scenario's settle ticks (run before row 0; fig6.22: 3 s).
        settle_s = scenario_settle_s("fig6.22")
        offset = int(round(settle_s * 5000))
        # (the last row may be cut short: the board is stopped by SIGTERM)
        simv = [[float(row[c]) for c in cols] for row in sim if all(row.get(c) for c in cols)]
        self.assertGreaterEqual(len(simv), len(sim) - 1)

        def compare(off):
            """(samples compared, worst |error| in LSB)."""
            n, worst = 0, 0.0
            for x in cap:
                k = int(x["tick"]) - off
                if k % every or not 0 <= k // every < len(simv):
                    continue
                s = simv[k // every]
                for j, c in enumerate(cols):
                    tol = lsb[c] / 2 + abs(s[j]) * 1e-5 + 1e-9
                    worst = max(worst, abs(float(x[c]) - s[j]) / tol * 0.5)
                n += 1
            return n, worst

        n, worst = compare(offset)
        self.assertGreaterEqual(n, len(cap) // every - 1, "capture outside the CSV's rows")
        self.assertLessEqual(worst, 0.5, "a captured sample differs from the CSV by more than "
                             "half an LSB (in tolerance units)")
        # the comparison can fail: the same capture 1 s off does not match
        self.assertGreater(compare(offset + 5000)[1], 0.5)
        sys.stderr.write("\ncapture: %d samples, %d compared with the CSV: worst %.3f of the "
                         "half-LSB tolerance\n" % (len(cap), n, worst / 0.5))


def capture_run():
    run_id = "%d-%d" % (os.getpid(), int(time.time() * 1000))
    os.makedirs(OUT, exist_ok=True)
    argv = [RUNNER, "--out", OUT, "--timeout", "480", "--",
            sys.executable, os.path.join(HERE, "capture.py"), "--sim", SIM, "--out", OUT,
            "--run-id", run_id, "--phases", ",".join(PHASES)]
    t0 = time.time()
    sys.stdout.write("test_bus: %s\n" % " ".join(argv))
    sys.stdout.flush()
    rc = subprocess.call(argv)
    sys.stdout.write("test_bus: capture took %.1f s (exit %d)\n" % (time.time() - t0, rc))
    return rc, run_id


def main():
    global MAN
    if SIM is None:
        sys.stderr.write("test_bus: error: sma_sim not found (set SMA_SIM)\n")
        return 1
    if os.environ.get("SMA_SOCKETCAN_REUSE") == "1":
        with open(os.path.join(OUT, "manifest.json")) as f:
            rc, run_id = 0, json.load(f)["run_id"]
        sys.stdout.write("test_bus: SMA_SOCKETCAN_REUSE=1: checking %s as it is\n" % OUT)
    else:
        rc, run_id = capture_run()
    if rc == 77:
        sys.stderr.write("test_bus: SKIPPED: neither vcan nor the test VM can run here "
                         "(tools/vm/run.sh above says why)\n")
        return 77
    man_path = os.path.join(OUT, "manifest.json")
    if os.path.exists(man_path):
        with open(man_path) as f:
            MAN = json.load(f)
    if MAN.get("run_id") != run_id:
        sys.stderr.write("test_bus: error: capture exit %d and no manifest from this run "
                         "in %s\n" % (rc, OUT))
        return 1
    sys.stdout.write("test_bus: captured %s (%s, kernel %s); checking\n"
                     % (",".join(MAN["phases"]), MAN["env"], MAN["uname"]))
    t0 = time.time()
    res = unittest.main(argv=[sys.argv[0], "-v"], exit=False).result
    sys.stdout.write("test_bus: checks took %.1f s\n" % (time.time() - t0))
    ok = res.wasSuccessful() and rc == 0
    if rc != 0:
        sys.stderr.write("test_bus: capture.py exited %d\n" % rc)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
