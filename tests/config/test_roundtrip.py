"""host_sim's board keeps its calibration across power cycles
(docs/calibration.md): sma_sim calibrate on a bed whose sensors are off
nominal finds them and saves; a new process (a power cycle) booting from the
flash image gives the calibrated readings bit for bit; an erased, missing or
corrupted image boots uncalibrated and the board refuses to arm; a slot with
a CRC error or an unknown layout is refused with its reason and the older
slot is used; implausible results are refused and nothing is written.

Run: SMA_SIM=build/host/host_sim/sma_sim python3 tests/config/test_roundtrip.py
(CTest sets SMA_SIM.) About 10 s.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest

SIM = os.environ.get("SMA_SIM") or os.path.join(
    os.path.dirname(__file__), "..", "..", "build", "host", "host_sim", "sma_sim")

NOMINAL_GAIN = 18.0 / 65536.0   # N/code, cal_proc.h CAL_LC_GAIN_NOMINAL
# The simulated bed: sensitivities and zeros off nominal, a weaker
# amplifier, a warmer-wound wire, the encoder mounted off zero. Scales
# below 1: a cell reading high would put 9 N outside the +-9 N ADC, which
# calibration refuses (test_refusals).
BED = {"sensor.lc_l_scale": 0.96, "sensor.lc_r_scale": 0.94, "sensor.lc_l_zero": 0.2,
       "sensor.lc_r_zero": -0.3, "sensor.imax": 0.77, "sensor.enc_offset": 123,
       "sensor.noise": 0.001, "plant.rcold": 96}
RUN = ["run", "--scenario", "fig6.22", "--duration", "2", "--quiet"]
# The logs compared byte for byte share a start: their stamps are epoch
# time from it (host_sim/can_dump.h), by default the wall clock.
LOG_START = ["--candump-start", "1700000000"]


def bed_args(bed=None, **over):
    b = dict(BED if bed is None else bed)
    b.update(over)
    out = []
    for k, v in b.items():
        out += ["--set", "%s=%s" % (k, v)]
    return out


def sim(*argv):
    return subprocess.run([SIM] + list(argv), capture_output=True, text=True)


def read(path):
    with open(path, "rb") as f:
        return f.read()


def parse_results(text):
    """key = value pairs printed by calibrate."""
    return {k: float(v) for k, v in re.findall(r"\b((?:cal|rapid)\.\w+) = (\S+)", text)}


def heartbeats(log, node=1):
    """(state, limits) of each heartbeat (func 1) in a candump log."""
    cid = "%03X" % ((1 << 5) | node)
    out = []
    with open(log) as f:
        lines = f.readlines()
    for line in lines:
        frame = line.split()[2]
        if frame.startswith(cid + "#"):
            data = bytes.fromhex(frame.split("#")[1])
            out.append((data[0], data[3]))
    return out


def csv_rows(path):
    with open(path) as f:
        head = f.readline().strip().split(",")
        return [dict(zip(head, map(float, line.split(",")))) for line in f]


@unittest.skipUnless(os.access(SIM, os.X_OK), "sma_sim not built (set SMA_SIM)")
class RoundTrip(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="sma_cfg_")
        cls.img = os.path.join(cls.tmp, "board.img")
        r = sim("calibrate", "--flash", cls.img, *bed_args())
        if r.returncode != 0:
            raise AssertionError("calibrate failed: %s %s" % (r.stdout, r.stderr))
        cls.cal_out = r.stdout
        cls.res = parse_results(r.stdout)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def path(self, name):
        return os.path.join(self.tmp, name)

    def test_calibration_found_the_bed(self):
        self.assertIn("saved: %s slot 0, sequence 1, layout 1" % self.img, self.cal_out)
        r = self.res
        # Offsets: zero / nominal gain from mid-scale. Bound: noise 0.001 N
        # = 3.6 codes, over 500 samples 0.16 code; ADC rounding dithered by
        # the noise adds no bias; 0.5 code is 3 of those standard errors.
        self.assertAlmostEqual(r["cal.lc_l_offset"], 32768 + 0.2 / NOMINAL_GAIN, delta=0.5)
        self.assertAlmostEqual(r["cal.lc_r_offset"], 32768 - 0.3 / NOMINAL_GAIN, delta=0.5)
        # Gains: nominal / scale. The 0.2 kg span is ~7000 codes, so the
        # two 0.16-code errors are 3e-5 relative; 2e-4 is a safe bound.
        self.assertAlmostEqual(r["cal.lc_l_gain"] / (NOMINAL_GAIN / 0.96), 1.0, delta=2e-4)
        self.assertAlmostEqual(r["cal.lc_r_gain"] / (NOMINAL_GAIN / 0.94), 1.0, delta=2e-4)
        # Amplifier: DAC 1024 into 100 ohm = 19.3 V = 12619 codes, one code
        # of quantisation is 8e-5 relative.
        self.assertAlmostEqual(r["cal.dac_fs_a"], 0.77, delta=0.77 * 1e-4)
        self.assertEqual(r["cal.enc_zero"], 123)
        # R0 = 96 ohm within the voltage quantisation (1 code in 3150 =
        # 3e-4); Rt and Rramp as cal_proc.h derives them (thesis 6.3.2).
        r0 = float(re.search(r"R0 left (\S+) ohm", self.cal_out).group(1))
        self.assertAlmostEqual(r0, 96.0, delta=96 * 4e-4)
        self.assertAlmostEqual(r["rapid.rt"], 1.05 * 81.4 / 94 * r0, delta=1e-3)
        self.assertAlmostEqual(r["rapid.rramp"], r["rapid.rt"] + 5 / 94 * r0, delta=1e-3)

    def test_power_cycle_reproduces_readings_bit_for_bit(self):
        before = read(self.img)
        outs = []
        for k in range(2):   # two boots of the same board: two processes
            csv, log = self.path("boot%d.csv" % k), self.path("boot%d.log" % k)
            r = sim(*RUN, *bed_args(), "--flash", self.img, "--csv", csv, "--candump", log,
                    *LOG_START)
            self.assertEqual(r.returncode, 0, r.stderr)
            outs.append((read(csv), read(log)))
        self.assertEqual(outs[0], outs[1])
        # The same board with the calibration typed in by hand (the values
        # calibrate printed, %.9g: exact for float32): the same bytes, so
        # the store gave back exactly what calibration computed.
        csv, log = self.path("manual.csv"), self.path("manual.log")
        sets = []
        for k, v in self.res.items():
            sets += ["--set", "%s=%.9g" % (k, v)]
        r = sim(*RUN, *bed_args(), *sets, "--csv", csv, "--candump", log, *LOG_START)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(read(csv), outs[0][0])
        self.assertEqual(read(log), outs[0][1])
        self.assertEqual(read(self.img), before)   # booting writes nothing
        # Calibrated, the board measures the bed: its mean force error is
        # the filter's lag on the ramps only; on compiled defaults it adds
        # the 0.2 N zero error and 4 % of sensitivity (~0.2 N here).
        raw = self.path("defaults.csv")
        r = sim(*RUN, *bed_args(), "--csv", raw)
        self.assertEqual(r.returncode, 0, r.stderr)

        def bias(path):
            rows = csv_rows(path)
            return sum(x["fraw_l_n"] - x["f_l_n"] for x in rows) / len(rows)
        self.assertLess(abs(bias(csv)), 0.005)
        self.assertGreater(abs(bias(raw)), 0.1)

    def uncalibrated(self, img, name, show=True):
        csv, log = self.path(name + ".csv"), self.path(name + ".log")
        r = sim(*RUN, *bed_args(), "--flash", img, "--csv", csv, "--candump", log)
        self.assertEqual(r.returncode, 0, r.stderr)
        hb = heartbeats(log)
        self.assertEqual(len(hb), 20)
        for state, limits in hb:
            self.assertEqual(state, 1, "heartbeat state %d: not DISARMED" % state)
            self.assertTrue(limits & 0x80, "heartbeat limits without UNCAL")
        rows = csv_rows(csv)
        self.assertTrue(all(x["dac_l"] == 0 and x["dac_r"] == 0 for x in rows))
        self.assertTrue(all(int(x["limits"]) & 0x80 for x in rows))
        if not show:
            return None
        s = sim("config", "show", "--flash", img)
        self.assertEqual(s.returncode, 0, s.stderr)
        self.assertIn("calibrated: NO (arming refused)", s.stdout)
        return s.stdout

    def test_erased_missing_or_garbage_boots_uncalibrated(self):
        empty = self.path("empty.img")
        open(empty, "wb").close()
        self.assertIn("empty or not a configuration record", self.uncalibrated(empty, "empty"))
        erased = self.path("erased.img")
        with open(erased, "wb") as f:
            f.write(b"\xff" * 4096)
        self.uncalibrated(erased, "erased")
        missing = self.path("missing.img")
        self.uncalibrated(missing, "missing", show=False)
        self.assertFalse(os.path.exists(missing))  # boot creates nothing
        # config show reads an image: a missing one is a mistake (one line)
        s = sim("config", "show", "--flash", missing)
        self.assertEqual((s.returncode, s.stdout), (2, ""))
        self.assertEqual(s.stderr.splitlines(), ["error: config show: --flash %s: no such file "
                                                 "(sma_sim calibrate --flash FILE writes one)"
                                                 % missing])
        junk = self.path("junk.img")
        with open(junk, "wb") as f:
            f.write(bytes((i * 37 + 11) & 0xFF for i in range(4096)))
        self.uncalibrated(junk, "junk")

    def two_records(self, name):
        """An image with seq 1 (enc zero 123) in slot 0 and seq 2 (enc zero
        124) in slot 1."""
        img = self.path(name)
        shutil.copy(self.img, img)
        r = sim("calibrate", "--flash", img, *bed_args(**{"sensor.enc_offset": 124}))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("slot 1, sequence 2", r.stdout)
        return img

    def export(self, img):
        r = sim("config", "export", "--flash", img)
        self.assertEqual(r.returncode, 0, r.stderr)
        return parse_results(r.stdout)

    def patch(self, img, offset, data):
        with open(img, "r+b") as f:
            f.seek(offset)
            f.write(data)

    def test_crc_error_falls_back_to_older_slot(self):
        img = self.two_records("crc.img")
        self.assertEqual(self.export(img)["cal.enc_zero"], 124)
        # one bit of a stored value in slot 1 (page 255 = bytes 2048..4095;
        # the pairs start at word 2)
        with open(img, "rb") as f:
            b = bytearray(f.read())
        b[2048 + 16 + 5] ^= 0x04
        with open(img, "wb") as f:
            f.write(b)
        s = sim("config", "show", "--flash", img)
        self.assertIn("slot 0 live, sequence 1", s.stdout)
        self.assertIn("slot 1: CRC mismatch: the record is corrupt", s.stdout)
        self.assertEqual(self.export(img)["cal.enc_zero"], 123)
        # and the board runs calibrated on it
        r = sim(*RUN, *bed_args(), "--flash", img, "--candump", self.path("crc.log"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertTrue(all(not lim & 0x80 for _, lim in heartbeats(self.path("crc.log"))))

    def test_unknown_layout_refused_with_reason(self):
        img = self.two_records("layout.img")
        self.patch(img, 2048 + 4, (7).to_bytes(2, "little"))   # word 0 bits 32..47
        s = sim("config", "show", "--flash", img)
        self.assertIn("slot 1: record layout is newer than this firmware's; refused", s.stdout)
        self.assertEqual(self.export(img)["cal.enc_zero"], 123)
        # both slots unusable: defaults, uncalibrated
        self.patch(img, 4, (0).to_bytes(2, "little"))
        out = self.uncalibrated(img, "layout")
        self.assertIn("older than any this firmware migrates", out)

    def refused(self, want, *extra):
        img = self.path("refused.img")
        shutil.copy(self.img, img)
        before = read(img)
        r = sim("calibrate", "--flash", img, *extra)
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertEqual(len(r.stderr.splitlines()), 1, r.stderr)
        self.assertIn(want, r.stderr)
        self.assertIn("nothing saved", r.stderr)
        self.assertEqual(read(img), before)

    def test_refusals(self):
        # noise 5 mN std = 18 codes > the 10-code tare limit
        self.refused("tare left refused: samples not repeatable", *bed_args(**{"sensor.noise": 0.005}))
        # a cell 6 % hot reads 9 N beyond its +-9 N ADC: the trip would be blind
        self.refused("span left refused: span would put the 9 N trip beyond the ADC range",
                     *bed_args(**{"sensor.lc_l_scale": 1.06}))
        # a span 30 % off nominal
        self.refused("span right refused: result outside its plausible range",
                     *bed_args(**{"sensor.lc_r_scale": 0.7}))
        # a 400 ohm wire is no 100 um Flexinol of this length
        self.refused("cold resistance refused: result outside its plausible range",
                     *bed_args(**{"plant.rcold": 400}))
        # an amplifier at 0.5 A full scale
        self.refused("amplifier refused: result outside its plausible range",
                     *bed_args(**{"sensor.imax": 0.5}))

    def test_bad_input(self):
        bad = self.path("short.img")
        with open(bad, "wb") as f:
            f.write(b"\xff" * 100)
        for argv in (RUN + ["--flash", bad], ["calibrate", "--flash", bad],
                     ["calibrate"], ["calibrate", "--flash", self.img, "--set", "force.kp=1"],
                     ["calibrate", "--flash", self.img, "--mass", "5"]):
            r = sim(*argv)
            self.assertEqual(r.returncode, 2, argv)
            self.assertEqual(len(r.stderr.splitlines()), 1, r.stderr)
        self.assertIn("not a flash image (100 bytes; expected 0 or 4096)",
                      sim("config", "show", "--flash", bad).stderr)


if __name__ == "__main__":
    if not os.access(SIM, os.X_OK):
        sys.stderr.write("sma_sim not found at %s (set SMA_SIM)\n" % SIM)
    unittest.main()
