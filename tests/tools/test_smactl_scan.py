"""smactl scan (tools/smactl/smactl/scan.py): the decoding of heartbeats and
IDENTIFY answers into one row per board, and a scan over python-can's
virtual bus against three scripted boards (docs/protocol.md "Boards on a
bus"): one answers the broadcast only when asked again at its own node, as
a board whose answer was lost or that booted after the broadcast.

    /usr/bin/python3 tests/tools/test_smactl_scan.py
"""

import os
import sys
import threading
import time
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(REPO, "proto"))
sys.path.insert(0, os.path.join(REPO, "tools", "smactl"))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))

import protocol  # noqa: E402
from smactl import scan  # noqa: E402
from sma_pytest import run_smactl  # noqa: E402

P = protocol.Protocol()
with open(os.path.join(REPO, "VERSION")) as _f:
    VERSION = tuple(int(x) for x in _f.read().strip().split("."))

try:
    import can  # noqa: F401
    HAVE_CAN = True
except ImportError:
    HAVE_CAN = False


def ident_frames(node, uid, build=0xA303497A, version=VERSION, proto=None):
    """The three frames a board answers IDENTIFY with (svc_cmd_answer_identify)."""
    return [P.encode("identify", {"ver_major": version[0], "ver_minor": version[1],
                                  "ver_patch": version[2],
                                  "proto": P.version if proto is None else proto,
                                  "build_id": build}, node),
            P.encode("uid_lo", {"w0": uid[0], "w1": uid[1]}, node),
            P.encode("uid_hi", {"w2": uid[2]}, node)]


def heartbeat(node, state="DISARMED", fault="NONE"):
    return P.encode("heartbeat", {"state": state, "mode": "OFF", "fault": fault, "uptime": 1.5},
                    node)


class Decoding(unittest.TestCase):
    def test_rows(self):
        sc = scan.Scan(P)
        for cid, data in [heartbeat(2), heartbeat(1, "FAULT", "KEEPALIVE")]:
            self.assertEqual(sc.feed(0.0, cid, data), "heartbeat")
        for cid, data in ident_frames(1, (0x00010001, 0x01, 0x45414D53)) + \
                ident_frames(2, (2, 0x6F0E5BAE, 0x53414D53)):
            sc.feed(0.0, cid, data)
        # a frame of another message and one of a wrong length: not counted
        self.assertIsNone(sc.feed(0.0, *P.encode("ack", {"req_func": 16}, 3)))
        self.assertIsNone(sc.feed(0.0, heartbeat(4)[0], b"\x01"))
        rows = sc.rows()
        self.assertEqual([r["node"] for r in rows], [1, 2])
        self.assertEqual(rows[0]["version"], "%d.%d.%d" % VERSION)
        self.assertEqual(rows[0]["build"], "a303497a")
        # word 2 first, as ST's tools print U_ID[95:0]
        self.assertEqual(rows[0]["serial"], "45414D530000000100010001")
        self.assertEqual((rows[0]["state"], rows[0]["fault"]), ("FAULT", "KEEPALIVE"))
        self.assertEqual(rows[1]["serial"], "53414D536F0E5BAE00000002")
        self.assertEqual(rows[1]["note"], "")
        self.assertEqual(sc.unidentified(), [])
        text = scan.table(rows)
        self.assertEqual(text.splitlines()[0],
                         "node  version   build     serial                    state     fault")
        self.assertEqual(text.splitlines()[1],
                         "   1  %-8s  a303497a  45414D530000000100010001  FAULT     KEEPALIVE"
                         % ("%d.%d.%d" % VERSION))

    def test_notes(self):
        sc = scan.Scan(P)
        sc.feed(0.0, *heartbeat(7))                      # heartbeat, no answer
        for cid, data in ident_frames(9, (1, 2, 3), proto=P.version + 1):
            sc.feed(0.0, cid, data)                      # answer, no heartbeat
        for uid in ((1, 1, 1), (2, 2, 2)):               # two boards at node 4
            for cid, data in ident_frames(4, uid):
                sc.feed(0.0, cid, data)
        self.assertEqual(sc.unidentified(), [7])
        rows = {r["node"]: r for r in sc.rows()}
        self.assertEqual(rows[7]["note"], "no answer to IDENTIFY")
        self.assertEqual((rows[7]["version"], rows[7]["serial"]), ("?", "?"))
        self.assertIn("protocol %d, this smactl %d" % (P.version + 1, P.version),
                      rows[9]["note"])
        self.assertIn("no heartbeat", rows[9]["note"])
        self.assertIn("CONFLICT: 2 boards answer at this node", rows[4]["note"])


@unittest.skipIf(not HAVE_CAN, "PYTHON3-CAN NOT INSTALLED: bus tests SKIPPED")
class OverVirtualBus(unittest.TestCase):
    """Boards 1, 2 and 5 on a virtual bus: heartbeats at 10 Hz; 1 and 2
    answer the broadcast IDENTIFY, 5 only its own node's."""
    UIDS = {1: (0x00470031, 0x3331510F, 0x20353935), 2: (2, 0x11, 0x53414D53),
            5: (5, 0x55, 0x53414D53)}

    def setUp(self):
        import can
        self.chan = "scan_test_%d" % id(self)
        self.bus = can.Bus(interface="virtual", channel=self.chan)
        self.stop = False
        self.asked = []
        self.th = threading.Thread(target=self.boards, daemon=True)
        self.th.start()

    def tearDown(self):
        self.stop = True
        self.th.join(2)
        self.bus.shutdown()

    def send(self, cid, data):
        import can
        self.bus.send(can.Message(arbitration_id=cid, data=data, is_extended_id=False))

    def boards(self):
        next_hb = 0.0
        while not self.stop:
            if time.monotonic() >= next_hb:
                for n in self.UIDS:
                    self.send(*heartbeat(n))
                next_hb = time.monotonic() + 0.1
            m = self.bus.recv(timeout=0.01)
            if m is None:
                continue
            msg, v = P.decode(m.arbitration_id, bytes(m.data))
            if msg.name == "bcast" and v["cmd"] == P.enums["command"]["IDENTIFY"]:
                self.asked.append("bcast")
                for n in (1, 2):
                    for f in ident_frames(n, self.UIDS[n]):
                        self.send(*f)
            elif msg.name == "command" and v["cmd"] == P.enums["command"]["IDENTIFY"]:
                n = P.node_of(m.arbitration_id)
                self.asked.append(n)
                for f in ident_frames(n, self.UIDS[n]):
                    self.send(*f)

    def test_scan_finds_three(self):
        rc, out, err = run_smactl(["scan", "--interface", "virtual", "--channel", self.chan,
                                   "--listen", "0.5"])
        self.assertEqual(rc, 0, err)
        lines = out.splitlines()
        self.assertEqual(len(lines), 4, out)
        self.assertEqual([int(l.split()[0]) for l in lines[1:]], [1, 2, 5])
        for l, n in zip(lines[1:], (1, 2, 5)):
            u = self.UIDS[n]
            self.assertIn("%08X%08X%08X" % (u[2], u[1], u[0]), l)
            self.assertIn("%d.%d.%d" % VERSION, l)
            self.assertIn("DISARMED", l)
            self.assertNotIn("(", l)      # no note: every board complete
        self.assertEqual(self.asked, ["bcast", 5])

    def test_empty_bus(self):
        self.stop = True
        self.th.join(2)
        rc, out, err = run_smactl(["scan", "--interface", "virtual", "--channel", self.chan,
                                   "--listen", "0.2"])
        self.assertEqual(rc, 1)
        self.assertEqual(out, "")
        self.assertIn("no board on %s" % self.chan, err)
        rc, _, err = run_smactl(["scan", "--interface", "virtual", "--channel", self.chan,
                                 "--listen", "0"])
        self.assertEqual(rc, 2)
        self.assertIn("--listen 0: expected seconds in (0, 60]", err)


if __name__ == "__main__":
    unittest.main()
