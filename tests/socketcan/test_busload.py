#!/usr/bin/env python3
"""Bus load of the smadrive telemetry, computed with worst-case bit stuffing
(busload.py): the classic 1 kHz streams <= 60 % of a 1 Mbit/s bus; the
full 5 kHz CAN FD stream at the board's 1/5 Mbit/s, which is over the 30 %
limit (docs/socketcan.md, "Bus load"), with the capacity a 30 % stream would
have and the data rates the board's FDCAN can run (docs/protocol.md, "Bus
load"). test_bus.py multiplies the same frame times by the frame rates
measured on a real SocketCAN bus.

    /usr/bin/python3 tests/socketcan/test_busload.py
"""

import os
import sys
import unittest
from fractions import Fraction

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(REPO, "proto"))

import busload  # noqa: E402
import protocol  # noqa: E402

# Bit rates of the board (docs/firmware.md, "HAL"; docs/protocol.md, "Bus
# load"): classic CAN 1 Mbit/s; CAN FD 1 Mbit/s nominal with a 5 Mbit/s
# data phase (hal/stm32g4/hal_can.c: 170 MHz / 34 tq).
CLASSIC_BPS = 1_000_000
FD_NOMINAL_BPS = 1_000_000
FD_DATA_BPS_BOARD = 5_000_000
TICK_HZ = 5000.0
# The FDCAN kernel clocks the board has at its 170 MHz system clock
# (RM0440, RCC_CCIPR FDCANSEL: HSE, PLLQ or PCLK1; hal_clock.c: HSE 24 MHz,
# PLL VCO 24 / 6 x 85 = 340 MHz, PLLR / 2 = 170 MHz; PLLQ divides the same
# VCO by 2, 4, 6 or 8. The other way to 170 MHz, a 680 MHz VCO and PLLR / 4,
# is above the G4's 344 MHz VCO maximum, DS12288 PLL characteristics).
FDCAN_KERNEL_HZ = {"PCLK1": Fraction(170_000_000), "HSE": Fraction(24_000_000)}
FDCAN_KERNEL_HZ.update({"PLLQ/%d" % q: Fraction(340_000_000, q) for q in (2, 4, 6, 8)})
# Load limits (docs/socketcan.md, "Bus load"):
LIMIT_CLASSIC = 0.60          # 1 kHz classic stream <= 60 % at 1 Mbit/s
LIMIT_FD = 0.30               # full-rate CAN FD stream <= 30 %


def figures(proto):
    """The bus-load figures of docs/socketcan.md, as fractions."""
    cl = busload.stream_frames(proto, canfd=False)
    fd = busload.stream_frames(proto, canfd=True)
    return {
        "classic_1k": busload.load(cl, CLASSIC_BPS),
        "classic_1k_nostuff": busload.load(cl, CLASSIC_BPS, worst_stuff=False),
        "fd_5k_at_5M": busload.load(fd, FD_NOMINAL_BPS, FD_DATA_BPS_BOARD),
        "fd_5k_at_5M_nostuff": busload.load(fd, FD_NOMINAL_BPS, FD_DATA_BPS_BOARD,
                                            worst_stuff=False),
        "fd_2k5_at_5M": busload.load(busload.stream_frames(proto, canfd=True, rate_hz=2500.0),
                                     FD_NOMINAL_BPS, FD_DATA_BPS_BOARD),
        "raw_5k_at_5M": busload.load(busload.raw_stream_frames(proto), FD_NOMINAL_BPS,
                                     FD_DATA_BPS_BOARD),
        "raw_5k_at_5M_nostuff": busload.load(busload.raw_stream_frames(proto), FD_NOMINAL_BPS,
                                             FD_DATA_BPS_BOARD, worst_stuff=False),
    }


class FrameBits(unittest.TestCase):
    def test_classic_matches_published_bound(self):
        # Davis et al. 2007, eq. 3: 55 + 10 s bits for an 11-bit id frame,
        # worst-case stuffing and the 3-bit interframe space included
        for s in range(9):
            self.assertEqual(busload.classic_frame_bits(s), 55 + 10 * s, s)
            # unstuffed: 44 + 8 s frame bits + 3 interframe bits (ISO 11898-1)
            self.assertEqual(busload.classic_frame_bits(s, worst_stuff=False), 47 + 8 * s, s)

    def test_fd_without_brs_is_classic_plus_fd_fields(self):
        # The two accountings agree where they overlap: for s <= 8 an FD
        # frame, unstuffed, has the classic frame's bits with RRS, IDE, FDF,
        # res, BRS, ESI (6) for RTR, IDE, r0 (3): +3, the 4-bit stuff count,
        # CRC-17 for CRC-15: +2, and 6 fixed stuff bits: +15 bits in all.
        for s in range(9):
            nom, dat = busload.fd_frame_bits(s, worst_stuff=False)
            self.assertEqual(nom + dat, busload.classic_frame_bits(s, worst_stuff=False) + 15, s)

    def test_fd_64_byte_frame(self):
        nom, dat = busload.fd_frame_bits(64)
        # 17 + 4 stuff + 13 at the nominal rate; ESI, DLC, 512 data bits,
        # 129 stuff, 4 stuff count, CRC-21, 7 fixed stuff bits at the data rate
        self.assertEqual((nom, dat), (34, 678))
        self.assertAlmostEqual(busload.fd_frame_time_s(64, 1e6, 5e6), 169.6e-6, places=12)

    def test_stuffing_bound(self):
        # five equal bits then one stuff bit, which starts the next run
        self.assertEqual(busload.max_stuff_bits(4), 0)
        self.assertEqual(busload.max_stuff_bits(5), 1)
        self.assertEqual(busload.max_stuff_bits(9), 2)
        self.assertEqual(busload.max_stuff_bits(534), 133)

    def test_bad_lengths_refused(self):
        with self.assertRaises(ValueError):
            busload.classic_frame_bits(9)
        with self.assertRaises(ValueError):
            busload.fd_frame_bits(10)      # not an FD length (DLC table)


class StreamLoad(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.p = protocol.Protocol()
        cls.f = figures(cls.p)
        sys.stderr.write("\nbus load, worst-case stuffing: classic 1 kHz at 1 Mbit/s %.1f %% "
                         "(%.1f %% unstuffed); CAN FD 5 kHz at 1/5 Mbit/s %.1f %% (%.1f %% "
                         "unstuffed), over the 30 %% limit; 2.5 kHz at 1/5 Mbit/s %.1f %%; "
                         "replay stream (TLM_RAW) 5 kHz at 1/5 Mbit/s %.2f %% (%.2f %% "
                         "unstuffed)\n"
                         % tuple(100 * cls.f[k] for k in (
                             "classic_1k", "classic_1k_nostuff", "fd_5k_at_5M",
                             "fd_5k_at_5M_nostuff", "fd_2k5_at_5M", "raw_5k_at_5M",
                             "raw_5k_at_5M_nostuff")))

    def test_streams_as_in_the_protocol(self):
        cl = busload.stream_frames(self.p, canfd=False)
        fd = busload.stream_frames(self.p, canfd=True)
        self.assertEqual(cl, [(10.0, 8, False), (1000.0, 8, False), (1000.0, 8, False),
                              (1000.0, 8, False)])
        self.assertEqual(fd, [(10.0, 8, False), (2500.0, 64, True)])

    def test_classic_1khz_within_60_percent(self):
        # 3 x 1000 x 135 + 10 x 135 bits/s = 406 350 bit/s
        self.assertAlmostEqual(self.f["classic_1k"], 0.40635, places=9)
        self.assertLessEqual(self.f["classic_1k"], LIMIT_CLASSIC)

    def test_fd_full_rate_at_the_board_rate(self):
        # 2500 x 169.6 us + 10 x 135 us = 42.54 % at 1/5 Mbit/s: over the
        # 30 % limit (docs/protocol.md "Bus load": not met)
        self.assertAlmostEqual(self.f["fd_5k_at_5M"], 0.42535, places=9)
        self.assertGreater(self.f["fd_5k_at_5M"], LIMIT_FD)
        # half rate (stream_rate div 2) is the board's full-signal option within it
        self.assertAlmostEqual(self.f["fd_2k5_at_5M"], 0.21335, places=9)

    def test_replay_stream_within_30_percent(self):
        # Every controller signal of every tick, as the inputs the laptop
        # reruns the core on (docs/protocol.md "Replay stream"): 5000 / 3
        # tlm_raw frames of 169.6 us, 10 keyframe parts and 11 heartbeat +
        # status frames a second, a budget of 10 replay_cmd frames (12 bytes: 34
        # nominal + 153 data bits = 64.6 us) = 28.65 % at 1/5 Mbit/s.
        raw = self.p.by_name["tlm_raw"]
        self.assertEqual(len(raw.samples), 3)
        self.assertEqual(raw.dlc, 64)
        self.assertEqual(busload.fd_frame_bits(12), (34, 153))
        self.assertAlmostEqual(self.f["raw_5k_at_5M"], 0.28649367, places=6)
        self.assertLessEqual(self.f["raw_5k_at_5M"], LIMIT_FD)
        # The samples fill the frame: the 32-bit header and 3 x 160 bits.
        self.assertEqual(32 + 3 * sum(sig.bits for sig in raw.samples[0]), 512)

    def test_capacity_of_a_30_percent_stream(self):
        # What a 30 % stream at 1/5 Mbit/s can carry: heartbeat + status take
        # 11 x 135 us/s; (0.30 - 0.001485) / (5000 x 169.6 us) = 0.352 frames
        # per tick, so >= 3 ticks per 64-byte frame and, with the 16-bit
        # sequence and the 8 bits of mode and fault, (512 - 24) / 3 = 162
        # bits per tick, against the 240 of tlm_fd's sample.
        other = busload.load([(11.0, 8, False)], FD_NOMINAL_BPS)
        self.assertAlmostEqual(other, 0.001485, places=9)
        k, bits = busload.fd_sample_capacity_bits(LIMIT_FD, TICK_HZ, FD_NOMINAL_BPS,
                                                  FD_DATA_BPS_BOARD, 24, other)
        self.assertEqual((k, bits), (3, 162))
        m = self.p.by_name["tlm_fd"]
        sample_bits = sum(sig.bits for sig in m.samples[0])
        self.assertEqual(sample_bits, 240)
        sys.stderr.write("30 %% at 1/5 Mbit/s carries %d ticks per 64-byte frame, %d bits "
                         "per tick; tlm_fd's sample has %d\n" % (k, bits, sample_bits))
        # the smallest frame does not help: 48 bytes still need 3 ticks
        self.assertEqual(busload.fd_sample_capacity_bits(LIMIT_FD, TICK_HZ, FD_NOMINAL_BPS,
                                                         FD_DATA_BPS_BOARD, 24, other, 48),
                         (3, 120))


class FdcanDataRates(unittest.TestCase):
    """Which data-phase rates the board's FDCAN can run at its 170 MHz clock
    tree (docs/protocol.md "Bus load": 8 Mbit/s, with which the stream would
    take 29.8 %, is not one of them)."""

    def settings(self, bps):
        return {name: busload.fdcan_data_settings(hz, bps)
                for name, hz in FDCAN_KERNEL_HZ.items()}

    def test_5_mbits_from_pclk1(self):
        # hal_can.c: prescaler 1, 34 tq (1 + 25 + 8)
        self.assertIn((1, 34), self.settings(5_000_000)["PCLK1"])

    def test_8_mbits_only_at_3_tq(self):
        # 170 / 8 = 21.25, 85 / 8 = 10.6, 56.7 / 8, 42.5 / 8: no whole
        # number of quanta; only the 24 MHz HSE divides, into 3 tq, the
        # shortest bit DBTP allows (sample point fixed at 2/3 of the bit,
        # resynchronisation in steps of a third of a bit)
        got = {k: v for k, v in self.settings(8_000_000).items() if v}
        self.assertEqual(got, {"HSE": [(1, 3)]})

    def test_every_5_mbits_setting_from_pclk1(self):
        # 170 / 5 = 34 = prescaler x tq: 1 x 34 and 2 x 17; 17 x 2 and 34 x 1
        # are below the 3 tq minimum
        self.assertEqual(busload.fdcan_data_settings(Fraction(170_000_000), 5_000_000),
                         [(1, 34), (2, 17)])



class BoardsOnABus(unittest.TestCase):
    """docs/protocol.md "Boards on a bus": N boards take N times one
    board's bus time; the table there is what boards_table computes."""

    @classmethod
    def setUpClass(cls):
        cls.p = protocol.Protocol()

    def test_table_in_the_docs(self):
        with open(os.path.join(REPO, "docs", "protocol.md")) as f:
            text = f.read()
        begin, end = "<!-- busload-boards begin -->\n", "\n<!-- busload-boards end -->"
        self.assertIn(begin, text)
        doc = text.split(begin, 1)[1].split(end, 1)[0].splitlines()
        self.assertEqual(doc, busload.boards_table(self.p))

    def test_figures(self):
        rows = {(label, bus): busload.load(fr, *busload.BUS_BPS[bus])
                for label, bus, fr in busload.board_configs(self.p)}
        idle = rows[("heartbeat + status only (streams off)", "classic")]
        self.assertAlmostEqual(idle, 11 * 135 / 1e6, places=12)   # 11 frames of 135 bits
        cl1k = [v for (l, b), v in rows.items() if "1000 Hz" in l][0]
        # the classic default: 3 x 1000 frames + heartbeat + status, 135 bits each
        self.assertAlmostEqual(cl1k, 3011 * 135 / 1e6, places=12)
        self.assertGreater(2 * cl1k, busload.LIMITS["classic"])  # two boards do not fit
        lines = busload.boards_table(self.p)
        self.assertEqual(len(lines), 2 + len(rows))
        # 3 x (8 + 8 + 4 bytes) classic frames: 135 + 135 + 95 bits per board
        self.assertAlmostEqual(busload.identify_burst_s(self.p, 8), 8 * 365e-6, places=12)


if __name__ == "__main__":
    unittest.main()
