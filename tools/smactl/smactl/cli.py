"""smactl's command line: one parser, each subcommand's help with examples."""

import argparse
import sys

from .board import Refused
from .command import VERBS
from .common import PROG, VERSION, UserError, protocol
from .frames import INTERFACES_HELP

EXAMPLES = {
    "monitor": """examples:
  smactl monitor --channel can0 --fd            live status table of node 1
  smactl monitor --candump run.log --node 5     the same from a recorded log
""",
    "log": """examples:
  smactl log --channel can0 --fd --duration 10 -o run.csv
  smactl log --channel can0 --fd -o run.csv --raw run.log   (also keep the frames)
  smactl log --candump candump-2026-01-01.log -o run.csv    (a candump -l log)
  smactl log --candump run.asc -o run.csv                   (ASC, BLF, TRC, CSV logs too)
  smactl log --candump run.log --abs-time -o run.csv        (t_s in epoch seconds)
  smactl log --candump raw.log --replay -o every_tick.csv   (the replay stream)
t_s counts from the log's or bus's first frame (--abs-time: the timestamps
themselves). Bad lines are skipped and reported with their line numbers.
""",
    "plot": """examples:
  smactl plot run.csv -o run.png
  smactl plot --candump run.log --node 5 -o run.pdf --tmin 2 --tmax 8
  smactl plot --channel can0 --fd --duration 5 -o live.svg
Output: .png, .pdf or .svg. Long runs are drawn as min/max envelopes
(spikes stay visible) in bounded memory.
""",
    "scope": """examples:
  smactl scope --channel can0 --fd                      the thesis's panels, live
  smactl scope --candump run.log --node 5               a log replayed at its own pace
  smactl scope --candump run.log --signals fm_l_n,fm_r_n,f_ref_n --window 5
  smactl scope --candump run.log --speed 4 --duration 3 --screenshot s.png
presets: %s
""",
    "cmd": """verbs:
%s
examples:
  smactl cmd --channel can0 mode single
  smactl cmd --channel can0 arm
  smactl cmd --channel can0 setpoint 1.5
  smactl cmd --channel can0 waveform "step 1 0.5 2; sine 0.5 1 4" --repeat 3
  smactl cmd --channel can0 rate TLM_FD 1
  smactl cmd --channel can0 --broadcast estop
""",
    "capture": """examples:
  smactl capture --channel can0 -o cap.csv --signals fm_l,fm_r --plot cap.png
  smactl capture --channel can0 -o cap.csv --trigger rising:fm_l:2.5 --pre 20
triggers: immediate | fault | rising:SIGNAL:LEVEL | falling:SIGNAL:LEVEL
""",
    "param": """examples:
  smactl param list                              the table (no bus: defaults, ranges)
  smactl param --channel can0 list               the board's live values
  smactl param --channel can0 get force.kp
  smactl param --channel can0 set force.kp 70
  smactl param --channel can0 save profile.txt   (load profile.txt sets them back)
""",
    "config": """examples:
  smactl config --channel can0 show
  smactl config --channel can0 save              store the live parameters in flash
  smactl config --channel can0 export board1.txt
  smactl config --channel can0 diff board1.txt
  smactl config --channel can0 import board1.txt
""",
    "scan": """examples:
  smactl scan --channel can0                 every board on can0: node, version, serial
  smactl scan --channel can0 --listen 3      listen longer (boards still booting)
  smactl scan --interface slcan --channel COM3 --bitrate 1000000
Each board's heartbeat gives node, state and fault; a broadcast IDENTIFY
gets every board's version, build id and serial number (the MCU's 96-bit
unique ID). Exit status 1 when no board is found.
""",
    "sysid": """examples:
  smactl sysid --candump fig4.12.log --scn host_sim/scenarios/fig4.12.scn -o out/sysid
  smactl sysid run.csv --freqs 0.05,0.1,0.2,0.5,1
  smactl sysid --channel can0 --fd --mean 0.5 -o out/board1
Prints K in N/W and T in s, then 95 %% intervals and a PID starting point.
""",
}

BUS_EPILOG = """
Buses: --interface is handed to python-can: socketcan on Linux (can0, vcan0);
on Windows or macOS an adapter's own interface: slcan --channel COM3 (or
/dev/tty.usbmodem1), pcan --channel PCAN_USBBUS1, kvaser --channel 0,
gs_usb --channel 0, with --bitrate 1000000 (and --data-bitrate 5000000 --fd).
"""


class Parser(argparse.ArgumentParser):
    def error(self, message):
        """A usage mistake: one line, exit 2."""
        sys.stderr.write("%s: error: %s (see %s --help)\n" % (self.prog, message, self.prog))
        sys.exit(2)


def parse_args(argv):
    from . import scope, sysid
    ap = Parser(prog=PROG, description="smadrive CAN tool: monitor, log, plot and drive "
                "smadrive boards on a CAN bus (docs/smactl_api.md, docs/protocol.md)",
                formatter_class=argparse.RawDescriptionHelpFormatter,
                epilog="run 'smactl COMMAND --help' for a command's options and examples")
    ap.add_argument("--version", action="version", version="%s %s (protocol %s)" % (
        PROG, VERSION, protocol.DEFAULT_PATH))
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND",
                            parser_class=Parser)

    def bus_opts(p):
        p.add_argument("--interface", default="socketcan", help=INTERFACES_HELP)
        p.add_argument("--channel", help="e.g. can0, vcan0, COM3, PCAN_USBBUS1")
        p.add_argument("--fd", action="store_true", help="CAN FD bus")
        p.add_argument("--bitrate", type=int, help="nominal bit rate (adapters that set it)")
        p.add_argument("--data-bitrate", type=int, help="CAN FD data bit rate")
        p.add_argument("--node", type=int, default=1, help="board node id 0..31 (default 1)")
        p.add_argument("--protocol", default=protocol.DEFAULT_PATH, help=argparse.SUPPRESS)

    def src_opts(p):
        bus_opts(p)
        p.add_argument("--candump", metavar="LOG", help="read frames from a log (candump -l "
                       ".log, .asc, .blf, .trc, .csv) instead of a bus")
        p.add_argument("--duration", type=float, help="stop a live capture after S seconds")
        p.add_argument("--rate", type=float, default=5000.0, help="control rate, Hz")
        p.add_argument("--abs-time", action="store_true", help="t_s = the frames' own "
                       "timestamps (epoch on a live bus) instead of seconds from the first")
        p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")

    def add(name, helptext, epilog):
        return sub.add_parser(name, help=helptext, description=helptext, epilog=epilog + BUS_EPILOG,
                              formatter_class=argparse.RawDescriptionHelpFormatter)

    p = add("monitor", "a live status table of one board", EXAMPLES["monitor"])
    src_opts(p)
    p.add_argument("--every", type=float, default=0.5, help="seconds between table updates")
    p = add("log", "telemetry -> CSV (units in the column names)", EXAMPLES["log"])
    src_opts(p)
    p.add_argument("-o", "--output", required=True, help="CSV to write (- for stdout)")
    p.add_argument("--raw", metavar="LOG", help="live bus: also write every frame as a "
                   "candump -l log")
    p.add_argument("--replay", action="store_true",
                   help="the replay stream (stream_rate TLM_RAW 1): rerun the board's core "
                        "with sma_sim replay, every signal of every tick")
    p.add_argument("--sim", help="sma_sim for --replay (default: $SMA_SIM, PATH, this tree's build)")
    p = add("plot", "the thesis's stacked panels of a run (PNG, PDF or SVG)", EXAMPLES["plot"])
    src_opts(p)
    p.add_argument("csv", nargs="?", help="a CSV written by smactl log or sma_sim")
    p.add_argument("-o", "--output", dest="plot_output", required=True,
                   help="figure to write: .png, .pdf or .svg")
    p.add_argument("--title")
    p.add_argument("--postfilter", action="store_true", help="thesis 5.1.3's zero-phase "
                   "low-pass on the measured forces (holds the whole run in memory)")
    p.add_argument("--tmin", type=float, help="start of the time window, s")
    p.add_argument("--tmax", type=float, help="end of the time window, s")
    p = add("scope", "live plots of chosen signals from a bus or a replayed log",
            EXAMPLES["scope"] % ", ".join(scope.PRESETS))
    src_opts(p)
    scope.add_options(p)
    verbs = "\n".join("  %-10s %s" % (k, v) for k, v in VERBS.items())
    p = add("cmd", "one request to a board (waits for its ACK)", EXAMPLES["cmd"] % verbs)
    bus_opts(p)
    # validated by command.run (one line naming the verbs), completed from
    # VERBS by argcomplete
    p.add_argument("what", metavar="VERB", help="one of: " + ", ".join(VERBS)).completer = \
        lambda **_: list(VERBS)
    p.add_argument("args", nargs="*", metavar="ARG")
    p.add_argument("--seg", type=int, default=None,
                   help="waveform: send one raw segment K instead of a whole program")
    p.add_argument("--repeat", type=int, default=0, help="waveform: repetitions, 0 = forever")
    p.add_argument("--file", help="waveform: read the program from FILE")
    p.add_argument("--broadcast", action="store_true", help="id 0x000: every board")
    p.add_argument("--no-wait", action="store_true", help="do not wait for the ACK")
    p.add_argument("--timeout", type=float, default=1.0)
    from .capture import CAP_TO_FD
    p = add("capture", "arm the board's capture buffer, read it out to CSV", EXAMPLES["capture"])
    bus_opts(p)
    p.add_argument("-o", "--output", required=True, help="CSV (units in the column names)")
    p.add_argument("--signals", default="fm_l,fm_r,f_ref", help="1-3 of " +
                   ",".join(CAP_TO_FD.values()))
    p.add_argument("--trigger", default="immediate",
                   help="immediate | fault | rising:SIGNAL:LEVEL | falling:SIGNAL:LEVEL")
    p.add_argument("--pre", type=int, default=10, help="%% of the buffer before the trigger")
    p.add_argument("--div", type=int, default=1, help="record every DIV-th tick")
    p.add_argument("--pace", type=int, default=2, help="readout: a frame every PACE ticks")
    p.add_argument("--rate", type=float, default=5000.0, help="control rate, Hz")
    p.add_argument("--wait", type=float, default=30.0, help="seconds to wait for the trigger")
    p.add_argument("--timeout", type=float, default=1.0, help="seconds of silence = no answer")
    p.add_argument("--retries", type=int, default=3, help="readouts to try when frames are lost")
    p.add_argument("--plot", help="also write a figure of the capture (.png, .pdf, .svg)")
    p = add("param", "the board's live parameters", EXAMPLES["param"])
    bus_opts(p)
    p.add_argument("what", choices=["list", "get", "set", "save", "load"])
    p.add_argument("args", nargs="*")
    p.add_argument("--timeout", type=float, default=1.0)
    p = add("config", "the board's stored configuration (flash)", EXAMPLES["config"])
    bus_opts(p)
    p.add_argument("what", choices=["show", "save", "load", "export", "import", "diff"])
    p.add_argument("args", nargs="*")
    p.add_argument("--timeout", type=float, default=2.0, help="a save takes about 50 ms")
    p = add("scan", "every board on a bus: node, version, build id, serial, state, fault",
            EXAMPLES["scan"])
    p.add_argument("--interface", default="socketcan", help=INTERFACES_HELP)
    p.add_argument("--channel", help="e.g. can0, vcan0, COM3, PCAN_USBBUS1")
    p.add_argument("--fd", action="store_true", help="CAN FD bus")
    p.add_argument("--bitrate", type=int, help="nominal bit rate (adapters that set it)")
    p.add_argument("--data-bitrate", type=int, help="CAN FD data bit rate")
    p.add_argument("--protocol", default=protocol.DEFAULT_PATH, help=argparse.SUPPRESS)
    p.add_argument("--listen", type=float, default=1.2,
                   help="seconds of heartbeats to listen to (default 1.2: 12 periods)")
    p.add_argument("--timeout", type=float, default=0.5,
                   help="seconds to wait for a board asked again at its own node")
    p.set_defaults(node=1)
    sysid.add_parser(sub, bus_opts, src_opts, description="power -> force model from a "
                     "frequency sweep (thesis 4.2, docs/sysid.md)",
                     epilog=EXAMPLES["sysid"] + BUS_EPILOG,
                     formatter_class=argparse.RawDescriptionHelpFormatter)
    try:
        import argcomplete
        argcomplete.autocomplete(ap)
    except ImportError:
        pass
    a = ap.parse_args(argv)
    if not 0 <= a.node <= 31:
        ap.error("--node %d: expected 0..31" % a.node)
    return a


def main(argv=None):
    from . import capture, command, config, log, monitor, param, plot, scan, scope, sysid
    try:
        a = parse_args(argv)
        try:
            proto = protocol.Protocol(a.protocol)
        except (OSError, Exception) as exc:
            raise UserError("--protocol %s: %s" % (a.protocol, exc))
        return {"log": log.cmd_log, "monitor": monitor.cmd_monitor, "plot": plot.cmd_plot,
                "cmd": command.cmd_cmd, "param": param.cmd_param, "config": config.cmd_config,
                "capture": capture.cmd_capture, "sysid": sysid.cmd_sysid,
                "scope": scope.cmd_scope, "scan": scan.cmd_scan}[a.command](a, proto)
    except UserError as exc:
        sys.stderr.write("%s: error: %s\n" % (PROG, exc))
        return 2
    except Refused as exc:
        sys.stderr.write("%s: %s\n" % (PROG, exc))
        return 1
    except OSError as exc:
        # a file that vanished or a full disk: still one line
        sys.stderr.write("%s: error: %s%s\n" % (PROG, exc.strerror or exc,
                                               ": %s" % exc.filename if exc.filename else ""))
        return 2
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        return 130
