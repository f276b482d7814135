"""smactl against host_sim's virtual board: a candump log written by
`sma_sim run --candump` decodes into the values host_sim computed (its
CSV), lossless at the full control rate on CAN FD; dropped frames are
counted exactly; classic-CAN decimated streams; plot and monitor from a
log; cmd and param over python-can's virtual bus.

sma_sim is found through $SMA_SIM (set by CTest), else build/host.
"""

import math
import os
import re
import subprocess
import sys
import tempfile
import threading
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "proto"))
sys.path.insert(0, os.path.join(REPO, "tools", "smactl"))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))

import protocol  # noqa: E402
import smactl  # noqa: E402
import smactl.log  # noqa: E402  (its Progress, scaled in test_replay_progress)
from sma_pytest import find_sim, read_csv, run_smactl  # noqa: E402



SIM = find_sim()
if SIM is None:
    sys.stderr.write("\n*** test_smactl: sma_sim NOT FOUND (set SMA_SIM or build "
                     "build/host): the host_sim decode tests are SKIPPED ***\n")

# CSV column -> (tlm_fd signal) for the comparison with host_sim's CSV
COMPARE = ["f_ref_n", "theta_ref_deg", "fm_l_n", "fm_r_n", "p_l_w", "p_r_w", "i_l_a",
           "i_r_a", "r_l_ohm", "r_r_ohm", "fraw_l_n", "fraw_r_n", "pmax_l_w", "pmax_r_w",
           "p_diff_w", "p_as_w", "p_ao_w", "limits", "mode", "fault"]
SIG_OF = {c: s for s, c in smactl.FD_MAP.items()}




def tolerance(proto, col, sim_value):
    """Half an LSB of the frame's signal plus the CSV's printing precision."""
    if col in ("limits", "mode", "fault"):
        return 0.0
    s = [x for x in proto.by_name["tlm_fd"].samples[0] if x.base == SIG_OF[col]][0]
    return s.scale / 2 + abs(sim_value) * 1e-5 + 1e-9


try:
    import can  # noqa: F401
    HAVE_CAN = True
except ImportError:
    HAVE_CAN = False
    sys.stderr.write("\n*** test_smactl: python3-can NOT INSTALLED: bus tests SKIPPED ***\n")


@unittest.skipIf(SIM is None, "SMA_SIM NOT FOUND: host_sim decode tests SKIPPED")
class FromHostSim(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="smactl_")
        cls.log = os.path.join(cls.tmp, "run.log")
        cls.csv = os.path.join(cls.tmp, "run.csv")
        subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "2.0",
                        "--candump", cls.log, "--csv", cls.csv, "--quiet", "--node", "5"],
                       check=True)
        cls.proto = protocol.Protocol()
        _, cls.sim_rows = read_csv(cls.csv)

    @classmethod
    def tearDownClass(cls):
        import shutil
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def decode(self, log, extra=()):
        out = os.path.join(self.tmp, "dec.csv")
        rc, _, err = run_smactl(["log", "--candump", log, "--node", "5", "-o", out] + list(extra))
        head, rows = read_csv(out)
        return rc, err, head, rows

    def check_rows(self, rows, sim_by_t):
        worst = {}
        for r in rows:
            t = float(r["t_s"])
            key = round(t, 4)
            self.assertIn(key, sim_by_t, "t = %r not a host_sim tick" % t)
            srow = sim_by_t[key]
            for c in COMPARE:
                a, b = float(r[c]), float(srow[c])
                if math.isnan(b):
                    self.assertTrue(math.isnan(a), "%s at %g: %r vs nan" % (c, t, a))
                    continue
                tol = tolerance(self.proto, c, b)
                self.assertLessEqual(abs(a - b), tol, "%s at t=%g: smactl %r, host_sim %r"
                                     % (c, t, a, b))
                worst[c] = max(worst.get(c, 0.0), abs(a - b))
        return worst

    def test_fd_lossless_same_values(self):
        rc, err, head, rows = self.decode(self.log)
        self.assertEqual(rc, 0, err)
        self.assertIn("tlm_fd: 5000 frames, 0 lost", err)
        self.assertEqual(len(rows), len(self.sim_rows))       # every tick: 10000
        self.assertEqual(len(rows), 10000)
        for c in ("t_s", "fm_l_n", "p_l_w", "i_l_a", "r_l_ohm", "theta_deg"):
            self.assertIn(c, head)
        for r, s in zip(rows, self.sim_rows):
            self.assertAlmostEqual(float(r["t_s"]), float(s["t_s"]), places=6)
        worst = self.check_rows(rows, {round(float(s["t_s"]), 4): s for s in self.sim_rows})
        moving = [c for c in ("fm_l_n", "p_l_w", "p_ao_w", "r_l_ohm")
                  if any(float(s[c]) not in (0.0,) and not math.isnan(float(s[c]))
                         for s in self.sim_rows)]
        if len(moving) < 4:
            sys.stderr.write("\n*** test_smactl: WARNING: host_sim's run left %s at zero: "
                             "the value comparison is WEAK ***\n"
                             % sorted(set(["fm_l_n", "p_l_w", "p_ao_w", "r_l_ohm"]) - set(moving)))
        self.assertTrue(worst)
        # the log also carries the 10 Hz heartbeat
        with open(self.log) as f:
            hb = sum(1 for line in f if " 025#" in line)   # func 1, node 5
        self.assertEqual(hb, 20)

    def test_injected_drops_counted_exactly(self):
        with open(self.log) as f:
            lines = f.readlines()
        fd_idx = [i for i, line in enumerate(lines) if "##" in line]
        drop = set([fd_idx[10], fd_idx[11], fd_idx[12], fd_idx[500]] + fd_idx[1000:1017])
        bad = os.path.join(self.tmp, "drops.log")
        with open(bad, "w") as f:
            f.writelines(line for i, line in enumerate(lines) if i not in drop)
        rc, err, _, rows = self.decode(bad)
        self.assertEqual(rc, 1)
        self.assertIn("tlm_fd: %d frames, %d lost in 3 gaps" % (5000 - len(drop), len(drop)), err)
        self.assertEqual(len(rows), 10000 - 2 * len(drop))
        # the rows that arrived still sit at their own ticks with their values
        self.check_rows(rows, {round(float(s["t_s"]), 4): s for s in self.sim_rows})

    def test_classic_decimated(self):
        log = os.path.join(self.tmp, "classic.log")
        ccsv = os.path.join(self.tmp, "classic.csv")
        subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "0.5",
                        "--candump", log, "--csv", ccsv, "--can-mode", "classic", "--node", "5",
                        "--quiet"], check=True)
        _, sim_rows = read_csv(ccsv)
        with open(log) as f:
            text = f.read()
        self.assertNotIn("##", text)
        rc, err, _, rows = self.decode(log)
        self.assertEqual(rc, 0, err)
        self.assertEqual(len(rows), 500)                       # 1 kHz
        for name in ("tlm_force", "tlm_power", "tlm_pos"):
            self.assertIn("%s: 500 frames, 0 lost" % name, err)
        sim = {round(float(s["t_s"]), 4): s for s in sim_rows}
        # half an LSB of each classic signal (see protocol.yaml)
        half = {"fm_l_n": 2 ** -12, "fm_r_n": 2 ** -12, "f_ref_n": 2 ** -12, "p_l_w": 2 ** -9,
                "p_r_w": 2 ** -9, "p_diff_w": 2 ** -8, "theta_deg": 2 ** -8,
                "theta_ref_deg": 2 ** -8, "r_l_ohm": 2 ** -5, "r_r_ohm": 2 ** -5,
                "mode": 0, "fault": 0, "limits": 0}
        for r in rows:
            t = float(r["t_s"])
            s = sim[round(t, 4)]
            for c, h in half.items():
                a, b = float(r[c]), float(s[c])
                if math.isnan(b):
                    self.assertTrue(math.isnan(a), c)
                    continue
                self.assertLessEqual(abs(a - b), h + 1e-5 * abs(b) + 1e-9,
                                     "%s at t=%g: smactl %r, host_sim %r" % (c, t, a, b))

    def test_plot_from_candump(self):
        png = os.path.join(self.tmp, "run.png")
        rc, _, err = run_smactl(["plot", "--candump", self.log, "--node", "5", "-o", png])
        self.assertEqual(rc, 0, err)
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_monitor_from_candump(self):
        rc, out, err = run_smactl(["monitor", "--candump", self.log, "--node", "5",
                                   "--every", "0.25"])
        self.assertEqual(rc, 0, err)
        self.assertIn("state ", out)
        self.assertIn("fm_l_n", out)
        self.assertGreaterEqual(out.count("\n"), 8)

    @unittest.skipIf(not HAVE_CAN, "PYTHON3-CAN NOT INSTALLED")
    def test_python_can_reads_the_log(self):
        import can
        msgs = list(can.CanutilsLogReader(self.log))
        fd = [m for m in msgs if m.is_fd]
        self.assertEqual(len(fd), 5000)
        self.assertTrue(all(m.bitrate_switch and len(m.data) == 64 for m in fd))
        self.assertEqual(len(msgs) - len(fd), 20 + 2)  # heartbeats (10 Hz) + status (1 Hz)
        self.assertEqual(msgs[0].arbitration_id, (1 << 5) | 5)

    def test_cli_errors(self):
        def run(*extra):
            return subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "0.01",
                                   "--quiet"] + list(extra), capture_output=True, text=True)
        r = run("--candump", "/nonexistent/dir/x.log")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--candump /nonexistent/dir/x.log: cannot write", r.stderr)
        r = run("--candump", "-", "--node", "32")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--node '32'", r.stderr)
        r = run("--candump", "-", "--can-mode", "flexray")
        self.assertEqual(r.returncode, 2)
        r = run("--can", "smanosuchif0")
        self.assertEqual(r.returncode, 2)
        self.assertIn("--can smanosuchif0", r.stderr)
        r = run("--candump", "-", "--node", "31", "--candump-start", "1700000000")
        self.assertEqual(r.returncode, 0, r.stderr)
        # heartbeat, node 31, at the start (candump -l's epoch stamp)
        self.assertTrue(r.stdout.startswith("(1700000000.000000) can0 03F#"), r.stdout[:60])

    def test_replay_progress(self):
        """log --replay of a long log shows progress on stderr as log and plot
        do (smactl/common.py Progress), none with --quiet or for short work."""
        log = os.path.join(self.tmp, "raw_long.log")
        subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "20", "--quiet",
                        "--node", "5", "--candump", log, "--stream", "tlm_fd=0,tlm_raw=1"],
                       check=True)
        out = os.path.join(self.tmp, "raw_long.csv")
        line = re.compile(r"^smactl: log --replay: \d+ frames, [\d.]+ s of bus time, "
                          r"\d+ % of the file, \d+ s elapsed$", re.M)

        def replay(*extra, after=None):
            # 20 s of log take about 1.5 s here: the 2 s threshold scaled to
            # 0.2 s keeps the test short and the input long against it
            orig = smactl.log.Progress
            if after is not None:
                smactl.log.Progress = lambda *a, **k: orig(*a, after=after, every=after)
            try:
                return run_smactl(["log", "--candump", log, "--node", "5", "-o", out,
                                   "--replay", "--sim", SIM] + list(extra))
            finally:
                smactl.log.Progress = orig

        rc, _, err = replay(after=0.2)
        self.assertEqual(rc, 0, err)
        shown = line.findall(err)
        self.assertTrue(shown, err)
        last = [float(x) for x in re.findall(r"([\d.]+) s of bus time", shown[-1])]
        self.assertTrue(0 < last[0] <= 20.0, shown)
        rc, _, err = replay("--quiet", after=0.2)
        self.assertEqual(rc, 0, err)
        self.assertEqual(line.findall(err), [], err)
        self.assertNotIn("log --replay:", err)
        # at the real threshold, a 1 s log is done before it
        short = os.path.join(self.tmp, "raw_short.log")
        subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "1", "--quiet",
                        "--node", "5", "--candump", short, "--stream", "tlm_fd=0,tlm_raw=1"],
                       check=True)
        rc, _, err = run_smactl(["log", "--candump", short, "--node", "5", "-o", out, "--replay",
                                 "--sim", SIM])
        self.assertEqual(rc, 0, err)
        self.assertNotIn("log --replay:", err)

    def test_replay_stream(self):
        """smactl log --replay hands the replay stream to sma_sim replay: its
        CSV has every tick from the first keyframe, equal as text to the
        run's own CSV in every column both have (host_sim/replay_cmd.c)."""
        log = os.path.join(self.tmp, "raw.log")
        sim_csv = os.path.join(self.tmp, "raw_sim.csv")
        subprocess.run([SIM, "run", "--scenario", "fig6.22", "--duration", "1.0", "--quiet",
                        "--node", "5", "--candump", log, "--csv", sim_csv,
                        "--stream", "tlm_fd=0,tlm_raw=1"], check=True)
        out = os.path.join(self.tmp, "raw_rep.csv")
        rc, _, err = run_smactl(["log", "--candump", log, "--node", "5", "-o", out, "--replay",
                                 "--sim", SIM])
        self.assertEqual(rc, 0, err)
        _, rep = read_csv(out)
        _, sim = read_csv(sim_csv)
        self.assertGreaterEqual(len(rep), 5000 - 2 * 4 - 3)
        # CSV row k is tick k + the scenario's settle ticks (fig6.22: settle = 3 s)
        with open(os.path.join(REPO, "host_sim", "scenarios", "fig6.22.scn")) as f:
            settle = [float(l.split("=")[1]) for l in f if l.split("=")[0].strip() == "settle"]
        self.assertEqual(len(settle), 1)
        offset = int(round(settle[0] * 5000))
        cols = [c for c in rep[0] if c in sim[0] and c != "t_s"]
        self.assertGreaterEqual(len(cols), 22)
        for r in rep:
            s = sim[int(r["tick"]) - offset]
            self.assertEqual([r[c] for c in cols], [s[c] for c in cols], "tick %s" % r["tick"])
        # without --replay: no rows, and the hint
        rc, _, err = run_smactl(["log", "--candump", log, "--node", "5", "-o",
                                 os.path.join(self.tmp, "x.csv")])
        self.assertIn("tlm_raw frames (the replay stream): log --replay", err)
        # a --sim that is not there: the clear error, nothing written
        gone = os.path.join(self.tmp, "gone.csv")
        rc, _, err = run_smactl(["log", "--candump", log, "-o", gone, "--replay",
                                 "--sim", "/nonexistent/sma_sim"])
        self.assertEqual(rc, 2)
        self.assertIn("--sim /nonexistent/sma_sim: not an executable", err)
        self.assertFalse(os.path.exists(gone))
        # a board build with another layout: sma_sim replay stops at the
        # first blob with the reason; smactl passes its status and message on
        bad_log = os.path.join(self.tmp, "raw_bad.log")
        blob_id = "%03X" % self.proto.by_name["replay_blob"].can_id(5)
        with open(log) as f, open(bad_log, "w") as g:
            done = False
            for line in f:
                if not done and (" %s##" % blob_id) in line:
                    head, data = line.rstrip("\n").split("##")
                    b = bytearray.fromhex(data[1:])
                    b[4 + 6] ^= 1        # blob header byte 6: sizeof(ctl_cfg_t)
                    line = "%s##%s%s\n" % (head, data[0], b.hex().upper())
                    done = True
                g.write(line)
        self.assertTrue(done)
        rc, _, err = run_smactl(["log", "--candump", bad_log, "--node", "5", "-o", gone,
                                 "--replay", "--sim", SIM])
        self.assertEqual(rc, 1, err)
        self.assertIn("another layout", err)
        self.assertFalse(os.path.exists(gone))
        # a log without the replay stream: sma_sim replay says so, exit 1
        rc, _, err = run_smactl(["log", "--candump", self.log, "--node", "5", "-o", gone,
                                 "--replay", "--sim", SIM])
        self.assertEqual(rc, 1)
        self.assertIn("no tick replayed", err)
        self.assertFalse(os.path.exists(gone))

    def test_other_node_ignored(self):
        out = os.path.join(self.tmp, "n.csv")
        rc, _, err = run_smactl(["log", "--candump", self.log, "--node", "6", "-o", out])
        self.assertEqual(rc, 2)
        # one line that names the node that is there, and no header-only CSV
        self.assertEqual(err.count("\n"), 1, err)
        self.assertIn("no telemetry frames from node 6; the log has node 5 (--node 5)", err)
        self.assertFalse(os.path.exists(out))


class Decoding(unittest.TestCase):
    def setUp(self):
        self.p = protocol.Protocol()

    def test_seq_wrap_and_gaps(self):
        t = smactl.SeqTracker(16)
        for s in [65533, 65534, 65535, 0, 1, 4, 5]:
            t.feed(s)
        self.assertEqual(t.lost, 2)
        self.assertEqual(t.gaps, [(1, 2)])
        self.assertEqual(t.unwrapped, 8)

    def test_malformed_refused_like_the_board(self):
        cid = self.p.by_name["set_mode"].can_id(1)
        with self.assertRaises(protocol.DecodeError) as e:
            self.p.decode(cid, b"\x02\x00", check=True)
        self.assertEqual(e.exception.err, "DLC")
        with self.assertRaises(protocol.DecodeError) as e:
            self.p.decode(cid, b"\x09", check=True)
        self.assertEqual(e.exception.err, "ENUM")
        cid, data = self.p.encode("setpoint", {"ref": 179.0}, 1)
        self.p.decode(cid, data, check=True)
        raw = int(181 * 65536).to_bytes(4, "little")
        with self.assertRaises(protocol.DecodeError) as e:
            self.p.decode(cid, raw, check=True)
        self.assertEqual(e.exception.err, "RANGE")
        with self.assertRaises(protocol.DecodeError) as e:
            self.p.decode((0x3f << 5) | 1, b"", check=True)
        self.assertEqual(e.exception.err, "UNKNOWN_ID")

    def test_param_table_matches_header(self):
        keys = [r["key"] for r in self.p.params]
        self.assertEqual(keys[0], "ctl.rate_hz")
        self.assertIn("force.kp", keys)
        self.assertEqual(len(keys), len(set(keys)))
        self.assertLess(len(keys), 256)      # key index is one byte

    def test_bad_input(self):
        rc, _, err = run_smactl(["log", "--candump", "/nonexistent.log", "-o", "/dev/null"])
        self.assertEqual(rc, 2)
        self.assertIn("no such file", err)


@unittest.skipIf(not HAVE_CAN, "PYTHON3-CAN NOT INSTALLED: bus tests SKIPPED")
class OverVirtualBus(unittest.TestCase):
    """smactl cmd / param against a responder on python-can's virtual bus
    that answers like the board (param_rsp with prm_err_t codes, ack)."""

    def setUp(self):
        import can
        self.p = protocol.Protocol()
        self.chan = "smactl_test_%d" % id(self)
        self.board = can.Bus(interface="virtual", channel=self.chan)
        self.values = {r["key"]: r["def"] for r in self.p.params}
        self.got = []
        self.stop = False
        self.th = threading.Thread(target=self.respond, daemon=True)
        self.th.start()

    def tearDown(self):
        self.stop = True
        self.th.join(2)
        self.board.shutdown()

    def respond(self):
        import can
        while not self.stop:
            m = self.board.recv(timeout=0.02)
            if m is None:
                continue
            msg = self.p.message_of(m.arbitration_id)
            node = self.p.node_of(m.arbitration_id)
            try:
                _, v = self.p.decode(m.arbitration_id, bytes(m.data), check=True)
            except protocol.DecodeError as e:
                cid, data = self.p.encode("ack", {"req_func": m.arbitration_id >> 5,
                                                  "err": e.err}, node)
                self.board.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))
                continue
            self.got.append((msg.name, v))
            if msg.name == "param_req":
                r = self.p.params[v["key"]]
                err = 0
                blamed = 255
                if v["key_hash"] != protocol.key_hash16(r["key"]):
                    err = 1   # UNKNOWN_KEY, as svc_param_handle
                elif v["op"] == 1:
                    x = v["value"]
                    if not math.isfinite(x):
                        err = 2
                    elif not r["min"] <= x <= r["max"]:
                        err = 3
                    elif r["integer"] and x != int(x):
                        err = 4
                    elif (r["key"] == "ctl.rate_hz" and
                          self.values["filter.wc"] > 0.8 * math.pi * x):
                        # INCONSISTENT as ctl_config_compile: the filter
                        # would sit above 0.8 Nyquist at that rate.
                        err = 5
                        blamed = [q["key"] for q in self.p.params].index("filter.wc")
                    else:
                        self.values[r["key"]] = x
                cid, data = self.p.encode("param_rsp", {"key": v["key"], "op": v["op"],
                                                        "err": err, "bad_key": blamed,
                                                        "key_hash8": v["key_hash"] & 0xFF,
                                                        "value": self.values[r["key"]]}, node)
            else:
                cid, data = self.p.encode("ack", {"req_func": m.arbitration_id >> 5, "err": 0},
                                          node)
            self.board.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))

    def ctl(self, *argv):
        return run_smactl([argv[0], "--interface", "virtual", "--channel", self.chan,
                           "--node", "3"] + list(argv[1:]))

    def test_param_set_get_and_refusal(self):
        rc, out, err = self.ctl("param", "set", "force.kp", "135")
        self.assertEqual(rc, 0, err)
        self.assertIn("force.kp = 135", out)
        rc, out, _ = self.ctl("param", "get", "force.kp")
        self.assertEqual(out.strip(), "force.kp = 135")
        rc, out, err = self.ctl("param", "set", "force.kp", "2000")
        self.assertEqual(rc, 1)
        self.assertIn("refused: RANGE (3)", err)
        rc, _, err = self.ctl("param", "set", "no.such", "1")
        self.assertEqual(rc, 2)
        self.assertIn("unknown parameter key", err)

    def test_param_inconsistent_names_the_blamed_key(self):
        # A set refused as a whole (INCONSISTENT) names the key the board
        # blamed, with its present value; ctl.rate_hz gets the boot note.
        rc, out, err = self.ctl("param", "set", "filter.wc", "3000")
        self.assertEqual(rc, 0, err)
        rc, out, err = self.ctl("param", "set", "ctl.rate_hz", "1000")
        self.assertEqual(rc, 1)
        self.assertIn("refused: INCONSISTENT (5)", err)
        self.assertIn("the set would make filter.wc = 3000 invalid", err)
        rc, out, err = self.ctl("param", "set", "ctl.rate_hz", "20000")
        self.assertEqual(rc, 0, err)
        self.assertIn("ctl.rate_hz = 20000", out)
        self.assertIn("takes effect at the next boot", out)

    def test_param_other_firmware_table(self):
        # The board holds another key at force.kp's index: its hash check
        # answers UNKNOWN_KEY, and smactl says why instead of a value.
        idx = [r["key"] for r in self.p.params].index("force.kp")
        other = dict(self.p.params[idx], key="force.other")
        self.p.params[idx] = other
        self.values["force.other"] = self.values["force.kp"]
        rc, out, err = self.ctl("param", "set", "force.kp", "135")
        self.assertEqual(rc, 2)
        self.assertIn("does not know this key at index %d" % idx, err)
        self.assertNotIn("force.kp = 135", out)
        self.assertEqual(self.values["force.other"], self.values["force.kp"])

    def test_missing_interface_prints_ip_link(self):
        rc, _, err = run_smactl(["cmd", "--interface", "socketcan", "--channel", "vcan97",
                                 "arm"])
        self.assertEqual(rc, 2)
        self.assertIn("ip link add dev vcan97 type vcan", err)
        self.assertIn("ip link set vcan97 up", err)

    def test_param_save_load(self):
        prof = tempfile.NamedTemporaryFile("w", suffix=".prm", delete=False)
        prof.close()
        try:
            self.values["force.kp"] = 99.0
            rc, _, err = self.ctl("param", "save", prof.name)
            self.assertEqual(rc, 0, err)
            with open(prof.name) as f:
                text = f.read()
            self.assertIn("force.kp = 99", text)
            self.values["force.kp"] = 1.0
            rc, _, err = self.ctl("param", "load", prof.name)
            self.assertEqual(rc, 0, err)
            self.assertEqual(self.values["force.kp"], 99.0)
        finally:
            os.unlink(prof.name)

    def test_cmd_frames(self):
        for argv in (["arm"], ["mode", "diff"], ["setpoint", "1.25"],
                     ["waveform", "sine", "1.0", "0.5", "2.0", "--seg", "1"], ["estop"],
                     ["clear"], ["rate", "tlm_force", "50"]):
            rc, out, err = self.ctl("cmd", *argv)
            self.assertEqual(rc, 0, "%s: %s" % (argv, err))
        names = [n for n, _ in self.got]
        self.assertEqual(names, ["command", "set_mode", "setpoint", "waveform", "command",
                                 "command", "stream_rate"])
        self.assertEqual(self.got[1][1]["mode"], 2)
        self.assertAlmostEqual(self.got[2][1]["ref"], 1.25)
        self.assertAlmostEqual(self.got[3][1]["period"], 2.0)
        self.assertEqual(self.got[3][1]["seg"], 1)
        self.assertEqual(self.got[4][1]["cmd"], 4)
        self.assertEqual(self.got[6][1]["div"], 50)

    def test_waveform_program(self):
        # Two segments from the text syntax, then the OFF frame that
        # publishes them with the repeat count (svc_cmd.h).
        rc, out, err = self.ctl("cmd", "waveform", "sine 2 1 0.5; trapezoid -1.5 0.25 2",
                                "--repeat", "3")
        self.assertEqual(rc, 0, err)
        w = [v for n, v in self.got if n == "waveform"]
        self.assertEqual([x["seg"] for x in w], [0, 1, 2])
        self.assertEqual([x["shape"] for x in w], [3, 4, 0])
        self.assertAlmostEqual(w[0]["amplitude"], 2.0)
        self.assertAlmostEqual(w[1]["offset"], 0.25)
        self.assertAlmostEqual(w[1]["period"], 2.0)
        self.assertEqual(w[2]["repeat"], 3)
        with tempfile.NamedTemporaryFile("w", suffix=".wave", delete=False) as f:
            f.write("# a staircase\nstep 1 0 1\nstep 2 0 1\nramp -3 3 0.5\n")
        try:
            self.got.clear()
            rc, _, err = self.ctl("cmd", "waveform", "--file", f.name)
            self.assertEqual(rc, 0, err)
            self.assertEqual([v["shape"] for n, v in self.got], [1, 1, 2, 0])
        finally:
            os.unlink(f.name)
        for bad, why in (("sine 1 0", "SHAPE AMP OFFSET SECONDS"), ("warble 1 0 1", "unknown shape"),
                         ("sine a b c", "not numbers"), ("", "empty")):
            self.got.clear()
            rc, _, err = self.ctl("cmd", "waveform", bad)
            self.assertEqual(rc, 2, bad)
            self.assertIn(why, err)
            self.assertEqual(self.got, [])   # nothing sent on bad input

    def test_cmd_bad_value(self):
        rc, _, err = self.ctl("cmd", "mode", "warp")
        self.assertEqual(rc, 2)
        rc, _, err = self.ctl("cmd", "setpoint", "1e9")
        self.assertEqual(rc, 2)
        self.assertIn("does not fit", err)


if __name__ == "__main__":
    unittest.main()
