"""smactl config (show, save, load, export, import, diff) over python-can's
virtual bus against a scripted peer that keeps a board's configuration
the way host_sim/board_store.c does: two slots with sequence numbers, an
uncalibrated board refusing to save a set whose cal.* values are all the
compiled defaults, a flash failure leaving the previous record live, LOAD
bringing back the stored set."""

import math
import os
import struct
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
from sma_pytest import run_smactl  # noqa: E402

try:
    import can  # noqa: F401
    HAVE_CAN = True
except ImportError:
    HAVE_CAN = False
    sys.stderr.write("\n*** test_smactl_config: python3-can NOT INSTALLED: SKIPPED ***\n")


def f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]



@unittest.skipIf(not HAVE_CAN, "PYTHON3-CAN NOT INSTALLED")
class ConfigOverVirtualBus(unittest.TestCase):
    def setUp(self):
        import can
        self.p = protocol.Protocol()
        self.chan = "smactl_cfg_%d" % id(self)
        self.board = can.Bus(interface="virtual", channel=self.chan)
        self.defaults = {r["key"]: f32(r["def"]) for r in self.p.params}
        self.live = dict(self.defaults)
        self.slots = [None, None]       # (seq, values)
        self.live_slot = None
        self.status = "DEFAULTS"
        self.flash_fails = False
        self.got = []
        self.stop = False
        self.th = threading.Thread(target=self.respond, daemon=True)
        self.th.start()

    def tearDown(self):
        self.stop = True
        self.th.join(2)
        self.board.shutdown()

    def calibrated(self):
        return self.live_slot is not None

    def save(self):
        cal_present = any(self.live[k] != self.defaults[k] for k in self.live
                          if k.startswith("cal."))
        if not self.calibrated() and not cal_present:
            self.status = "REFUSED"
            return
        if self.flash_fails:
            self.status = "FLASH"
            return
        slot = 1 if self.live_slot == 0 else 0
        seq = 1 if self.live_slot is None else self.slots[self.live_slot][0] + 1
        self.slots[slot] = (seq, dict(self.live))
        self.live_slot = slot
        self.status = "OK"

    def info(self, op):
        seq = self.slots[self.live_slot][0] if self.calibrated() else 0
        return {"op": op, "status": self.status,
                "live_slot": float("nan") if self.live_slot is None else self.live_slot,
                "layout": 1, "calibrated": int(self.calibrated()), "migrated": 0, "seq": seq}

    def respond(self):
        import can
        while not self.stop:
            m = self.board.recv(timeout=0.02)
            if m is None:
                continue
            msg = self.p.message_of(m.arbitration_id)
            node = self.p.node_of(m.arbitration_id)
            _, v = self.p.decode(m.arbitration_id, bytes(m.data), check=True)
            self.got.append((msg.name, v))
            if msg.name == "param_req":
                r = self.p.params[v["key"]]
                err = 0
                op = self.p.enum_name("param_op", v["op"])
                if op == "SET":
                    x = f32(v["value"])
                    if not r["min"] <= x <= r["max"]:
                        err = 3
                    else:
                        self.live[r["key"]] = x
                elif op == "SAVE":
                    self.save()
                name, vals = "param_rsp", {"key": v["key"], "op": v["op"], "err": err,
                                           "bad_key": 255, "key_hash8": v["key_hash"] & 0xFF,
                                           "value": self.live[r["key"]]}
            elif msg.name == "config_req":
                op = self.p.enum_name("cfg_op", v["op"])
                if op == "LOAD":
                    if self.calibrated():
                        self.live = dict(self.slots[self.live_slot][1])
                        self.status = "OK"
                    else:
                        self.status = "DEFAULTS"
                name, vals = "config_rsp", self.info(op)
            else:
                continue
            cid, data = self.p.encode(name, vals, node)
            self.board.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))

    def ctl(self, *argv):
        return run_smactl(["config", "--interface", "virtual", "--channel", self.chan,
                           "--node", "4", "--timeout", "1"] + list(argv))

    def tmpfile(self):
        f = tempfile.NamedTemporaryFile("w", suffix=".prm", delete=False)
        f.close()
        self.addCleanup(os.unlink, f.name)
        return f.name

    def test_show_uncalibrated(self):
        rc, out, err = self.ctl("show")
        self.assertEqual(rc, 0, err)
        self.assertIn("node 4: no stored record (compiled defaults)", out)
        self.assertIn("calibrated: NO (arming refused", out)

    def test_save_refused_without_calibration(self):
        rc, out, err = self.ctl("save")
        self.assertEqual(rc, 1)
        self.assertIn("save refused: REFUSED; the previous configuration stands", err)
        self.assertEqual(self.slots, [None, None])

    def test_save_alternates_slots_and_show(self):
        self.live["cal.lc_l_offset"] = 33000.0
        rc, out, err = self.ctl("save")
        self.assertEqual(rc, 0, err)
        self.assertIn("saved: node 4: slot 0 live, sequence 1, layout 1; calibrated: yes", out)
        rc, out, err = self.ctl("save")
        self.assertEqual(rc, 0, err)
        self.assertIn("slot 1 live, sequence 2", out)
        rc, out, _ = self.ctl("show")
        self.assertIn("slot 1 live, sequence 2, layout 1; calibrated: yes; last save/load: OK", out)
        ops = [self.p.enum_name("param_op", v["op"]) for n, v in self.got if n == "param_req"]
        self.assertEqual(ops, ["SAVE", "SAVE"])

    def test_flash_failure_reported(self):
        self.live["cal.lc_l_offset"] = 33000.0
        self.assertEqual(self.ctl("save")[0], 0)
        self.flash_fails = True
        rc, _, err = self.ctl("save")
        self.assertEqual(rc, 1)
        self.assertIn("save refused: FLASH", err)
        self.assertIn("slot 0 live, sequence 1", err)

    def test_export_diff_import_load(self):
        self.live["cal.lc_l_offset"] = 33000.5
        self.live["cal.lc_r_gain"] = f32(2.81e-4)
        self.assertEqual(self.ctl("save")[0], 0)
        prof = self.tmpfile()
        rc, out, err = self.ctl("export", prof)
        self.assertEqual(rc, 0, err)
        with open(prof) as f:
            text = f.read()
        self.assertIn("cal.lc_l_offset = 33000.5\n", text)
        self.assertIn("# node 4: slot 0 live, sequence 1", text)
        self.assertEqual(len([x for x in text.splitlines() if " = " in x]), len(self.p.params))
        rc, out, _ = self.ctl("diff", prof)
        self.assertEqual(rc, 0)
        self.assertIn("0 of %d parameters differ" % len(self.p.params), out)
        # the live set drifts: diff names exactly the changed keys
        self.live["force.kp"] = 12.0
        self.live["cal.lc_r_gain"] = f32(2.9e-4)
        rc, out, _ = self.ctl("diff", prof)
        self.assertEqual(rc, 1)
        self.assertIn("2 of", out)
        self.assertIn("force.kp", out)
        self.assertIn("cal.lc_r_gain", out)
        # import puts the profile back (live only), diff is clean again
        rc, out, err = self.ctl("import", prof)
        self.assertEqual(rc, 0, err)
        self.assertIn("not saved", out)
        self.assertEqual(self.live["cal.lc_r_gain"], f32(2.81e-4))
        self.assertEqual(self.ctl("diff", prof)[0], 0)
        # load brings back the stored record, dropping unsaved changes
        self.live["force.kp"] = 5.0
        rc, out, err = self.ctl("load")
        self.assertEqual(rc, 0, err)
        self.assertIn("loaded: node 4: slot 0 live, sequence 1", out)
        self.assertEqual(self.live["force.kp"], self.defaults["force.kp"])

    def test_load_without_record_refused(self):
        rc, _, err = self.ctl("load")
        self.assertEqual(rc, 1)
        self.assertIn("load refused: DEFAULTS; live parameters unchanged", err)

    def test_bad_profile_sends_nothing(self):
        prof = self.tmpfile()
        for body, want in (("force.kp = 5000\n", "force.kp = 5000: out of range; valid range [0, 1000]"),
                           ("no.such = 1\n", "no.such: unknown parameter key"),
                           ("force.kp = abc\n", "not a number"),
                           ("antioverload.mode = 1.5\n", "(whole number)"),
                           ("force.kp 5\n", "expected key = value")):
            with open(prof, "w") as f:
                f.write("force.ti = 0.02\n" + body)
            rc, _, err = self.ctl("import", prof)
            self.assertEqual(rc, 2, body)
            self.assertIn(want, err)
            self.assertEqual(len(err.strip().splitlines()), 1)
        self.assertEqual(self.got, [])
        rc, _, err = self.ctl("diff", "/nonexistent.prm")
        self.assertEqual(rc, 2)
        self.assertIn("no such file", err)


if __name__ == "__main__":
    unittest.main()
