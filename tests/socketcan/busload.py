"""Bus time of CAN frames with worst-case bit stuffing, and the bus load of
the smadrive telemetry streams (docs/protocol.md "Streams").

Classic CAN (ISO 11898-1, base format, 11-bit id): the frame has g = 34
bits that are subject to stuffing besides the 8 s data bits (SOF 1, id 11,
RTR 1, IDE 1, r0 1, DLC 4, CRC 15), then 13 bits that are not (CRC
delimiter 1, ACK 2, EOF 7, interframe space 3). One stuff bit follows every
five equal bits, and a stuff bit starts the next run, so a stuffed region of
L bits holds at most floor((L - 1) / 4) of them. Frame:
    C = g + 8 s + 13 + floor((g + 8 s - 1) / 4)     bits
which is 55 + 10 s for 11-bit ids (Davis, Burns, Bril, Lukkien,
"Controller Area Network (CAN) schedulability analysis: refuted, revisited
and revised", Real-Time Systems 35(3), 2007, eq. 3): 135 bits for 8 bytes.

CAN FD (ISO 11898-1:2015, FD base format, 11-bit id, bit-rate switch):
    nominal phase: SOF 1, id 11, RRS 1, IDE 1, FDF 1, res 1, BRS 1 = 17
    data phase:    ESI 1, DLC 4, data 8 s, stuff count 4 (3 Gray + parity),
                   CRC 17 (s <= 16) or 21, fixed stuff bits 6 or 7 (one
                   before the stuff count, one after every 4 bits),
    nominal phase: CRC delimiter 1, ACK 2, EOF 7, interframe space 3 = 13.
Dynamic stuffing covers SOF .. the end of the data field: at most
floor((L - 1) / 4) bits in its L bits, of which floor((17 - 1) / 4) = 4 can
fall in the nominal-rate part (counted there: the slower phase, so the
bound stays an upper bound). The BRS bit and the CRC delimiter, which
switch the rate at their sample points, are counted whole at the nominal
rate (upper bound again).
"""

CLASSIC_G_STD = 34          # stuffed bits besides data, 11-bit id
CLASSIC_TAIL = 13           # CRC delimiter, ACK slot + delimiter, EOF, IFS
FD_DLC_LENGTHS = (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64)
FD_ARB_BITS = 17            # SOF, id, RRS, IDE, FDF, res, BRS
FD_TAIL_BITS = 13           # CRC delimiter, ACK 2, EOF 7, IFS 3


def max_stuff_bits(length):
    """Most stuff bits a stuffed region of `length` bits can need."""
    return (length - 1) // 4 if length > 0 else 0


def classic_frame_bits(n_bytes, worst_stuff=True):
    """Bits on the bus of a classic base-format data frame with n bytes."""
    if not 0 <= n_bytes <= 8:
        raise ValueError("classic CAN carries 0..8 bytes, not %r" % (n_bytes,))
    stuffed = CLASSIC_G_STD + 8 * n_bytes
    return stuffed + CLASSIC_TAIL + (max_stuff_bits(stuffed) if worst_stuff else 0)


def fd_frame_bits(n_bytes, worst_stuff=True):
    """(nominal-rate bits, data-rate bits) of a CAN FD base-format frame with
    bit-rate switch carrying n bytes."""
    if n_bytes not in FD_DLC_LENGTHS:
        raise ValueError("CAN FD carries one of %s bytes, not %r" % (FD_DLC_LENGTHS, n_bytes))
    ctrl_data = 1 + 4 + 8 * n_bytes                 # ESI, DLC, data
    crc = 17 if n_bytes <= 16 else 21
    fixed = 6 if n_bytes <= 16 else 7
    dyn_total = max_stuff_bits(FD_ARB_BITS + ctrl_data) if worst_stuff else 0
    dyn_nominal = min(dyn_total, max_stuff_bits(FD_ARB_BITS))
    nominal = FD_ARB_BITS + dyn_nominal + FD_TAIL_BITS
    data = ctrl_data + (dyn_total - dyn_nominal) + 4 + crc + fixed
    return nominal, data


def fd_frame_time_s(n_bytes, nominal_bps, data_bps, worst_stuff=True):
    nom, dat = fd_frame_bits(n_bytes, worst_stuff)
    return nom / float(nominal_bps) + dat / float(data_bps)


def classic_frame_time_s(n_bytes, bps, worst_stuff=True):
    return classic_frame_bits(n_bytes, worst_stuff) / float(bps)


def load(frames, nominal_bps, data_bps=None, worst_stuff=True):
    """Fraction of bus time used by `frames`: iterable of
    (frames per second, payload bytes, is_fd)."""
    t = 0.0
    for rate, n, fd in frames:
        if fd:
            t += rate * fd_frame_time_s(n, nominal_bps, data_bps, worst_stuff)
        else:
            t += rate * classic_frame_time_s(n, nominal_bps, worst_stuff)
    return t


def stream_frames(proto, canfd, rate_hz=5000.0, classic_div=5):
    """Frames per second of the default streams (svc_stream.c's dividers):
    heartbeat at 10 Hz, and either tlm_fd every tick (2 ticks per frame) or
    the three classic frames every classic_div ticks."""
    hb = proto.by_name["heartbeat"]
    out = [(float(hb.rate_hz), hb.dlc, False)]
    if canfd:
        m = proto.by_name["tlm_fd"]
        out.append((rate_hz / len(m.samples), m.dlc, True))
    else:
        for name in ("tlm_force", "tlm_power", "tlm_pos"):
            m = proto.by_name[name]
            out.append((rate_hz / classic_div, m.dlc, False))
    return out


# Parts of a keyframe (replay_blob, 60 bytes each): its 20-byte header,
# ctl_core_t 304, ctl_params_t 224 and ctl_cmd_t 16 bytes = 564 bytes, 10
# parts; tests/host_sim/test_replay.c asserts the count the C build makes.
RAW_KEY_PARTS = 10


def raw_stream_frames(proto, rate_hz=5000.0, key_hz=1.0, cmd_hz=10.0):
    """Frames per second of the replay stream (firmware/service/svc_rawtx.h):
    heartbeat and status, tlm_raw every tick (3 ticks per frame), a keyframe
    of RAW_KEY_PARTS parts key_hz times a second and a replay_cmd per
    command change (cmd_hz: a budget for mode changes, arming, clearing;
    keepalives and setpoints ride in the samples). A new parameter set (5
    parts) is a one-off per change, not a rate."""
    hb, st = proto.by_name["heartbeat"], proto.by_name["status"]
    raw, blob, cmd = (proto.by_name[n] for n in ("tlm_raw", "replay_blob", "replay_cmd"))
    return [(float(hb.rate_hz), hb.dlc, False), (float(st.rate_hz), st.dlc, False),
            (rate_hz / len(raw.samples), raw.dlc, True),
            (key_hz * RAW_KEY_PARTS, blob.dlc, True),
            (cmd_hz, cmd.dlc, True)]


# Boards on one bus (docs/protocol.md "Boards on a bus"): each board sends
# its own streams with its own ids, so N boards take N times one board's
# bus time. Limits as in "Bus load": 60 % of a classic bus, 30 % of FD.
BOARD_COUNTS = (1, 2, 3, 4, 8)
LIMITS = {"classic": 0.60, "fd": 0.30}
BUS_BPS = {"classic": (1e6, None), "fd": (1e6, 5e6)}   # the board's bit rates


def board_configs(proto, rate_hz=5000.0):
    """(label, bus, frames of one board per second) for each stream rate a
    board runs: heartbeat 10 Hz and status 1 Hz in every one."""
    hb, st = proto.by_name["heartbeat"], proto.by_name["status"]
    base = [(float(hb.rate_hz), hb.dlc, False), (float(st.rate_hz), st.dlc, False)]
    out = [("heartbeat + status only (streams off)", "classic", base)]
    force = proto.by_name["tlm_force"]
    out.append(("tlm_force alone at 100 Hz (div 50)", "classic",
                base + [(rate_hz / 50, force.dlc, False)]))
    for div in (50, 10, 5):
        cl = [(rate_hz / div, proto.by_name[n].dlc, False)
              for n in ("tlm_force", "tlm_power", "tlm_pos")]
        out.append(("tlm_force + tlm_power + tlm_pos at %g Hz (div %d%s)" % (
            rate_hz / div, div, ", the classic default" if div == 5 else ""), "classic",
                    base + cl))
    out.append(("heartbeat + status only (streams off)", "fd", base))
    fdm = proto.by_name["tlm_fd"]
    for div in (10, 1):
        out.append(("TLM_FD at %g Hz (div %d%s)" % (rate_hz / div, div,
                                                    ", the FD default" if div == 1 else ""),
                    "fd", base + [(rate_hz / div / len(fdm.samples), fdm.dlc, True)]))
    out.append(("TLM_RAW, the replay stream (keyframe 1 Hz, 10 command changes/s)", "fd",
                raw_stream_frames(proto, rate_hz)))
    return out


def boards_table(proto, rate_hz=5000.0):
    """docs/protocol.md's table of N boards at each stream rate (markdown
    lines): the load of N boards, a cell over the bus's limit marked, and
    how many boards fit within it (at most 32, the node ids)."""
    lines = ["| each board streams | bus | %s | boards within the limit |" % " | ".join(
        "%d board%s" % (n, "s" if n > 1 else "") for n in BOARD_COUNTS),
        "|---|---|%s---|" % ("---|" * len(BOARD_COUNTS))]
    for label, bus, frames in board_configs(proto, rate_hz):
        one = load(frames, *BUS_BPS[bus])
        lim = LIMITS[bus]
        cells = []
        for n in BOARD_COUNTS:
            x = n * one
            cells.append("%.2f %%%s" % (100.0 * x, " (over)" if x > lim else ""))
        fit = min(int(lim / one + 1e-12), 1 << proto.node_bits)
        lines.append("| %s | %s | %s | %d |" % (
            label, "classic 1 Mbit/s" if bus == "classic" else "FD 1/5 Mbit/s",
            " | ".join(cells), fit))
    return lines


def identify_burst_s(proto, n_boards, bps=1e6):
    """Bus time of the answer of n boards to a broadcast IDENTIFY: three
    classic frames each (identify, uid_lo, uid_hi)."""
    per = sum(classic_frame_time_s(proto.by_name[m].dlc, bps)
              for m in ("identify", "uid_lo", "uid_hi"))
    return n_boards * per


def fd_sample_capacity_bits(limit, tick_hz, nominal_bps, data_bps, header_bits,
                            other_load=0.0, n_bytes=64):
    """The most bits per tick's sample a stream of n-byte CAN FD frames can
    carry within `limit` of the bus, next to `other_load` already taken,
    when each frame holds a header and a whole number k of ticks:
    k >= tick_hz * frame time / (limit - other_load), sample <= (8 n -
    header) / k. Returns (k, bits per sample)."""
    room = limit - other_load
    if room <= 0.0:
        raise ValueError("no bus time left: limit %r, other load %r" % (limit, other_load))
    per_tick = tick_hz * fd_frame_time_s(n_bytes, nominal_bps, data_bps)
    k = int(per_tick / room)
    if k * room < per_tick:
        k += 1
    return k, (8 * n_bytes - header_bits) // k


# FDCAN data bit timing (RM0440 44.4.3, FDCAN_DBTP): prescaler DBRP 1..32,
# bit = 1 sync + DTSEG1 1..32 + DTSEG2 1..16 time quanta, i.e. 3..49 tq.
FDCAN_DBRP_MAX = 32
FDCAN_DATA_TQ_MIN = 3
FDCAN_DATA_TQ_MAX = 49


def fdcan_data_settings(kernel_hz, data_bps):
    """Every (prescaler, tq per bit) that gives exactly data_bps from an FDCAN
    kernel clock of kernel_hz (integer Hz): the bit rate must be kernel /
    (prescaler x tq) with no remainder."""
    out = []
    for brp in range(1, FDCAN_DBRP_MAX + 1):
        for tq in range(FDCAN_DATA_TQ_MIN, FDCAN_DATA_TQ_MAX + 1):
            if brp * tq * data_bps == kernel_hz:
                out.append((brp, tq))
    return out
