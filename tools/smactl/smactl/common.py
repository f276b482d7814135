"""What every smactl module shares: the protocol import, the one-line user
error, number formatting, progress on stderr and safe output files."""

import math
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", "..", ".."))
for _p in (os.path.join(REPO, "proto"), os.path.join(REPO, "tools", "plot"),
           os.path.join(REPO, "tools", "sysid")):
    if _p not in sys.path:
        sys.path.insert(0, _p)

import protocol  # noqa: E402,F401  (proto/protocol.py, from protocol.yaml)

PROG = "smactl"
# The tree's one version (VERSION at its root; sma_sim prints the same).
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..",
                       "VERSION")) as _f:
    VERSION = _f.read().strip()


class UserError(Exception):
    """A user's mistake or a refusal: one line on stderr, exit status 2."""


def fmt(v):
    """A CSV cell: 9 significant digits, nan as nan."""
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        return "%.9g" % v
    return str(v)


def fmt_time(t):
    """t_s: microseconds (a candump log's resolution), relative or epoch."""
    return "%.6f" % t


def warn(text):
    sys.stderr.write("%s: %s\n" % (PROG, text))


class Progress:
    """A line on stderr every `every` seconds once work has run for
    `after` seconds (silent with quiet or for short work)."""

    def __init__(self, what, quiet=False, total_bytes=None, after=2.0, every=2.0):
        self.what, self.quiet, self.total = what, quiet, total_bytes
        self.t0 = time.monotonic()
        self.next = self.t0 + after
        self.every = every
        self.shown = False

    def tick(self, frames, bus_s=None, done_bytes=None):
        now = time.monotonic()
        if self.quiet or now < self.next:
            return
        self.next = now + self.every
        self.shown = True
        parts = ["%s: %d frames" % (self.what, frames)]
        if bus_s is not None:
            parts.append("%.1f s of bus time" % bus_s)
        if done_bytes is not None and self.total:
            parts.append("%.0f %% of the file" % (100.0 * done_bytes / self.total))
        parts.append("%.0f s elapsed" % (now - self.t0))
        sys.stderr.write("%s: %s\n" % (PROG, ", ".join(parts)))


PLOT_EXTS = (".png", ".pdf", ".svg")


def check_output(path, exts=None, what="output"):
    """Refuse an output whose folder is missing or whose extension is not
    one of exts (a user's mistake, before any work is done)."""
    if path in (None, "-"):
        return
    d = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(d):
        raise UserError("%s %s: folder %s does not exist" % (what, path, d))
    if os.path.isdir(path):
        raise UserError("%s %s: is a folder" % (what, path))
    if not os.access(d, os.W_OK):
        raise UserError("%s %s: folder %s is not writable" % (what, path, d))
    if exts is not None:
        ext = os.path.splitext(path)[1].lower()
        if ext not in exts:
            raise UserError("%s %s: extension %r not supported; use one of %s"
                            % (what, path, ext, ", ".join(exts)))


class AtomicFile:
    """A file written beside its target and renamed into place on success:
    a failed or refused run leaves no partial output."""

    def __init__(self, path, mode="w"):
        self.path = path
        d = os.path.dirname(os.path.abspath(path))
        fd, self.tmp = tempfile.mkstemp(prefix=".smactl-", dir=d)
        self.f = os.fdopen(fd, mode, newline="" if "b" not in mode else None)

    def commit(self):
        self.f.close()
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.tmp, 0o666 & ~umask)
        os.replace(self.tmp, self.path)

    def discard(self):
        try:
            self.f.close()
        finally:
            try:
                os.unlink(self.tmp)
            except OSError:
                pass


def save_figure(fig, path):
    """A matplotlib figure in the format of path's extension (.png, .pdf,
    .svg), written atomically."""
    check_output(path, PLOT_EXTS, "-o")
    fmt_name = os.path.splitext(path)[1].lower()[1:]
    out = AtomicFile(path, "wb")
    try:
        fig.savefig(out.f, format=fmt_name, dpi=100)
    except Exception as exc:
        out.discard()
        raise UserError("%s: cannot write the figure: %s" % (path, exc))
    out.commit()
