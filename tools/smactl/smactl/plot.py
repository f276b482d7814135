"""smactl plot: the thesis's stacked panels (tools/plot/sma_plot.py) of a
CSV, a log or a live bus, in bounded memory: the samples are reduced on
the fly to at most ~2 x BUCKETS min/max pairs per signal (an envelope, so a
one-sample spike still shows), whatever the length of the run."""

import io
import os
import re

from .common import PLOT_EXTS, Progress, UserError, check_output, save_figure, warn

BUCKETS = 3000          # display columns per signal (a 12-inch figure at 100 dpi is 1200 px)
FLUSH_ROWS = 65536      # pending rows reduced at once: ~0.5 MB a column
CHUNK_BYTES = 8 << 20   # CSV read in 8 MB pieces


class Envelope:
    """Per-bucket min and max of every column, buckets of w samples; w
    doubles whenever there are more than 2 x target buckets, so memory
    stays O(target) for any length. target None keeps every sample."""

    def __init__(self, target=BUCKETS):
        import numpy as np
        self.np = np
        self.target = target
        self.w = 1
        self.pend = {}
        self.npend = 0
        self.mins, self.maxs = {}, {}
        self.nb = 0
        self.rows = 0
        self.mode_counts = np.zeros(8, dtype=np.int64)

    def add(self, chunk):
        np = self.np
        n = len(chunk["t_s"])
        if n == 0:
            return
        self.rows += n
        m = np.rint(np.nan_to_num(chunk["mode"])).astype(int)
        self.mode_counts += np.bincount(np.clip(m, 0, 7), minlength=8)
        for c, v in chunk.items():
            self.pend.setdefault(c, []).append(np.asarray(v, dtype=float))
        self.npend += n
        if self.target is None:
            return
        # Reduce once a fixed number of rows waits (and at least a bucket's
        # worth, for the flush to make progress), so what is pending stays
        # FLUSH_ROWS rows whatever the bucket width has grown to.
        if self.npend >= max(FLUSH_ROWS, self.w):
            self._flush(final=False)

    def _flush(self, final):
        np = self.np
        w = self.w if self.target is not None else 1
        full = self.npend if final else (self.npend // w) * w
        if full == 0:
            return
        for c, parts in self.pend.items():
            v = np.concatenate(parts)
            head, rest = v[:full], v[full:]
            k = (full // w) * w
            blocks = [head[:k].reshape(-1, w)] if k else []
            lo = [np.fmin.reduce(b, axis=1) for b in blocks]
            hi = [np.fmax.reduce(b, axis=1) for b in blocks]
            if k < full:                       # the last, partial bucket
                lo.append(np.array([np.fmin.reduce(head[k:])]))
                hi.append(np.array([np.fmax.reduce(head[k:])]))
            self.mins.setdefault(c, []).extend(lo)
            self.maxs.setdefault(c, []).extend(hi)
            self.pend[c] = [rest] if rest.size else []
        self.nb += (full + w - 1) // w
        self.npend -= full
        if self.target is not None and self.nb > 2 * self.target:
            self._merge()

    def _merge(self):
        np = self.np
        for c in list(self.mins):
            lo = np.concatenate(self.mins[c])
            hi = np.concatenate(self.maxs[c])
            e = (lo.size // 2) * 2
            lo2 = np.fmin(lo[:e:2], lo[1:e:2])
            hi2 = np.fmax(hi[:e:2], hi[1:e:2])
            if e < lo.size:
                lo2 = np.append(lo2, lo[e:])
                hi2 = np.append(hi2, hi[e:])
            self.mins[c], self.maxs[c] = [lo2], [hi2]
            self.nb = lo2.size
        self.w *= 2

    def result(self):
        """dict column -> array for drawing: the samples themselves when
        nothing was reduced, else (min, max) pairs at each bucket's start."""
        np = self.np
        if self.target is None or (self.w == 1 and self.nb == 0):
            return {c: np.concatenate(p) if p else np.empty(0) for c, p in self.pend.items()}
        self._flush(final=True)
        out = {}
        for c in self.mins:
            lo, hi = np.concatenate(self.mins[c]), np.concatenate(self.maxs[c])
            if self.w == 1:
                out[c] = lo
            elif c == "t_s":
                out[c] = np.repeat(lo, 2)     # a bucket's first time, twice
            else:
                out[c] = np.column_stack([lo, hi]).ravel()
        return out


def csv_chunks(path, quiet=False):
    """The needed columns of a CSV (smactl log or sma_sim) in pieces,
    parsed by numpy: dict column -> array per piece."""
    import numpy as np
    import sma_plot
    if not os.path.exists(path):
        raise UserError("%s: no such file" % path)
    if os.path.isdir(path):
        raise UserError("%s: is a folder, not a CSV file" % path)
    f = open(path, "rb")
    size = os.path.getsize(path)
    prog = Progress("plot", quiet, size)
    try:
        header = f.readline().decode("utf-8", "replace").strip()
        if not header:
            raise UserError("%s: empty file, expected a header row" % path)
        names = [h.strip() for h in header.split(",")]
        missing = [c for c in sma_plot.REQUIRED_COLUMNS if c not in names]
        if missing:
            raise UserError("%s: not a smactl/sma_sim CSV: missing column%s %s"
                            % (path, "s" if len(missing) > 1 else "", ", ".join(missing)))
        want = list(sma_plot.REQUIRED_COLUMNS) + [c for c in sma_plot.OPTIONAL_COLUMNS
                                                  if c in names]
        idx = [names.index(c) for c in want]
        line0 = 2
        rest = b""
        t_prev = None
        rows = 0
        while True:
            block = f.read(CHUNK_BYTES)
            data = rest + block
            if not block:
                rest = b""
            else:
                cut = data.rfind(b"\n") + 1
                data, rest = data[:cut], data[cut:]
            if data.strip():
                try:
                    a = np.loadtxt(io.BytesIO(data), delimiter=",", usecols=idx, ndmin=2,
                                   comments=None)
                except ValueError as exc:
                    m = re.search(r"row (\d+)", str(exc))
                    where = "line %d" % (line0 + int(m.group(1))) if m else "near line %d" % line0
                    raise UserError("%s: %s: %s" % (path, where, str(exc).split(" at row")[0]))
                t = a[:, 0]
                bad = np.flatnonzero(~np.isfinite(t))
                if bad.size:
                    raise UserError("%s: line %d: t_s is not a number" % (path, line0 + bad[0]))
                dt = np.diff(t)
                if (dt <= 0).any() or (t_prev is not None and t[0] <= t_prev):
                    k = 0 if (t_prev is not None and t[0] <= t_prev) else \
                        int(np.argmax(dt <= 0)) + 1
                    raise UserError("%s: line %d: t_s is not strictly increasing (%.9g after "
                                    "%.9g)" % (path, line0 + k, t[k], t[k - 1] if k else t_prev))
                t_prev = t[-1]
                rows += len(t)
                line0 += data.count(b"\n")
                yield {c: a[:, j] for j, c in enumerate(want)}
                prog.tick(rows, None, f.tell())
            if not block:
                break
    finally:
        f.close()


def derive(chunk, postfilter=False):
    import sma_plot
    d = sma_plot.derive(chunk, postfilter)
    return d


def cmd_plot(a, proto):
    import numpy as np
    import sma_plot
    check_output(a.plot_output, PLOT_EXTS, "-o")
    if a.tmin is not None and a.tmax is not None and a.tmin >= a.tmax:
        raise UserError("--tmin %g must be less than --tmax %g" % (a.tmin, a.tmax))
    env = Envelope(None if a.postfilter else BUCKETS)

    def take(chunk):
        t = chunk["t_s"]
        keep = np.ones(t.size, dtype=bool)
        if a.tmin is not None:
            keep &= t >= a.tmin
        if a.tmax is not None:
            keep &= t <= a.tmax
        if not keep.all():
            chunk = {c: v[keep] for c, v in chunk.items()}
        env.add(chunk if a.postfilter else derive(chunk))

    if a.csv:
        if a.candump or a.channel:
            raise UserError("plot: give RUN.csv or --candump LOG or a bus, not both")
        for chunk in csv_chunks(a.csv, a.quiet):
            take(chunk)
        src_name = a.csv
    else:
        from .log import Source, decode_rows
        src = Source(a, proto)
        cols = list(sma_plot.REQUIRED_COLUMNS)
        buf = {c: [] for c in cols}

        def flush():
            if buf["t_s"]:
                take({c: np.asarray(v, dtype=float) for c, v in buf.items()})
                for v in buf.values():
                    v.clear()

        def on_row(r):
            for c in cols:
                buf[c].append(r.get(c, float("nan")))
            if len(buf["t_s"]) >= 8192:
                flush()
        dec = decode_rows(a, proto, src, "plot", on_row)
        flush()
        src.report()
        if env.rows == 0 and not dec.seq:
            raise UserError("%s: %s" % (a.candump or a.channel, dec.absent_message()))
        src_name = a.candump or "%s/%s" % (a.interface, a.channel)
    if env.rows < 2:
        raise UserError("%s: %d rows in the time window: nothing to plot" % (src_name, env.rows))
    d = env.result()
    if a.postfilter:
        d = derive(d, True)
    counts = env.mode_counts
    layout = (sma_plot.MODE_POS if counts[sma_plot.MODE_POS] else
              int(np.argmax(counts[1:])) + 1 if counts[1:].any() else sma_plot.MODE_OFF)
    title = a.title or "%s (%s mode%s)" % (os.path.basename(src_name),
                                           sma_plot.MODE_NAMES.get(layout, "?"),
                                           "" if env.w == 1 else
                                           ", min/max of %d samples per column" % env.w)
    fig = sma_plot.make_figure(d, layout, title, a.postfilter)
    save_figure(fig, a.plot_output)
    if not a.quiet:
        warn("%d rows -> %s" % (env.rows, a.plot_output))
    return 0
