"""smactl monitor: a status table of one board, from a bus or a log."""

import sys

from .log import Source
from .decode import Decoder


def status_line(proto, st):
    if not st:
        return "no heartbeat yet"
    lim = int(st.get("limits", 0))
    names = ["PID_SAT", "RAPID_L", "RAPID_R", "ANTIOVERLOAD", "ANTISLACK", "POS_SAT"]
    flags = ",".join(n for i, n in enumerate(names) if lim & (1 << i)) or "-"
    return "state %-8s mode %-8s fault %-10s limits %-20s uptime %8.2f s  isr %5.1f %%" % (
        proto.enum_name("state", st["state"]), proto.enum_name("mode", st["mode"]),
        proto.enum_name("fault", st["fault"]), flags, st["uptime"], st["isr_load"])


def cmd_monitor(a, proto):
    src = Source(a, proto)
    dec = Decoder(proto, a.node, a.rate, absolute=a.abs_time)
    dec.where = src.where
    shown = ["fm_l_n", "fm_r_n", "f_ref_n", "p_l_w", "p_r_w", "i_l_a", "i_r_a",
             "r_l_ohm", "r_r_ohm", "theta_deg"]
    last_print = None
    live = src.bus is not None and sys.stdout.isatty()
    try:
        for ts, cid, data, _fd in src:
            dec.feed(ts, cid, data)
            t = dec.t_last
            if last_print is None or t - last_print >= a.every:
                last_print = t
                vals = "  ".join("%s %8.4g" % (c, dec.last.get(c, float("nan"))) for c in shown)
                c = dec.counters
                rx = ("rx ok %d refused %d ignored %d  board dropped %d" % (
                    c["rx_ok"], c["rx_refused"], c["rx_ignored"], c["tlm_dropped"])
                      if c else "no status frame yet")
                text = "%12.6f  %s\n            %s  lost %d\n            %s" % (
                    t, status_line(proto, dec.status), vals, dec.lost_total(), rx)
                sys.stdout.write(("\x1b[2J\x1b[H" if live else "") + text + "\n")
                sys.stdout.flush()
    except KeyboardInterrupt:
        pass
    finally:
        src.close()
    src.report()
    if src.log is not None and not dec.seq and not dec.status:
        from .common import UserError
        raise UserError("%s: %s" % (a.candump, dec.absent_message()))
    return 0
