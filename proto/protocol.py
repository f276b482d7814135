"""Load proto/protocol.yaml into plain objects; encode and decode frames.

The generator (gen_proto.py) and smactl both use this module, so the
definition in protocol.yaml is the only place a layout is written down.
Runs on Debian's /usr/bin/python3 with python3-yaml.
"""

import math
import os
import re
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_PATH = os.path.join(HERE, "protocol.yaml")
REPO = os.path.abspath(os.path.join(HERE, ".."))
PARAMS_H = os.path.join(REPO, "firmware", "core", "ctl_params.h")


class ProtocolError(Exception):
    """The definition is inconsistent (overlap, overflow, bad name...)."""


class DecodeError(Exception):
    """A frame does not match the definition; .err is a proto_err name."""

    def __init__(self, err, msg):
        Exception.__init__(self, msg)
        self.err = err


def _scale(v):
    if v is None:
        return 1.0
    if isinstance(v, str):
        m = re.fullmatch(r"\s*2\^(-?\d+)\s*", v)
        if not m:
            raise ProtocolError("scale %r: expected a number or 2^N" % v)
        return math.ldexp(1.0, int(m.group(1)))
    return float(v)


class Signal:
    def __init__(self, d, start, enums, suffix="", sample=None):
        self.base = d["name"]
        self.name = d["name"] + suffix
        self.sample = sample          # index within a batch, or None
        self.is_float = bool(d.get("float", False))
        self.bits = 32 if self.is_float else int(d["bits"])
        self.signed = bool(d.get("signed", False))
        self.scale = 1.0 if self.is_float else _scale(d.get("scale"))
        self.scale_text = str(d.get("scale", 1))
        self.unit = d.get("unit", "")
        self.enum = d.get("enum")
        self.enum_values = enums[self.enum] if self.enum else None
        self.none = d.get("none")
        self.doc = d.get("doc", "")
        self.start = start
        if not self.is_float:
            if self.signed:
                self.raw_min = -(1 << (self.bits - 1))
                self.raw_max = (1 << (self.bits - 1)) - 1
            else:
                self.raw_min, self.raw_max = 0, (1 << self.bits) - 1
        # command limits (physical), checked on unpack
        self.min = d.get("min")
        self.max = d.get("max")
        if self.enum and self.enum not in enums:
            raise ProtocolError("%s: unknown enum %s" % (self.name, self.enum))

    def phys_min(self):
        if self.min is not None:
            return float(self.min)
        if self.is_float:
            return -3.4e38
        return self.raw_min * self.scale

    def phys_max(self):
        if self.max is not None:
            return float(self.max)
        if self.is_float:
            return 3.4e38
        return self.raw_max * self.scale


class Message:
    def __init__(self, d, enums, node_bits):
        self.name = d["name"]
        self.func = int(d["func"])
        self.dir = d["dir"]
        self.dlc = int(d["dlc"])
        self.fd = bool(d.get("fd", False))
        self.broadcast = bool(d.get("broadcast", False))
        self.rate_hz = d.get("rate_hz")
        self.doc = d.get("doc", "")
        self.node_bits = node_bits
        self.header = []
        pos = 0
        for s in d.get("signals", []):
            start = int(s.get("start", pos))
            sig = Signal(s, start, enums)
            self.header.append(sig)
            pos = start + sig.bits
        self.samples = []          # list of lists of Signal
        self.sample_defs = []
        smp = d.get("samples")
        if smp:
            count = int(smp["count"])
            base = int(smp.get("start", pos))
            stride = int(smp["stride"])
            self.sample_defs = smp["signals"]
            for k in range(count):
                p = base + k * stride
                row = []
                for s in smp["signals"]:
                    sig = Signal(s, p, enums, "_%d" % k, k)
                    row.append(sig)
                    p += sig.bits
                if p - (base + k * stride) > stride:
                    raise ProtocolError("%s: sample %d is %d bits > stride %d"
                                        % (self.name, k, p - base - k * stride, stride))
                self.samples.append(row)
        self.signals = self.header + [s for row in self.samples for s in row]
        self._check()

    def _check(self):
        if self.dlc not in (0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64):
            raise ProtocolError("%s: dlc %d is not a CAN length" % (self.name, self.dlc))
        if self.dlc > 8 and not self.fd:
            raise ProtocolError("%s: %d bytes needs fd: true" % (self.name, self.dlc))
        used = [None] * (self.dlc * 8)
        for s in self.signals:
            for b in range(s.start, s.start + s.bits):
                if b >= len(used):
                    raise ProtocolError("%s.%s: bit %d beyond %d bytes"
                                        % (self.name, s.name, b, self.dlc))
                if used[b] is not None:
                    raise ProtocolError("%s.%s overlaps %s" % (self.name, s.name, used[b]))
                used[b] = s.name
        if self.func < 0 or self.func >= (1 << (11 - self.node_bits)):
            raise ProtocolError("%s: func %d out of range" % (self.name, self.func))

    def can_id(self, node):
        if self.broadcast:
            return 0
        return (self.func << self.node_bits) | node


class Protocol:
    def __init__(self, path=DEFAULT_PATH):
        import yaml
        with open(path) as f:
            d = yaml.safe_load(f)
        self.path = path
        self.version = int(d["version"])
        self.node_bits = int(d["node_bits"])
        self.broadcast_id = int(d["broadcast_id"])
        self.enums = {k: dict(v) for k, v in d["enums"].items()}
        for en, vals in self.enums.items():
            for k in vals:
                if not isinstance(k, str):   # YAML 1.1: OFF, NO... are booleans
                    raise ProtocolError("enum %s: name %r must be quoted" % (en, k))
        self.messages = [Message(m, self.enums, self.node_bits) for m in d["messages"]]
        self.by_name = {m.name: m for m in self.messages}
        self.by_func = {}
        for m in self.messages:
            if m.func in self.by_func:
                raise ProtocolError("func 0x%02x used twice" % m.func)
            self.by_func[m.func] = m
        self.params = load_param_table()

    def node_of(self, can_id):
        return can_id & ((1 << self.node_bits) - 1)

    def message_of(self, can_id):
        """The message for a received id, or None (unknown id)."""
        if can_id == self.broadcast_id:
            return self.by_name.get("bcast")
        func = can_id >> self.node_bits
        m = self.by_func.get(func)
        if m is None or m.broadcast:
            return None
        return m

    # ---------------------------------------------------------------- frames
    def encode(self, name, values, node=1):
        """(can_id, bytes) for physical values (dict name -> value; enum
        signals accept names). Raises ValueError if a value does not fit."""
        m = self.by_name[name]
        v = 0
        for s in m.signals:
            x = values.get(s.name, 0)
            if s.enum and isinstance(x, str):
                x = s.enum_values[x]
            if s.is_float:
                raw = struct.unpack("<I", struct.pack("<f", float(x)))[0]
            else:
                if s.none is not None and (x is None or (isinstance(x, float) and math.isnan(x))):
                    raw = int(s.none)
                else:
                    raw = int(round(float(x) / s.scale))
                if raw < s.raw_min or raw > s.raw_max:
                    raise ValueError("%s.%s = %r does not fit" % (name, s.name, x))
                raw &= (1 << s.bits) - 1
            v |= raw << s.start
        return m.can_id(node), v.to_bytes(m.dlc, "little")

    def decode(self, can_id, data, check=False):
        """(message, dict name -> physical value). Enum signals decode to
        their integer; none sentinels to NaN. With check=True, apply the
        board's checks (DLC, enum, range) and raise DecodeError."""
        m = self.message_of(can_id)
        if m is None:
            raise DecodeError("UNKNOWN_ID", "unknown id 0x%03x" % can_id)
        if len(data) != m.dlc:
            raise DecodeError("DLC", "%s: %d bytes, expected %d" % (m.name, len(data), m.dlc))
        v = int.from_bytes(bytes(data), "little")
        out = {}
        for s in m.signals:
            raw = (v >> s.start) & ((1 << s.bits) - 1)
            if s.is_float:
                x = struct.unpack("<f", struct.pack("<I", raw))[0]
            else:
                if s.signed and raw & (1 << (s.bits - 1)):
                    raw -= 1 << s.bits
                if s.none is not None and raw == s.none:
                    x = float("nan")
                elif s.enum:
                    x = raw
                    if check and raw not in s.enum_values.values():
                        raise DecodeError("ENUM", "%s.%s = %d: not a %s"
                                          % (m.name, s.name, raw, s.enum))
                else:
                    x = raw * s.scale if s.scale != 1.0 else raw
                    if check and s.min is not None and not (s.min <= x <= s.max):
                        raise DecodeError("RANGE", "%s.%s = %g outside [%g, %g]"
                                          % (m.name, s.name, x, s.min, s.max))
            out[s.name] = x
        return m, out

    def enum_name(self, enum, value):
        for k, v in self.enums[enum].items():
            if v == value:
                return k
        return str(value)


def key_hash16(key):
    """param_req's key_hash: FNV-1a (32-bit) of the key name, xor-folded to
    16 bits (firmware/service/svc_stream.c svc_key_hash16)."""
    h = 2166136261
    for c in key.encode():
        h = ((h ^ c) * 16777619) & 0xFFFFFFFF
    return (h >> 16) ^ (h & 0xFFFF)


def load_param_table(path=PARAMS_H):
    """The ctl_params table (key, unit, default, min, max, integer), in
    order: a key's index is its number on the bus."""
    rows = []
    if not os.path.exists(path):
        return rows
    with open(path) as f:
        text = f.read()
    pat = re.compile(r'X\(\s*(\w+)\s*,\s*"([^"]+)"\s*,\s*"([^"]*)"\s*,\s*([-+0-9.eE]+)f?\s*,'
                     r'\s*([-+0-9.eE]+)f?\s*,\s*([-+0-9.eE]+)f?\s*,\s*([01])\s*,')
    for m in pat.finditer(text):
        rows.append({"id": m.group(1), "key": m.group(2), "unit": m.group(3),
                     "def": float(m.group(4)), "min": float(m.group(5)),
                     "max": float(m.group(6)), "integer": m.group(7) == "1"})
    return rows
