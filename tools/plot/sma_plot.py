#!/usr/bin/env python3
"""Plot a smadrive simulator run (CSV) as the thesis's stacked-panel figures.

    sma_plot.py RUN.csv -o OUT.png [--title TEXT] [--postfilter]
                [--tmin S] [--tmax S]

Layouts (panels share the time axis), chosen from the CSV's `mode` column:

  diff / openloop (and off):  (a) differential force fm_l - fm_r with the
      command f_ref_n dashed, (b) force error = command - measured
      differential force, (c) individual wire forces, (d) heating currents.
  single (left channel):      (a) force fm_l with command, (b) error,
      (c) heating power p_l_w, (d) current i_l_a.
  pos:                        angle theta_deg with theta_ref_deg, angle error,
      then (a)-(d) as for diff.

If temp_l_c / temp_r_c columns hold values a temperature panel is added at the
bottom.  Rows with a non-zero `fault` are shaded in every panel.

--postfilter applies the thesis's post-conditioning (section 5.1.3) to the
measured forces fm_l, fm_r before anything is derived from them: a
zero-phase (forward-backward) 4th-order Butterworth low-pass, 200 rad/s,
at the CSV's sample rate (see postfilter.py).  It is applied to the whole
run before --tmin/--tmax cropping so the window edges are not filter edges.

Errors (missing file, unreadable CSV, missing column, empty window, ...)
print one line on stderr, exit with status 2 and write no PNG.

Runs on Debian's /usr/bin/python3 with python3-numpy and python3-matplotlib.
"""

import argparse
import csv
import os
import sys
import tempfile

_HERE = os.path.dirname(os.path.abspath(__file__))
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

PROG = "sma_plot"

REQUIRED_COLUMNS = (
    "t_s", "mode", "f_ref_n", "theta_ref_deg", "f_l_n", "f_r_n",
    "fm_l_n", "fm_r_n", "f_diff_n", "p_l_w", "p_r_w", "i_l_a", "i_r_a",
    "r_l_ohm", "r_r_ohm", "theta_deg", "fault",
)
OPTIONAL_COLUMNS = ("temp_l_c", "temp_r_c")

MODE_OFF, MODE_SINGLE, MODE_DIFF, MODE_POS, MODE_OPENLOOP = 0, 1, 2, 3, 4
MODE_NAMES = {
    MODE_OFF: "off", MODE_SINGLE: "single", MODE_DIFF: "diff",
    MODE_POS: "pos", MODE_OPENLOOP: "openloop",
}

POSTFILTER_WC_RAD_S = 200.0
POSTFILTER_ORDER = 4


class PlotError(Exception):
    """A user-facing failure: reported as one line, exit status 2."""


# --------------------------------------------------------------------------
# CSV input

def read_run(path):
    """Read the known columns of a simulator CSV into numpy arrays.

    Returns a dict name -> float array.  Unknown columns are ignored (their
    contents are not even parsed); temp_l_c / temp_r_c are kept if present.
    """
    import numpy as np

    if not os.path.exists(path):
        raise PlotError("%s: no such file" % path)
    if os.path.isdir(path):
        raise PlotError("%s: is a directory, not a CSV file" % path)
    try:
        with open(path, "r", newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise PlotError("%s: cannot read CSV: %s" % (path, exc))

    # Drop fully blank lines (e.g. a trailing newline pair).
    numbered = [(i + 1, r) for i, r in enumerate(rows)
                if r and any(cell.strip() for cell in r)]
    if not numbered:
        raise PlotError("%s: empty file, expected a header row" % path)
    _, header = numbered[0]
    names = [h.strip() for h in header]
    index = {}
    for pos, name in enumerate(names):
        if name and name not in index:
            index[name] = pos
    missing = [c for c in REQUIRED_COLUMNS if c not in index]
    if missing:
        raise PlotError("%s: missing required column%s: %s"
                        % (path, "s" if len(missing) > 1 else "", ", ".join(missing)))
    data_rows = numbered[1:]
    if len(data_rows) < 2:
        raise PlotError("%s: need at least 2 data rows, found %d" % (path, len(data_rows)))

    wanted = list(REQUIRED_COLUMNS) + [c for c in OPTIONAL_COLUMNS if c in index]
    columns = {c: np.empty(len(data_rows)) for c in wanted}
    for k, (lineno, row) in enumerate(data_rows):
        if len(row) != len(names):
            raise PlotError("%s: line %d has %d fields, header has %d"
                            % (path, lineno, len(row), len(names)))
        for c in wanted:
            cell = row[index[c]].strip()
            try:
                columns[c][k] = float(cell)
            except ValueError:
                raise PlotError("%s: line %d, column %s: not a number: %r"
                                % (path, lineno, c, cell))

    t = columns["t_s"]
    if not np.all(np.isfinite(t)):
        raise PlotError("%s: column t_s contains NaN or infinite values" % path)
    if np.any(np.diff(t) <= 0.0):
        bad = int(np.argmax(np.diff(t) <= 0.0))
        raise PlotError("%s: t_s is not strictly increasing (line %d)"
                        % (path, data_rows[bad + 1][0]))
    return columns


def sample_rate_hz(t):
    """Sample rate from the median t_s spacing; warns if spacing is uneven."""
    import numpy as np

    dt = np.diff(t)
    step = float(np.median(dt))
    spread = float(np.max(np.abs(dt - step)))
    if spread > 0.01 * step:
        sys.stderr.write("%s: warning: t_s spacing is not uniform (median %.6g s, "
                         "max deviation %.3g s); post-filter uses the median\n"
                         % (PROG, step, spread))
    return 1.0 / step


def dominant_mode(mode):
    """The layout to draw: most frequent non-zero mode, pos if any pos rows."""
    import numpy as np

    m = np.rint(mode).astype(int)
    if np.any(m == MODE_POS):
        return MODE_POS
    active = m[m != MODE_OFF]
    if active.size == 0:
        return MODE_OFF
    values, counts = np.unique(active, return_counts=True)
    return int(values[int(np.argmax(counts))])


# --------------------------------------------------------------------------
# derived signals

def derive(columns, postfilter):
    """Measured forces (optionally post-filtered) and the errors."""
    fm_l = columns["fm_l_n"]
    fm_r = columns["fm_r_n"]
    if postfilter:
        from postfilter import zero_phase_lowpass
        fs = sample_rate_hz(columns["t_s"])
        try:
            fm_l = zero_phase_lowpass(fm_l, fs, POSTFILTER_WC_RAD_S, POSTFILTER_ORDER)
            fm_r = zero_phase_lowpass(fm_r, fs, POSTFILTER_WC_RAD_S, POSTFILTER_ORDER)
        except ValueError as exc:
            raise PlotError("cannot post-filter: %s" % exc)
    d = dict(columns)
    d["meas_l"] = fm_l
    d["meas_r"] = fm_r
    d["meas_diff"] = fm_l - fm_r
    d["err_diff"] = columns["f_ref_n"] - d["meas_diff"]
    d["err_single"] = columns["f_ref_n"] - fm_l
    d["err_theta"] = columns["theta_ref_deg"] - columns["theta_deg"]
    return d


def crop(d, tmin, tmax):
    import numpy as np

    t = d["t_s"]
    keep = np.ones(t.size, dtype=bool)
    if tmin is not None:
        keep &= t >= tmin
    if tmax is not None:
        keep &= t <= tmax
    n = int(np.count_nonzero(keep))
    if n < 2:
        raise PlotError("time window [%s, %s] s holds %d sample%s (run spans %.6g to %.6g s)"
                        % ("-inf" if tmin is None else "%g" % tmin,
                           "inf" if tmax is None else "%g" % tmax,
                           n, "" if n == 1 else "s", t[0], t[-1]))
    return {k: v[keep] for k, v in d.items()}


# --------------------------------------------------------------------------
# figure

def _panel_specs(layout, d, postfilter):
    """List of (ylabel, [(key, label, style-dict)]) from top to bottom."""
    meas = "measured (post-filtered)" if postfilter else "measured"
    cmd = dict(ls="--", color="k", lw=1.0)
    left = dict(color="tab:blue", lw=1.2)
    right = dict(color="tab:red", lw=1.2)
    true_l = dict(color="tab:blue", lw=0.8, ls=":", alpha=0.8)
    true_r = dict(color="tab:red", lw=0.8, ls=":", alpha=0.8)

    force_diff = [
        ("Differential force (N)",
         [("meas_diff", "F_diff %s" % meas, dict(color="tab:blue", lw=1.2)),
          ("f_ref_n", "command", cmd)]),
        ("Force error (N)",
         [("err_diff", "command - measured", dict(color="tab:purple", lw=1.0))]),
        ("Wire force (N)",
         [("meas_l", "left %s" % meas, left),
          ("meas_r", "right %s" % meas, right),
          ("f_l_n", "left true", true_l),
          ("f_r_n", "right true", true_r)]),
        ("Heating current (A)",
         [("i_l_a", "left", left), ("i_r_a", "right", right)]),
    ]
    if layout == MODE_SINGLE:
        panels = [
            ("Force (N)",
             [("meas_l", "F %s" % meas, left),
              ("f_l_n", "F true", true_l),
              ("f_ref_n", "command", cmd)]),
            ("Force error (N)",
             [("err_single", "command - measured", dict(color="tab:purple", lw=1.0))]),
            ("Heating power (W)", [("p_l_w", "P", left)]),
            ("Heating current (A)", [("i_l_a", "I", left)]),
        ]
    elif layout == MODE_POS:
        panels = [
            ("Angle (deg)",
             [("theta_deg", "angle", dict(color="tab:green", lw=1.2)),
              ("theta_ref_deg", "command", cmd)]),
            ("Angle error (deg)",
             [("err_theta", "command - measured", dict(color="tab:olive", lw=1.0))]),
        ] + force_diff
    else:
        panels = force_diff

    # The thesis plant writes the temperature columns as NaN: no panel then.
    import numpy as np

    temps = [(k, lab, st) for k, lab, st in
             (("temp_l_c", "left", left), ("temp_r_c", "right", right))
             if k in d and np.isfinite(d[k]).any()]
    if temps:
        panels.append(("Wire temperature (\N{DEGREE SIGN}C)", temps))
    return panels


def _fault_spans(t, fault):
    """(start, end) time spans where fault != 0."""
    import numpy as np

    on = np.asarray(fault) != 0
    spans = []
    i, n = 0, on.size
    while i < n:
        if on[i]:
            j = i
            while j + 1 < n and on[j + 1]:
                j += 1
            end = t[j + 1] if j + 1 < n else t[j]
            spans.append((t[i], end))
            i = j + 1
        else:
            i += 1
    return spans


def make_figure(d, layout, title, postfilter):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = _panel_specs(layout, d, postfilter)
    n = len(panels)
    fig, axes = plt.subplots(n, 1, sharex=True, figsize=(12.0, 1.2 + 2.1 * n),
                             squeeze=False)
    axes = axes[:, 0]
    t = d["t_s"]
    spans = _fault_spans(t, d["fault"])
    letters = "abcdefghijklmnopqrstuvwxyz"
    # Panels are lettered top to bottom, (a), (b), ... as in the thesis.
    for k, (ax, (ylabel, series)) in enumerate(zip(axes, panels)):
        import numpy as np
        shown = 0
        for key, label, style in series:
            # a signal the log does not have (all NaN, e.g. the plant's true
            # forces in a board's log) gets no line and no legend entry
            if key not in d or not np.isfinite(d[key]).any():
                continue
            ax.plot(t, d[key], label=label, **style)
            shown += 1
        if not shown:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center",
                    color="0.5")
        for j, (a, b) in enumerate(spans):
            # one legend entry, in the top panel only
            ax.axvspan(a, b, color="tab:red", alpha=0.12, lw=0,
                       label="fault" if (j == 0 and k == 0) else None)
        ax.set_ylabel(ylabel)
        ax.grid(True, which="major", alpha=0.5)
        ax.text(0.006, 0.95, "(%s)" % letters[k], transform=ax.transAxes,
                va="top", ha="left", fontsize=10, fontweight="bold",
                bbox=dict(boxstyle="square,pad=0.15", fc="white", ec="none", alpha=0.8))
        # Legends sit outside the axes, to the right, so they never hide data.
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper left", bbox_to_anchor=(1.005, 1.0), fontsize=8,
                      frameon=False, borderaxespad=0.0)
    axes[-1].set_xlabel("Time (s)")
    axes[-1].set_xlim(t[0], t[-1])
    fig.suptitle(title)
    fig.tight_layout()
    return fig


# --------------------------------------------------------------------------
# CLI

def parse_args(argv):
    p = argparse.ArgumentParser(
        prog="sma_plot.py",
        description="Plot a smadrive simulator CSV as thesis-style stacked panels.")
    p.add_argument("csv", metavar="RUN.csv", help="simulator CSV (sma_sim run --csv)")
    p.add_argument("-o", "--output", metavar="OUT.png", required=True,
                   help="PNG file to write")
    p.add_argument("--title", metavar="TEXT", help="figure title (default: file name and mode)")
    p.add_argument("--postfilter", action="store_true",
                   help="zero-phase 4th-order 200 rad/s Butterworth on measured forces "
                        "before computing errors (thesis 5.1.3)")
    p.add_argument("--tmin", metavar="S", type=float, help="start of time window, s")
    p.add_argument("--tmax", metavar="S", type=float, help="end of time window, s")
    args = p.parse_args(argv)
    if args.tmin is not None and args.tmax is not None and args.tmin >= args.tmax:
        p.error("--tmin (%g) must be less than --tmax (%g)" % (args.tmin, args.tmax))
    return args


def write_png(fig, out):
    """Render to a temporary file beside OUT, then rename: no partial PNGs."""
    out_dir = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(out_dir):
        raise PlotError("%s: output directory does not exist" % out)
    fd, tmp = tempfile.mkstemp(prefix=".sma_plot-", suffix=".png", dir=out_dir)
    try:
        with os.fdopen(fd, "wb") as fh:
            fig.savefig(fh, format="png", dpi=100)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)       # mkstemp creates 0600
        os.replace(tmp, out)
    except Exception as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise PlotError("%s: cannot write PNG: %s" % (out, exc))


def run(argv=None):
    args = parse_args(argv)
    columns = read_run(args.csv)
    layout = dominant_mode(columns["mode"])
    d = derive(columns, args.postfilter)
    d = crop(d, args.tmin, args.tmax)
    title = args.title
    if title is None:
        title = "%s (%s mode%s)" % (os.path.basename(args.csv), MODE_NAMES.get(layout, "?"),
                                   ", post-filtered" if args.postfilter else "")
    fig = make_figure(d, layout, title, args.postfilter)
    write_png(fig, args.output)
    return 0


def main(argv=None):
    try:
        return run(argv)
    except PlotError as exc:
        sys.stderr.write("%s: error: %s\n" % (PROG, exc))
        return 2
    except ImportError as exc:
        sys.stderr.write("%s: error: %s (needs python3-numpy and python3-matplotlib; "
                         "run with /usr/bin/python3)\n" % (PROG, exc))
        return 2


if __name__ == "__main__":
    sys.exit(main())
