"""Frame sources: a recorded log in any python-can format (read through
can.LogReader, bad lines skipped and counted) or a live python-can bus.
Every source yields (timestamp s, can_id, data bytes, is_fd)."""

import os
import re
import time

from .common import UserError, protocol

# python-can's readers (can.LogReader picks one by the file's extension)
FORMATS = {".log": "candump -l", ".asc": "Vector ASC", ".blf": "Vector BLF",
           ".trc": "PEAK TRC", ".csv": "python-can CSV"}
RECORD_HINT = ("record a log with `candump -l can0` (or `candump -L can0 > run.log`), "
               "or `smactl log --channel can0 --raw run.log`")
MAX_BAD_SHOWN = 10


class _Lines:
    """A text file handed to python-can's readers that knows its line number."""

    def __init__(self, f):
        self.f = f
        self.lineno = 0
        self.line = ""

    def __iter__(self):
        return self

    def __next__(self):
        line = self.f.readline()
        if not line:
            raise StopIteration
        self.lineno += 1
        self.line = line
        return line

    def readline(self, *a):
        try:
            return next(self)
        except StopIteration:
            return ""

    def read(self, *a):
        return self.f.read(*a)

    def write(self, *a):
        raise OSError("read-only")

    def tell(self):
        return self.f.tell()

    def close(self):
        pass


def _sniff(text):
    """What a file that is not the format its name says looks like."""
    t = text.strip()
    if any("\udc80" <= c <= "\udcff" for c in t[:200]) or "\x00" in t[:200]:
        return "a binary file (a BLF log needs the .blf extension)"
    if re.match(r"^\S+\s+[0-9A-Fa-f]{3,8}\s+\[\d+\]", t):
        return "candump's screen format (candump without -l)"
    if t.lower().startswith(("date ", "base ", "begin triggerblock")) or re.match(
            r"^\d+\.\d+\s+(\d+|CANFD)\s+.*\b(Rx|Tx)\b", t):
        return "a Vector ASC log (give it the .asc extension)"
    if t.startswith(";$FILEVERSION") or t.startswith(";"):
        return "a PEAK TRC log (give it the .trc extension)"
    if "," in t:
        return "a CSV file (smactl plot reads smactl's CSV directly)"
    return "not a candump -l log"


class LogSource:
    """The frames of a recorded log. Bad or truncated lines are skipped;
    .bad lists (where, reason) and .report() says how many."""

    def __init__(self, path):
        self.path = path
        self.frames = 0
        self.bad = []            # (where, reason)
        self.other = 0           # error, remote and extended-id frames (not smadrive's)
        self.stopped = None      # why a binary log ended early
        self._lines = None
        self._obj = 0
        if path == "-":
            raise UserError("--candump -: reading a log from stdin is not supported; give a file")
        if not os.path.exists(path):
            raise UserError("%s: no such file" % path)
        if os.path.isdir(path):
            raise UserError("%s: is a folder, not a log" % path)
        name = path[:-3] if path.lower().endswith(".gz") else path
        self.ext = os.path.splitext(name)[1].lower()
        if self.ext not in FORMATS:
            raise UserError("%s: unknown log format %r (python-can reads %s); %s"
                            % (path, self.ext or "no extension",
                               ", ".join("%s %s" % (e, n) for e, n in FORMATS.items()),
                               RECORD_HINT))
        self.size = os.path.getsize(path)

    def where(self):
        if self._lines is not None:
            return "line %d" % self._lines.lineno
        return "frame %d" % self._obj

    def position(self):
        """Bytes read so far (for progress)."""
        try:
            if self._lines is not None:
                return self._lines.f.buffer.tell()
        except (OSError, ValueError, AttributeError):
            pass
        return None

    def _bad(self, reason, text=None):
        self.bad.append((self.where(), reason if text is None else
                         "%s: %r" % (reason, text.strip()[:80])))
        if self.frames == 0 and len(self.bad) >= 20:
            self._not_this_format(self._first_bad_text or text or "")

    def _not_this_format(self, text):
        raise UserError("%s: no frame in the first %d lines: %s; %s"
                        % (self.path, len(self.bad), _sniff(text), RECORD_HINT))

    def _open_text(self):
        import gzip
        if self.path.lower().endswith(".gz"):
            f = gzip.open(self.path, "rt", errors="surrogateescape")
        else:
            f = open(self.path, "r", errors="surrogateescape")
        return f

    def __iter__(self):
        try:
            import can
        except ImportError:
            if self.ext != ".log":
                raise UserError("python-can is missing (apt-get install python3-can)")
            can = None
        if self.ext == ".blf":
            yield from self._binary(can)
        else:
            yield from self._text(can)
        if self.frames == 0 and self.bad:
            self._not_this_format(self._first_bad_text)
        if self.frames == 0:
            raise UserError("%s: no CAN frames in this log" % self.path)

    _first_bad_text = ""

    def _text(self, can):
        f = self._open_text()
        self._lines = lines = _Lines(f)
        reader_cls = can.LogReader.message_readers[self.ext] if can else None
        try:
            while True:
                try:
                    reader = reader_cls(lines) if reader_cls else None
                    for msg in (reader if reader is not None else _plain_candump(lines)):
                        fr = self._frame(msg)
                        if fr is not None:
                            yield fr
                    return
                except (ValueError, IndexError, KeyError, TypeError) as exc:
                    if not self.bad:
                        self._first_bad_text = lines.line
                    self._bad("not a %s line (%s)" % (FORMATS[self.ext], exc), lines.line)
                    if self.ext != ".log":
                        # the other readers parse a header first: they are
                        # not restarted mid-file
                        self.stopped = "%s: stopped at %s" % (self.path, self.where())
                        return
        finally:
            f.close()

    def _binary(self, can):
        try:
            reader = can.BLFReader(self.path)
        except Exception as exc:   # python-can's BLFParseError and struct/zlib errors
            raise UserError("%s: not a BLF log (%s); %s" % (self.path, exc, RECORD_HINT))
        try:
            it = iter(reader)
            while True:
                try:
                    msg = next(it)
                except StopIteration:
                    return
                except Exception as exc:   # a cut or corrupt BLF container
                    self._obj += 1
                    self.bad.append((self.where(), "truncated or corrupt BLF data (%s: %s)"
                                     % (type(exc).__name__, exc)))
                    self.stopped = "%s: BLF data ends after %d frames" % (self.path, self.frames)
                    return
                self._obj += 1
                fr = self._frame(msg)
                if fr is not None:
                    yield fr
        finally:
            reader.stop()

    def _frame(self, msg):
        if msg.is_error_frame or msg.is_remote_frame or msg.is_extended_id:
            self.other += 1
            return None
        data = bytes(msg.data)
        if msg.dlc != len(data) and not msg.is_fd or (self._lines is not None and
                                                      self.ext == ".log" and
                                                      _odd_hex(self._lines.line)):
            if not self.bad:
                self._first_bad_text = self._lines.line if self._lines else ""
            self._bad("truncated frame (%d data bytes of %d)" % (len(data), msg.dlc),
                      self._lines.line if self._lines else None)
            return None
        self.frames += 1
        return msg.timestamp, msg.arbitration_id, data, bool(msg.is_fd)

    def report(self):
        """Lines for stderr: the skipped lines, at most MAX_BAD_SHOWN of them."""
        out = []
        if self.bad:
            out.append("%s: %d bad or truncated %s skipped, %d good frames read"
                       % (self.path, len(self.bad), "lines" if self.ext != ".blf" else "frames",
                          self.frames))
            for where, why in self.bad[:MAX_BAD_SHOWN]:
                out.append("  %s: %s" % (where, why))
            if len(self.bad) > MAX_BAD_SHOWN:
                out.append("  ... %d more" % (len(self.bad) - MAX_BAD_SHOWN))
        if self.stopped:
            out.append(self.stopped)
        return out


def _odd_hex(line):
    """A candump line whose data has an odd number of hex digits (cut)."""
    frame = line.split()[2] if len(line.split()) >= 3 else ""
    data = frame.partition("#")[2]
    if data.startswith("#"):
        data = data[2:]
    if data[:1] in ("R", "r"):
        return False
    return len(data) % 2 == 1


class _Msg:
    __slots__ = ("timestamp", "arbitration_id", "data", "is_fd", "dlc", "is_error_frame",
                 "is_remote_frame", "is_extended_id")


def _plain_candump(lines):
    """candump -l lines without python-can (its reader is used when installed)."""
    for line in lines:
        t = line.split()
        if not t:
            continue
        if len(t) not in (3, 4):
            raise ValueError("expected (TIME) IFACE ID#DATA")
        cid, _, rest = t[2].partition("#")
        m = _Msg()
        m.timestamp = float(t[0].strip("()"))
        m.is_fd = rest.startswith("#")
        if m.is_fd:
            rest = rest[2:]
        m.arbitration_id = int(cid, 16)
        m.data = bytes.fromhex(rest)
        m.dlc = len(m.data)
        m.is_error_frame = m.is_remote_frame = False
        m.is_extended_id = len(cid) > 3
        yield m


def read_candump(path):
    """(timestamp, can_id, data, is_fd) of every good frame of a log."""
    return iter(LogSource(path))


# ------------------------------------------------------------------ live bus

INTERFACES_HELP = ("python-can interface: socketcan (Linux), slcan (serial adapters, "
                   "--channel /dev/ttyACM0 or COM3), pcan (PEAK, --channel PCAN_USBBUS1), "
                   "kvaser (--channel 0), gs_usb (candleLight, --channel 0), virtual "
                   "(in-process, tests) or any other python-can names")


def ip_link_hint(channel, fd):
    """The commands that create a missing SocketCAN interface."""
    if channel and channel.startswith("vcan"):
        return ("create it with:\n  sudo modprobe vcan\n  sudo ip link add dev %s type vcan\n"
                "  sudo ip link set %s%s up" % (channel, channel, " mtu 72" if fd else ""))
    return ("bring it up with:\n  sudo ip link set %s type can bitrate 1000000%s\n"
            "  sudo ip link set %s up\n(or a virtual bus: sudo ip link add dev vcan0 type vcan)"
            % (channel, " dbitrate 5000000 fd on" if fd else "", channel))


def open_bus(interface="socketcan", channel=None, fd=False, bitrate=None, data_bitrate=None,
             filters=None, proto=None, node=1, any_node=False):
    """A python-can bus. filters: message names to receive only (a kernel
    filter, so a slow client on a busy bus still finds its answers), of
    node, or of every node (any_node: smactl scan)."""
    try:
        import can
    except ImportError:
        raise UserError("python-can is missing (apt-get install python3-can)")
    if not channel:
        raise UserError("no CAN channel: give --channel (e.g. --channel can0, or "
                        "--interface slcan --channel COM3)")
    kw = {"interface": interface, "channel": channel}
    if fd:
        kw["fd"] = True
    if bitrate:
        kw["bitrate"] = int(bitrate)
    if data_bitrate:
        kw["data_bitrate"] = int(data_bitrate)
    if interface == "virtual":
        kw["receive_own_messages"] = False
    if filters:
        proto = proto or protocol.Protocol()
        mask = (1 << 11) - 1
        if any_node:
            mask &= ~((1 << proto.node_bits) - 1)   # the function bits only
        kw["can_filters"] = [{"can_id": proto.by_name[n].can_id(node), "can_mask": mask,
                              "extended": False} for n in filters]
    try:
        bus = can.Bus(**kw)
    except Exception as exc:  # python-can raises many types
        msg = "cannot open CAN %s/%s: %s" % (interface, channel, str(exc).splitlines()[0]
                                             if str(exc) else type(exc).__name__)
        if interface == "socketcan":
            missing = not os.path.exists("/sys/class/net/%s" % channel)
            if missing or "No such device" in str(exc) or "Errno 19" in str(exc):
                msg = "CAN interface %s does not exist; %s" % (channel, ip_link_hint(channel, fd))
        raise UserError(msg)
    sock = getattr(bus, "socket", None)
    if sock is not None:
        # A large receive buffer (capped by net.core.rmem_max unless root)
        # lets a client that is briefly descheduled catch up without loss.
        import socket
        for opt in (getattr(socket, "SO_RCVBUFFORCE", 33), socket.SO_RCVBUF):
            try:
                sock.setsockopt(socket.SOL_SOCKET, opt, 8 << 20)
                break
            except OSError:
                continue
    return bus


def bus_frames(bus, duration, raw=None):
    """Frames of a live bus for `duration` seconds (None: until Ctrl-C);
    raw: a file object that gets every frame as a candump -l line."""
    end = None if duration is None else time.monotonic() + duration
    while end is None or time.monotonic() < end:
        msg = bus.recv(timeout=0.05)
        if msg is None:
            continue
        if msg.is_extended_id or msg.is_error_frame or msg.is_remote_frame:
            continue
        data = bytes(msg.data)
        if raw is not None:
            raw.write(candump_line(msg.timestamp, msg.arbitration_id, data, msg.is_fd))
        yield msg.timestamp, msg.arbitration_id, data, bool(msg.is_fd)


def candump_line(ts, cid, data, fd):
    return "(%.6f) can0 %03X#%s%s\n" % (ts, cid, "#1" if fd else "", data.hex().upper())
