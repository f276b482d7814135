"""The CAN protocol: generated files up to date, and the C code and the DBC
agree (frames packed by proto/generated's C decode, through the DBC with
python3-canmatrix, to the values the C code was given).

Run from the repository root:
    /usr/bin/python3 -m unittest tests/proto/test_proto_gen.py
"""

import os
import random
import shutil
import subprocess
import sys
import tempfile
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
PROTO_DIR = os.path.join(REPO, "proto")
sys.path.insert(0, PROTO_DIR)

import gen_proto  # noqa: E402
import protocol  # noqa: E402

DBC = os.path.join(PROTO_DIR, "generated", "smadrive.dbc")
CC = shutil.which("cc") or shutil.which("gcc")


def load_dbc():
    import logging
    logging.getLogger("canmatrix").setLevel(logging.ERROR)
    import canmatrix.formats
    dbs = canmatrix.formats.loadp(DBC)
    return list(dbs.values())[0]


class GeneratedUpToDate(unittest.TestCase):
    def test_check(self):
        rc = gen_proto.main(["--check"])
        self.assertEqual(rc, 0, "proto/generated out of date: "
                                "run /usr/bin/python3 proto/gen_proto.py")

    def test_layout_rules(self):
        p = protocol.Protocol()
        for m in p.messages:
            self.assertLessEqual(m.dlc, 64 if m.fd else 8, m.name)
        fd = p.by_name["tlm_fd"]
        self.assertEqual(fd.dlc, 64)
        self.assertEqual(len(fd.samples), 2)
        # every tlm_snapshot_t quantity is in each sample
        self.assertEqual(len(fd.samples[0]), 19)

    def test_bad_definition_refused(self):
        bad = ("version: 1\nnode_bits: 5\nbroadcast_id: 0\nenums: {proto_err: {OK: 0}}\n"
               "messages:\n  - {name: a, func: 1, dir: tx, dlc: 1, signals: "
               "[{name: x, bits: 8}, {name: y, bits: 1}]}\n")
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
            f.write(bad)
        try:
            with self.assertRaises(protocol.ProtocolError):
                protocol.Protocol(f.name)
        finally:
            os.unlink(f.name)


def c_driver(p, cases):
    """C source that packs each case with the generated code and prints
    'name HEX' lines."""
    o = ['#include <stdio.h>', '#include <string.h>', '#include "sma_proto.h"',
         "int main(void)", "{", "    uint8_t b[64];", "    unsigned n;"]
    for k, (m, raw) in enumerate(cases):
        o.append("    {")
        o.append("        sma_%s_msg_t m;" % m.name)
        o.append("        memset(&m, 0, sizeof m);")
        for s in m.signals:
            f = s.name if s.sample is None else "s[%d].%s" % (s.sample, s.base)
            if s.is_float:
                o.append("        m.%s = %r" % (f, raw[s.name]) + "f;")
            else:
                o.append("        m.%s = (%s)(%dLL);" % (f, gen_proto.ctype(s), raw[s.name]))
        o.append("        n = sma_pack_%s(&m, b);" % m.name)
        o.append('        printf("%d ");' % k)
        o.append('        for (unsigned i = 0; i < n; ++i) printf("%02X", b[i]);')
        o.append('        printf("\\n");')
        o.append("    }")
    o += ["    return 0;", "}"]
    return "\n".join(o) + "\n"


@unittest.skipIf(CC is None, "NO C COMPILER: the C-vs-DBC check did not run")
class CAgreesWithDbc(unittest.TestCase):
    def test_random_frames(self):
        p = protocol.Protocol()
        rnd = random.Random(7)
        cases = []
        for m in p.messages:
            for rep in range(6):
                raw = {}
                for s in m.signals:
                    if s.is_float:
                        raw[s.name] = rnd.choice([0.0, 1.5, -2.25, 135.0, 1e-3, 3.0e7])
                    elif s.enum:
                        raw[s.name] = rnd.choice(sorted(s.enum_values.values()))
                    elif rep == 0:
                        raw[s.name] = s.raw_min
                    elif rep == 1:
                        raw[s.name] = s.raw_max
                    else:
                        raw[s.name] = rnd.randint(s.raw_min, s.raw_max)
                cases.append((m, raw))
        tmp = tempfile.mkdtemp(prefix="smaproto_")
        try:
            src = os.path.join(tmp, "drv.c")
            exe = os.path.join(tmp, "drv")
            with open(src, "w") as f:
                f.write(c_driver(p, cases))
            subprocess.run([CC, "-std=c11", "-Wall", "-Werror", "-O0",
                            "-I", os.path.join(REPO, "proto", "generated"), src,
                            os.path.join(REPO, "proto", "generated", "sma_proto.c"),
                            "-o", exe], check=True)
            out = subprocess.run([exe], check=True, capture_output=True, text=True).stdout
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        db = load_dbc()
        lines = out.split()
        self.assertEqual(len(lines), 2 * len(cases))
        for k in range(len(cases)):
            m, raw = cases[int(lines[2 * k])]
            data = bytes.fromhex(lines[2 * k + 1])
            self.assertEqual(len(data), m.dlc, m.name)
            frame = db.frame_by_name(m.name)
            self.assertEqual(frame.arbitration_id.id, m.can_id(1))
            self.assertEqual(bool(frame.is_fd), m.fd, m.name)
            dec = frame.decode(data)
            # protocol.py (smactl's decoder) on the same bytes
            _, mine = p.decode(m.can_id(1), data)
            for s in m.signals:
                got = dec[s.name]
                if s.is_float:
                    self.assertAlmostEqual(float(got.raw_value), raw[s.name],
                                           delta=abs(raw[s.name]) * 1e-6, msg=s.name)
                    continue
                self.assertEqual(int(got.raw_value), raw[s.name], "%s.%s" % (m.name, s.name))
                phys = float(got.phys_value) if not s.enum else int(got.raw_value)
                self.assertAlmostEqual(phys, raw[s.name] * s.scale, places=9)
                if s.enum:
                    self.assertEqual(frame.signal_by_name(s.name).values.get(raw[s.name]),
                                     p.enum_name(s.enum, raw[s.name]))
                if s.none is not None and raw[s.name] == s.none:
                    self.assertNotEqual(mine[s.name], mine[s.name])   # NaN
                elif s.enum:
                    self.assertEqual(mine[s.name], raw[s.name])
                else:
                    self.assertEqual(mine[s.name], raw[s.name] * s.scale)

    def test_dbc_units_and_tables(self):
        db = load_dbc()
        f = db.frame_by_name("tlm_fd")
        self.assertEqual(f.signal_by_name("fm_l_0").unit, "N")
        self.assertEqual(f.signal_by_name("p_l_1").unit, "W")
        self.assertEqual(f.signal_by_name("r_r_0").unit, "ohm")
        hb = db.frame_by_name("heartbeat")
        self.assertEqual(hb.signal_by_name("fault").values[1], "OVERFORCE")
        self.assertEqual(hb.signal_by_name("mode").values[0], "OFF")
        self.assertEqual(hb.signal_by_name("uptime").unit, "s")


if __name__ == "__main__":
    unittest.main()
