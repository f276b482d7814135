#!/usr/bin/env python3
"""The DBC checked by a real decoder (docs/socketcan.md, `socketcan/dbc`): a
candump log written by `sma_sim run --candump`, decoded frame by frame with
proto/generated/smadrive.dbc through python3-canmatrix (none of our own decoding),
matches host_sim's CSV of the same run within half an LSB of each field, on
CAN FD (every tick) and on classic CAN (the 1 kHz streams). A frame's CSV
row is the one at its time (the log's epoch stamp counted from its first
frame), never the one at its index. test_bus.py
shows that the frames on a real SocketCAN bus are byte for byte those of the
--candump log.

    SMA_SIM=build/host/host_sim/sma_sim /usr/bin/python3 tests/socketcan/test_dbc_candump.py
"""

import logging
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))
from sma_pytest import find_sim, read_csv  # noqa: E402
DBC = os.path.join(REPO, "proto", "generated", "smadrive.dbc")
DURATION_S = 2.0            # 10 000 ticks: 5 000 FD frames, 2 000 x 3 classic frames
# host_sim/scenarios/fig6.22.scn: settle = 3 (s before the log begins)
FIG622_SETTLE_S = 3.0
RATE_HZ = 5000              # ctl.rate_hz default
CLASSIC_DIV = 5             # svc_stream.c's classic divider at 5 kHz: 1 kHz

# DBC signal -> sma_sim CSV column (sma_sim's column names, as `smactl log`
# writes them: docs/protocol.md "smactl")
FD_COLUMNS = {
    "f_ref": "f_ref_n", "fm_l": "fm_l_n", "fm_r": "fm_r_n", "fraw_l": "fraw_l_n",
    "fraw_r": "fraw_r_n", "theta": "theta_deg", "theta_ref": "theta_ref_deg",
    "r_l": "r_l_ohm", "r_r": "r_r_ohm", "pmax_l": "pmax_l_w", "pmax_r": "pmax_r_w",
    "p_l": "p_l_w", "p_r": "p_r_w", "p_diff": "p_diff_w", "p_as": "p_as_w",
    "p_ao": "p_ao_w", "i_l": "i_l_a", "i_r": "i_r_a", "limits": "limits",
}
CLASSIC_COLUMNS = {
    "tlm_force": {"f_ref": "f_ref_n", "fm_l": "fm_l_n", "fm_r": "fm_r_n", "limits": "limits"},
    "tlm_power": {"p_l": "p_l_w", "p_r": "p_r_w", "p_diff": "p_diff_w", "mode": "mode",
                  "fault": "fault"},
    "tlm_pos": {"theta": "theta_deg", "theta_ref": "theta_ref_deg", "r_l": "r_l_ohm",
                "r_r": "r_r_ohm"},
}



SIM = find_sim()


def load_dbc():
    logging.getLogger("canmatrix").setLevel(logging.ERROR)
    import canmatrix.formats
    return list(canmatrix.formats.loadp(DBC).values())[0]


def candump_frames(path):
    """(t in us from the log's first frame, id, data) of each line of a
    candump log: '(SECONDS.USEC) iface ID#HEX' or 'ID##<flags>HEX' (FD).
    Parsed here from candump's documented format, not with smactl's
    reader, so no project decoder is involved; the stamps are epoch time
    (candump -l's, and sma_sim's from the wall clock at its start)."""
    out = []
    t0 = None
    with open(path) as f:
        for line in f:
            stamp, _, frame = line.split()
            sec, usec = stamp.strip("()").split(".")
            t = int(sec) * 1000000 + int(usec)
            t0 = t if t0 is None else t0
            cid, _, data = frame.partition("#")
            if data.startswith("#"):
                data = data[2:]
            out.append((t - t0, int(cid, 16), bytes.fromhex(data)))
    return out


def rows_by_time(rows):
    """CSV rows by t_s in us (the CSV prints 0.1 ms, the ticks are 0.2 ms)."""
    return {int(round(float(r["t_s"]) * 1e6)): r for r in rows}



@unittest.skipIf(SIM is None, "sma_sim not found (set SMA_SIM)")
class DbcDecodesCandump(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        import canmatrix
        cls.cm = canmatrix
        cls.db = load_dbc()
        cls.tmp = tempfile.mkdtemp(prefix="dbc_candump_")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def run_sim(self, mode):
        log = os.path.join(self.tmp, mode + ".log")
        csvp = os.path.join(self.tmp, mode + ".csv")
        subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "%g" % DURATION_S,
                        "--node", "1", "--can-mode", mode, "--candump", log, "--csv", csvp,
                        "--quiet"], check=True)
        rows = read_csv(csvp)[1]
        return candump_frames(log), rows, rows_by_time(rows)

    def decode(self, cid, data):
        f = self.db.frame_by_id(self.cm.ArbitrationId(cid))
        self.assertIsNotNone(f, "id 0x%03x not in the DBC" % cid)
        return f, f.decode(data)

    def check(self, frame, sig, dec, csv_value, what):
        """DBC's physical value against the CSV: half an LSB of the signal's
        factor plus the CSV's 6 significant digits; a CSV nan (no value
        yet, R before a trusted measurement) must be the field's all-ones
        raw code, the 'none' sentinel of protocol.yaml."""
        s = frame.signal_by_name(sig)
        b = float(csv_value)
        raw = int(dec[sig].raw_value)
        if math.isnan(b):
            self.assertEqual(raw, (1 << s.size) - 1, "%s: CSV nan, raw %d" % (what, raw))
            return 0.0
        a = float(dec[sig].phys_value)
        lsb = float(s.factor)
        self.assertLessEqual(abs(a - b), lsb / 2 + abs(b) * 1e-5 + 1e-9,
                             "%s: DBC %r, CSV %r" % (what, a, b))
        return abs(a - b) / lsb

    def test_fd_log(self):
        frames, rows, by_t = self.run_sim("fd")
        self.assertEqual(len(rows), int(DURATION_S * RATE_HZ))
        tlm = [(t, c, d) for t, c, d in frames if c == 0x181]
        self.assertEqual(len(tlm), len(rows) // 2)
        worst = 0.0
        tick0 = None
        tick_us = 1000000 // RATE_HZ
        compared = 0
        for k, (t, cid, data) in enumerate(tlm):
            f, dec = self.decode(cid, data)
            self.assertEqual(f.name, "tlm_fd")
            self.assertTrue(f.is_fd)
            self.assertEqual(int(dec["seq"].raw_value), k % 65536)
            # low 8 bits of the core's tick counter (which starts where the
            # board's boot left it): two ticks per frame
            tick = int(dec["tick"].raw_value)
            tick0 = tick if tick0 is None else tick0
            self.assertEqual(tick, (tick0 + 2 * k) % 256)
            for j in range(2):
                # the frame goes out on the tick of its last sample
                r = by_t.get(t - (1 - j) * tick_us)
                self.assertIsNotNone(r, "frame %d sample %d at %d us: no CSV row then" % (k, j, t))
                compared += 1
                for sig, col in FD_COLUMNS.items():
                    worst = max(worst, self.check(f, "%s_%d" % (sig, j), dec, r[col],
                                                  "tick %d %s" % (2 * k + j, col)))
                self.assertEqual(int(dec["mode"].raw_value), int(float(r["mode"])))
                self.assertEqual(int(dec["fault"].raw_value), int(float(r["fault"])))
        self.assertEqual(compared, len(rows))
        moving = [c for c in FD_COLUMNS.values() if len(set(r[c] for r in rows)) > 10]
        self.assertGreaterEqual(len(moving), 10, "the run hardly moves: %s" % moving)
        sys.stderr.write("\ndbc fd: %d frames, %d ticks decoded by canmatrix, worst "
                         "%.2f LSB\n" % (len(tlm), len(rows), worst))

    def test_classic_log(self):
        frames, rows, by_t = self.run_sim("classic")
        ids = {m: self.db.frame_by_name(m).arbitration_id.id for m in CLASSIC_COLUMNS}
        n = int(DURATION_S * RATE_HZ) // CLASSIC_DIV
        worst = 0.0
        for m, cid in ids.items():
            got = [(t, d) for t, c, d in frames if c == cid]
            self.assertEqual(len(got), n, m)
            f = self.db.frame_by_name(m)
            self.assertFalse(f.is_fd)
            for j, (t, data) in enumerate(got):
                dec = f.decode(data)
                self.assertEqual(int(dec["seq"].raw_value), j % 256)
                # a sample goes out on its own tick (sample j: tick 5 j)
                self.assertEqual(t, j * CLASSIC_DIV * 1000000 // RATE_HZ, "%s sample %d" % (m, j))
                r = by_t[t]
                for sig, col in CLASSIC_COLUMNS[m].items():
                    worst = max(worst, self.check(f, sig, dec, r[col],
                                                  "%s sample %d %s" % (m, j, col)))
        sys.stderr.write("\ndbc classic: %d x 3 frames decoded by canmatrix, worst %.2f LSB\n"
                         % (n, worst))

    def test_heartbeat(self):
        frames, rows, by_t = self.run_sim("classic")
        f = self.db.frame_by_name("heartbeat")
        hb = [(t, self.decode(c, d)[1]) for t, c, d in frames if c == f.arbitration_id.id]
        self.assertEqual(len(hb), int(DURATION_S * 10))          # 10 Hz
        # uptime counts from the board's boot, the scenario's settle time
        # before the log's first tick (1/rate after it: the first tick is
        # tick 1), in whole centiseconds
        up0 = float(hb[0][1]["uptime"].phys_value)
        self.assertAlmostEqual(up0, FIG622_SETTLE_S, places=6)
        for k, (t, v) in enumerate(hb):
            self.assertEqual(t, 100000 * k, "heartbeat %d" % k)          # every 0.1 s
            self.assertAlmostEqual(float(v["uptime"].phys_value), up0 + 0.1 * k, places=6)
            self.assertEqual(int(v["mode"].raw_value), int(float(by_t[t]["mode"])))
            # the DBC's value table names it: fig6.22 runs in DIFF mode
            self.assertEqual(f.signal_by_name("mode").values[int(v["mode"].raw_value)], "DIFF")


if __name__ == "__main__":
    unittest.main()
