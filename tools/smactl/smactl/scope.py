"""smactl scope: a window that plots chosen signals live, from a bus or
from a log replayed at its own pace (its timestamps, times --speed).

A reader thread decodes frames into a ring buffer of the last --window
seconds; the window redraws at up to --fps frames per second. At the end
it prints the frame rate and the latency from a frame's arrival (bus: its
reception; log: the moment its timestamp falls due) to the redraw that
shows it. --screenshot writes the pixels drawn (the canvas's buffer) as a
PNG, and beside it a .json with each panel's box and trace colours.
"""

import json
import os
import sys
import threading
import time

from .common import PROG, UserError, check_output, warn

# Panels: (y label, [(signal, colour, style)]). "thesis" is the layout of
# the thesis's result figures (fig. 5.4, 6.22): force with its reference,
# the force error, the heating power of each wire, the position.
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"]
PRESETS = {
    "thesis": [("Force (N)", ["f_n", "f_ref_n"]), ("Force error (N)", ["err_n"]),
               ("Power (W)", ["p_l_w", "p_r_w"]), ("Position (deg)", ["theta_deg", "theta_ref_deg"])],
    "forces": [("Wire force (N)", ["fm_l_n", "fm_r_n"]), ("Reference (N)", ["f_ref_n"])],
    "power": [("Power (W)", ["p_l_w", "p_r_w"]), ("Current (A)", ["i_l_a", "i_r_a"]),
              ("Resistance (ohm)", ["r_l_ohm", "r_r_ohm"])],
}
# derived signals: the force the mode controls (fm_l in single mode, the
# difference fm_l - fm_r otherwise) and its error against the reference
DRAW_POINTS = 800        # min/max pairs per trace: about one per pixel column of the panel
DERIVED = {"f_n": "controlled force", "err_n": "reference - force"}


def add_options(p):
    p.add_argument("--preset", default="thesis", choices=sorted(PRESETS),
                   help="panel layout (default thesis: force/reference, error, power per "
                        "wire, position)")
    p.add_argument("--signals", help="instead of a preset: panels separated by ',', signals "
                   "in one panel by '+', e.g. fm_l_n+fm_r_n,p_l_w (CSV column names, or "
                   "f_n, err_n)")
    p.add_argument("--window", type=float, default=10.0, help="seconds shown (default 10)")
    p.add_argument("--speed", type=float, default=1.0, help="log replay: times real time")
    p.add_argument("--fps", type=float, default=25.0, help="redraws per second at most")
    p.add_argument("--screenshot", metavar="PNG", help="write the drawn window at the end")
    p.add_argument("--wall", type=float, help="close the window after S seconds (default: "
                   "at the log's end with --screenshot, else when closed)")


def panels_of(a):
    from .decode import CSV_COLUMNS
    if a.signals:
        panels = []
        for part in a.signals.split(","):
            sigs = [s.strip() for s in part.split("+") if s.strip()]
            for s in sigs:
                if s not in CSV_COLUMNS and s not in DERIVED:
                    raise UserError("--signals: %r is not a signal; one of %s, %s" % (
                        s, ", ".join(CSV_COLUMNS[1:]), ", ".join(DERIVED)))
            if sigs:
                panels.append((" + ".join(sigs), sigs))
        if not panels:
            raise UserError("--signals: no signal given")
        return panels
    return PRESETS[a.preset]


class Ring:
    """The last `window` seconds of rows: per signal a numpy ring buffer."""

    def __init__(self, signals, window, rate):
        import numpy as np
        self.np = np
        self.n = int(window * rate * 1.1) + 16
        self.sig = ["t_s", "mode"] + [s for s in signals if s not in ("t_s", "mode")]
        self.buf = {s: np.full(self.n, np.nan) for s in self.sig}
        self.k = 0            # rows written
        self.lock = threading.Lock()
        self.arrival = None   # monotonic time of the newest row's frame
        self.rows = 0

    def add(self, r, arrival):
        i = self.k % self.n
        f = r.get("fm_l_n", float("nan"))
        mode = r.get("mode", 0)
        fn = f if mode == 1 else f - r.get("fm_r_n", float("nan"))
        for s in self.sig:
            if s == "f_n":
                v = fn
            elif s == "err_n":
                v = r.get("f_ref_n", float("nan")) - fn
            else:
                v = r.get(s, float("nan"))
            self.buf[s][i] = v
        self.k += 1
        self.rows += 1
        self.arrival = arrival

    def snapshot(self):
        np = self.np
        with self.lock:
            k, arrival = self.k, self.arrival
            if k <= self.n:
                out = {s: b[:k].copy() for s, b in self.buf.items()}
            else:
                i = k % self.n
                out = {s: np.concatenate([b[i:], b[:i]]) for s, b in self.buf.items()}
        return out, arrival, k


def reader(a, proto, ring, state):
    """Frames -> rows in the ring; a log is paced by its own timestamps."""
    from .decode import Decoder
    from .log import Source
    try:
        src = state["src"]
        dec = Decoder(proto, a.node, a.rate, absolute=False)
        dec.where = src.where
        state["dec"] = dec
        t_wall0 = None
        for ts, cid, data, _fd in src:
            if state["stop"]:
                break
            rows = dec.feed(ts, cid, data)
            if src.log is not None:
                now = time.monotonic()
                if t_wall0 is None:
                    t_wall0 = now
                due = t_wall0 + dec.t_last / a.speed
                if due > now:
                    time.sleep(due - now)
                arrival = max(due, now)
            else:
                arrival = time.monotonic()
            if rows:
                with ring.lock:
                    for r in rows:
                        ring.add(r, arrival)
    except UserError as exc:
        state["error"] = str(exc)
    except Exception as exc:   # the window reports it in one line
        state["error"] = "%s: %s" % (type(exc).__name__, exc)
    finally:
        state["done"] = True
        if isinstance(state.get("src"), Source):
            state["src"].close()


def cmd_scope(a, proto):
    if a.screenshot:
        check_output(a.screenshot, (".png",), "--screenshot")
    if not (a.window > 0 and a.speed > 0 and a.fps > 0):
        raise UserError("--window, --speed and --fps must be positive")
    panels = panels_of(a)
    if not os.environ.get("DISPLAY") and sys.platform.startswith("linux"):
        raise UserError("scope needs a display (DISPLAY is not set): run it on a desktop, "
                        "or headless under xvfb-run")
    import matplotlib
    try:
        matplotlib.use("TkAgg")
        import matplotlib.pyplot as plt
        plt.figure().clf()
        plt.close("all")
    except Exception as exc:
        raise UserError("scope: no window (matplotlib TkAgg: %s; apt-get install python3-tk)"
                        % str(exc).splitlines()[0])
    import numpy as np
    from .log import Source
    src = Source(a, proto)
    signals = [s for _, sigs in panels for s in sigs]
    ring = Ring(signals, a.window, a.rate)
    state = {"stop": False, "done": False, "error": None, "src": src}
    th = threading.Thread(target=reader, args=(a, proto, ring, state), daemon=True)

    fig, axes = plt.subplots(len(panels), 1, sharex=True, figsize=(10, 1.2 + 1.9 * len(panels)),
                             squeeze=False)
    axes = axes[:, 0]
    fig.canvas.manager.set_window_title("smactl scope: %s" % (a.candump or a.channel))
    lines = []
    colours = {}
    for ax, (label, sigs) in zip(axes, panels):
        for j, s in enumerate(sigs):
            c = COLOURS[j % len(COLOURS)]
            ln, = ax.plot([], [], color=c, lw=1.2, label=DERIVED.get(s, s))
            lines.append((ax, s, ln))
            colours.setdefault(label, []).append(c)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.4)
        ax.legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("Time (s)")
    closed = []
    fig.canvas.mpl_connect("close_event", lambda ev: closed.append(1))
    fig.tight_layout()
    plt.show(block=False)
    th.start()
    t0 = time.monotonic()
    period = 1.0 / a.fps
    drawn = 0
    lat = []
    last_k = -1
    end_wall = None if a.wall is None else t0 + a.wall
    while not closed:
        now = time.monotonic()
        if end_wall is not None and now >= end_wall:
            break
        if state["done"] and (a.screenshot or a.wall is not None) and ring.k == last_k:
            break
        snap, arrival, k = ring.snapshot()
        if k != last_k and k > 1:
            t = snap["t_s"]
            step = max(1, t.size // DRAW_POINTS)
            if step > 1:          # min/max per pixel-sized group: spikes stay
                m = (t.size // step) * step
                tt = np.repeat(t[:m:step], 2)
            for ax, s, ln in lines:
                if step > 1:
                    v = snap[s][:m].reshape(-1, step)
                    ln.set_data(tt, np.column_stack([np.fmin.reduce(v, axis=1),
                                                     np.fmax.reduce(v, axis=1)]).ravel())
                else:
                    ln.set_data(t, snap[s])
            for ax in axes:
                ax.relim()
                ax.autoscale_view(scalex=False)
            axes[-1].set_xlim(max(t[-1] - a.window, t[0]), max(t[-1], t[0] + 1e-3))
            fig.canvas.draw()
            fig.canvas.flush_events()
            drawn += 1
            if arrival is not None:
                lat.append(time.monotonic() - arrival)
            last_k = k
        else:
            fig.canvas.flush_events()
        rest = period - (time.monotonic() - now)
        if rest > 0:
            time.sleep(rest)
    state["stop"] = True
    el = time.monotonic() - t0
    if a.screenshot and not closed:
        import matplotlib.image as mpimg
        fig.canvas.draw()
        buf = np.asarray(fig.canvas.buffer_rgba()).copy()
        mpimg.imsave(a.screenshot, buf)
        h = buf.shape[0]
        boxes = []
        for ax, (label, sigs) in zip(axes, panels):
            bb = ax.get_window_extent()
            boxes.append({"panel": label, "signals": sigs, "colours": colours[label],
                          "x0": int(bb.x0), "x1": int(bb.x1),
                          "y0": int(h - bb.y1), "y1": int(h - bb.y0)})
        with open(os.path.splitext(a.screenshot)[0] + ".json", "w") as f:
            json.dump({"panels": boxes, "width": buf.shape[1], "height": h}, f, indent=1)
    plt.close(fig)
    th.join(timeout=2.0)
    if state["error"]:
        raise UserError(state["error"])
    dec = state.get("dec")
    src.report()
    lat_ms = sorted(x * 1e3 for x in lat)
    med = lat_ms[len(lat_ms) // 2] if lat_ms else float("nan")
    p95 = lat_ms[int(0.95 * (len(lat_ms) - 1))] if lat_ms else float("nan")
    print("%s scope: %d redraws in %.1f s = %.1f fps; latency frame -> drawn median %.0f ms, "
          "95 %% %.0f ms; %d rows, %d frames lost" % (
              PROG, drawn, el, drawn / el if el > 0 else 0.0, med, p95, ring.rows,
              dec.lost_total() if dec else 0))
    if ring.rows == 0 and dec is not None:
        warn(dec.absent_message())
        return 1
    return 0
