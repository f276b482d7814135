"""The smactl pieces sysid uses, under one name."""
from .board import send, wait_for  # noqa: F401
from .common import Progress, UserError, fmt  # noqa: F401
from .decode import CSV_COLUMNS, Decoder  # noqa: F401
from .frames import open_bus, read_candump  # noqa: F401
from .log import row_cells  # noqa: F401
