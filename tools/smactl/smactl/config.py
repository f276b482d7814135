"""smactl config: the board's stored configuration (flash) and profiles."""

import math
import os
import sys

from .board import config_request, param_index, param_request
from .command import board_of
from .common import PROG, UserError
from .param import read_profile


def config_line(proto, node, v):
    slot = v["live_slot"]
    if slot is None or slot == 255 or (isinstance(slot, float) and math.isnan(slot)):
        where = "no stored record (compiled defaults)"
    else:
        where = "slot %d live, sequence %d, layout %d" % (int(slot), int(v["seq"]), int(v["layout"]))
    cal = "yes" if int(v["calibrated"]) else "NO (arming refused until a calibration is saved)"
    line = "node %d: %s; calibrated: %s; last save/load: %s" % (
        node, where, cal, proto.enum_name("cfg_status", v["status"]))
    if int(v["migrated"]):
        line += "; %d keys migrated from another layout" % int(v["migrated"])
    return line


def config_read_all(bus, proto, node, timeout):
    """Every parameter's value on the board, in table order: [(key, value)]."""
    out = []
    for i, r in enumerate(proto.params):
        v = param_request(bus, proto, node, i, "GET", 0.0, timeout)
        out.append((r["key"], float(v["value"])))
    return out


def config_profile(proto, path):
    """A profile's (key, value, text) list, every key and value checked
    against the table (range, whole number) before anything is sent."""
    import struct
    if not os.path.exists(path):
        raise UserError("%s: no such file" % path)
    out = []
    for key, text in read_profile(path):
        try:
            idx = [r["key"] for r in proto.params].index(key)
        except ValueError:
            raise UserError("%s: %s: unknown parameter key (see 'smactl param list')" % (path, key))
        r = proto.params[idx]
        try:
            val = float(text)
        except ValueError:
            raise UserError("%s: %s = %r: not a number" % (path, key, text))
        val = struct.unpack("<f", struct.pack("<f", val))[0]   # the board's float32
        if not math.isfinite(val) or not r["min"] <= val <= r["max"] or (
                r["integer"] and val != int(val)):
            raise UserError("%s: %s = %s: out of range; valid range [%g, %g] %s%s" % (
                path, key, text, r["min"], r["max"], r["unit"],
                " (whole number)" if r["integer"] else ""))
        out.append((key, val, text))
    return out


def f32(x):
    import struct
    return struct.pack("<f", float(x))


def cmd_config(a, proto):
    what, node = a.what, a.node
    if what in ("export", "import", "diff") and len(a.args) != 1:
        raise UserError("config %s needs one FILE" % what)
    if what in ("show", "save", "load") and a.args:
        raise UserError("config %s takes no argument" % what)
    profile = config_profile(proto, a.args[0]) if what in ("import", "diff") else None
    if what == "export":
        from .common import check_output
        check_output(a.args[0], None, "config export")
    b = board_of(a, ["ack", "param_rsp", "config_rsp"])
    bus = b.bus
    try:
        if what == "show":
            print(config_line(proto, node, config_request(bus, proto, node, "INFO", a.timeout)))
            return 0
        if what == "save":
            before = config_request(bus, proto, node, "INFO", a.timeout)
            v = param_request(bus, proto, node, 0, "SAVE", 0.0, a.timeout)
            after = config_request(bus, proto, node, "INFO", a.timeout)
            st = proto.enum_name("cfg_status", after["status"])
            if v["err"] != 0 or st != "OK" or (
                    int(before["calibrated"]) and int(after["seq"]) == int(before["seq"])):
                why = proto.enum_name("prm_err", v["err"]) if v["err"] != 0 else st
                bad = "" if v.get("bad_key", 255) == 255 else " (%s)" % proto.params[v["bad_key"]]["key"]
                sys.stderr.write("%s: save refused: %s%s; the previous configuration stands\n" % (
                    PROG, why, bad))
                sys.stderr.write("%s: %s\n" % (PROG, config_line(proto, node, after)))
                return 1
            print("saved: " + config_line(proto, node, after))
            return 0
        if what == "load":
            v = config_request(bus, proto, node, "LOAD", a.timeout)
            st = proto.enum_name("cfg_status", v["status"])
            if st != "OK":
                sys.stderr.write("%s: load refused: %s; live parameters unchanged\n" % (PROG, st))
                return 1
            print("loaded: " + config_line(proto, node, v))
            return 0
        if what == "export":
            info = config_request(bus, proto, node, "INFO", a.timeout)
            values = config_read_all(bus, proto, node, a.timeout)
            with open(a.args[0], "w") as f:
                f.write("# smadrive configuration profile (smactl config export)\n")
                f.write("# %s\n" % config_line(proto, node, info))
                for key, val in values:
                    f.write("%s = %.9g\n" % (key, val))
            print("exported %d parameters to %s" % (len(values), a.args[0]))
            return 0
        if what == "diff":
            board = dict(config_read_all(bus, proto, node, a.timeout))
            n = 0
            for key, val, text in profile:
                if f32(board[key]) != f32(val):
                    print("%-20s board %.9g  file %s" % (key, board[key], text))
                    n += 1
            print("%d of %d parameters differ" % (n, len(profile)))
            return 1 if n else 0
        if what == "import":
            for key, val, text in profile:
                v = param_request(bus, proto, node, key, "SET", val, a.timeout)
                if v["err"] != 0:
                    r = proto.params[param_index(proto, key)]
                    sys.stderr.write("%s: %s = %s refused: %s (%d); valid range [%g, %g] %s; "
                                     "the keys before it were set, nothing saved\n" % (
                                         PROG, key, text, proto.enum_name("prm_err", v["err"]),
                                         v["err"], r["min"], r["max"], r["unit"]))
                    return 1
            print("imported %d parameters (live, not saved: smactl config save)" % len(profile))
            return 0
        raise UserError("unknown config command %r" % what)
    finally:
        b.close()
