"""smactl: the laptop side of smadrive boards on a CAN bus, as a package
(docs/smactl_api.md). Board drives one board over any python-can
interface; LogSource reads any python-can log; Decoder turns telemetry
frames into rows; main() is the command line (tools/smactl/smactl.py)."""

from .common import PROG, VERSION, UserError, fmt  # noqa: F401
from .decode import CLASSIC_MAP, CSV_COLUMNS, FD_MAP, Decoder, SeqTracker  # noqa: F401
from .frames import LogSource, bus_frames, candump_line, open_bus, read_candump  # noqa: F401
from .board import Board, Refused, parse_waveform  # noqa: F401
from .cli import main, parse_args  # noqa: F401

__version__ = VERSION
