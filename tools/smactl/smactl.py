#!/usr/bin/python3
# PYTHON_ARGCOMPLETE_OK
"""smactl: the laptop tool for smadrive boards on a CAN bus.

The code is the package beside this file (tools/smactl/smactl/, one module
per subcommand, docs/smactl_api.md); `smactl.py --help` lists the
subcommands, `smactl.py COMMAND --help` their options and examples.
Runs on Debian's /usr/bin/python3 with python3-yaml, python3-can,
python3-numpy and python3-matplotlib (python3-tk for scope's window,
python3-argcomplete for bash completion).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from smactl.cli import main  # noqa: E402  (the package, not this file)

if __name__ == "__main__":
    sys.exit(main())
