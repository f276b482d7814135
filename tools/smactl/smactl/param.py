"""smactl param: the board's live parameters (firmware/core/ctl_params.h;
a key's index is its number on the bus)."""

import math
import os
import sys

from .board import param_index, param_request
from .command import board_of
from .common import PROG, UserError, protocol


def cmd_param(a, proto):
    if a.what == "list" and a.channel is None:
        for r in proto.params:
            print("%3d %-20s %12g  %-10s [%g, %g]%s" % (
                proto.params.index(r), r["key"], r["def"], r["unit"], r["min"], r["max"],
                " int" if r["integer"] else ""))
        return 0
    if a.what in ("get", "save", "load") and len(a.args) != 1 or a.what == "set" and len(a.args) != 2:
        raise UserError("param %s: usage: smactl param %s" % (a.what, {"get": "get KEY", "set": "set KEY VALUE",
                        "save": "save FILE", "load": "load FILE"}[a.what]))
    if a.what == "load" and not os.path.exists(a.args[0]):
        raise UserError("%s: no such file" % a.args[0])
    b = board_of(a, ["ack", "param_rsp"])
    bus = b.bus
    try:
        if a.what in ("list", "save"):
            lines = []
            for i, r in enumerate(proto.params):
                v = param_request(bus, proto, a.node, i, "GET", 0.0, a.timeout)
                lines.append("%s = %.9g" % (r["key"], v["value"]))
            if a.what == "list":
                print("\n".join(lines))
            else:
                from .common import check_output
                check_output(a.args[0], None, "param save")
                with open(a.args[0], "w") as f:
                    f.write("# smadrive parameter profile (smactl param save)\n")
                    f.write("\n".join(lines) + "\n")
            return 0
        if a.what == "get":
            v = param_request(bus, proto, a.node, a.args[0], "GET", 0.0, a.timeout)
            print("%s = %.9g" % (a.args[0], v["value"]))
            return 0
        if a.what in ("set", "load"):
            if a.what == "set":
                pairs = [(a.args[0], a.args[1])]
            else:
                pairs = read_profile(a.args[0])
            for key, text in pairs:
                try:
                    val = float(text)
                except ValueError:
                    raise UserError("%s = %r: not a number" % (key, text))
                v = param_request(bus, proto, a.node, key, "SET", val, a.timeout)
                if v["err"] != 0:
                    r = proto.params[param_index(proto, key)]
                    blamed = int(v.get("bad_key", 255))
                    other = ""
                    if blamed < len(proto.params) and proto.params[blamed]["key"] != key:
                        # The set as a whole fails: the board names the key
                        # that no longer fits (e.g. filter.wc for a rate).
                        # Its value is a courtesy: no answer still leaves
                        # the refusal itself to report.
                        try:
                            bv = "%.9g" % param_request(bus, proto, a.node, blamed, "GET", 0.0,
                                                        a.timeout)["value"]
                        except UserError:
                            bv = "?"
                        other = "; the set would make %s = %s invalid" % (
                            proto.params[blamed]["key"], bv)
                    sys.stderr.write("%s: %s = %s refused: %s (%d); valid range [%g, %g] %s%s\n" % (
                        PROG, key, text, proto.enum_name("prm_err", v["err"]), v["err"],
                        r["min"], r["max"], r["unit"], other))
                    return 1
                print("%s = %.9g" % (key, v["value"]))
                if key in ("ctl.rate_hz", "can.node"):
                    # Boot-time values (docs/protocol.md): stored, not live;
                    # the board answers at its boot node until the reset.
                    print("%s: note: %s takes effect at the next boot "
                          "(config save, then reset the board)" % (PROG, key))
            return 0
        raise UserError("unknown param command %r" % a.what)
    finally:
        b.close()


def read_profile(path):
    pairs = []
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            k, sep, v = line.partition("=")
            if not sep:
                raise UserError("%s:%d: expected key = value" % (path, lineno))
            pairs.append((k.strip(), v.strip()))
    return pairs
