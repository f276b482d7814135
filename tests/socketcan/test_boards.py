#!/usr/bin/env python3
"""Boards on one bus (docs/protocol.md "Boards on a bus"): three of host_sim's
virtual boards on one real SocketCAN bus, and a node id set over CAN that
survives a reset.

Through tools/vm/run.sh (natively where this kernel has vcan, else in the
small qemu VM), on the classic bus (SMA_CAN_CLASSIC):

  three   `sma_sim run --can --node N` for N = 1, 2, 3 (fig6.22, each with
          its tlm_force stream at 100 Hz, the other 1 kHz streams off: three
          boards at full classic rates are more than TCG's two vCPUs keep
          in real time); `smactl scan`; `smactl param get can.node` at each
          node; 2 s more of streaming; candump records it all
  node    one board on a flash image (`--flash FILE --serial 4242`, no
          --node: the default node 1; the same light streams): `smactl param set can.node 9` and a
          calibration value (an uncalibrated board refuses a SAVE of
          nominal cal.* values, docs/calibration.md), `smactl config save`;
          the board stopped and started again on the same image, still
          without --node; `smactl scan`, `smactl param get can.node` at 9

On the host, the checks:
  - scan lists exactly nodes 1, 2, 3, each with the tree's VERSION, a
    build id and a serial (UID), the three serials distinct, state DISARMED;
  - each node answered its own param get with its own node;
  - candump holds heartbeats, tlm_force frames and the IDENTIFY answer
    (identify, uid_lo, uid_hi) from each of the three nodes, at the
    streams' rates (below);
  - after the restart the board answers at node 9 only (heartbeats from
    0x029, none from 0x021), scan finds it there with the same serial.

    SMA_SIM=build/host/host_sim/sma_sim /usr/bin/python3 tests/socketcan/test_boards.py
    [SMA_SOCKETCAN_OUT=DIR]

Exit 77 (CTest SKIP) when run.sh finds neither vcan nor a VM.
"""

import json
import os
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
SMACTL = os.path.join(REPO, "tools", "smactl", "smactl.py")
sys.path.insert(0, os.path.join(REPO, "proto"))
sys.path.insert(0, os.path.join(REPO, "tests", "support"))
from sma_pytest import candump_frames  # noqa: E402

NODES = (1, 2, 3)
NEW_NODE = 9
SERIAL = 4242
FORCE_DIV = 50          # tlm_force at 5000 / 50 = 100 Hz
STREAMS = "tlm_force=%d,tlm_power=0,tlm_pos=0" % FORCE_DIV
STREAM_S = 2.0          # streaming after the requests, all three boards up
HB_FUNC, FORCE_FUNC = 0x01, 0x08
IDENT_FUNCS = (0x0B, 0x1A, 0x1B)   # identify, uid_lo, uid_hi (protocol.yaml)


def _board(sim, iface, extra):
    argv = [sim, "run", "--scenario", "fig6.22", "--duration", "600", "--can", iface,
            "--can-mode", "classic", "--quiet"] + extra
    return subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def _stop(p):
    if p.poll() is None:
        p.send_signal(signal.SIGTERM)
    try:
        p.wait(timeout=30)
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()


def _up(iface, node, timeout=60):
    """The board's first heartbeat (candump -n 1 on its id): True, or
    False after timeout s."""
    try:
        r = subprocess.run(["candump", "-n", "1", "%s,%03X:7FF" % (iface, (HB_FUNC << 5) | node)],
                           capture_output=True, timeout=timeout)
        return r.returncode == 0
    except subprocess.TimeoutExpired:
        return False


def _smactl(argv, timeout=120):
    try:
        p = subprocess.run(["/usr/bin/python3", SMACTL] + argv, capture_output=True, text=True,
                           timeout=timeout)
        return {"argv": argv, "rc": p.returncode, "out": p.stdout, "err": p.stderr}
    except subprocess.TimeoutExpired:
        return {"argv": argv, "rc": "timeout", "out": "", "err": ""}


def _candump(out, name, iface):
    f = open(os.path.join(out, name + ".log"), "w")
    p = subprocess.Popen(["candump", "-L", "-r", str(8 << 20), iface], stdout=f,
                         stderr=subprocess.DEVNULL)
    time.sleep(1.0)   # bound before the boards start: their first frames are recorded
    return p, f


def _candump_stop(p, f):
    time.sleep(0.3)
    p.send_signal(signal.SIGINT)
    try:
        p.wait(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
    f.close()


def inside(out):
    sim = os.environ["SMA_SIM"]
    iface = os.environ.get("SMA_CAN_CLASSIC", "vcan0")
    res = {"three": {}, "node": {}}
    # --- three boards
    ev = res["three"]
    dump = _candump(out, "three", iface)
    boards = [_board(sim, iface, ["--node", str(n), "--stream", STREAMS]) for n in NODES]
    try:
        ev["up"] = [_up(iface, n) for n in NODES]
        time.sleep(0.5)
        ev["scan"] = _smactl(["scan", "--channel", iface])
        ev["get"] = {str(n): _smactl(["param", "--channel", iface, "--node", str(n),
                                      "--timeout", "5", "get", "can.node"]) for n in NODES}
        ev["stream_from"] = time.time()
        time.sleep(STREAM_S)
        ev["stream_to"] = time.time()
    finally:
        for b in boards:
            _stop(b)
        ev["sim_err"] = [b.stderr.read().decode(errors="replace")[-2000:] for b in boards]
        _candump_stop(*dump)
    # --- the node set over CAN, a reset, the board at the new node
    ev = res["node"]
    img = os.path.join(os.environ.get("TMPDIR", "/tmp"), "boards_node.img")
    if os.path.exists(img):
        os.unlink(img)
    flash = ["--flash", img, "--serial", str(SERIAL), "--stream", STREAMS]
    dump = _candump(out, "node", iface)
    try:
        b = _board(sim, iface, flash)
        try:
            ev["up_1"] = _up(iface, 1)
            ev["set_node"] = _smactl(["param", "--channel", iface, "--node", "1", "--timeout", "5",
                                      "set", "can.node", str(NEW_NODE)])
            ev["set_cal"] = _smactl(["param", "--channel", iface, "--node", "1", "--timeout", "5",
                                     "set", "cal.enc_zero", "12"])
            ev["save"] = _smactl(["config", "--channel", iface, "--node", "1", "--timeout", "5",
                                  "save"])
            ev["still_1"] = _smactl(["param", "--channel", iface, "--node", "1", "--timeout", "5",
                                     "get", "can.node"])
        finally:
            _stop(b)
        ev["restart_at"] = time.time()
        b = _board(sim, iface, flash)
        try:
            ev["up_new"] = _up(iface, NEW_NODE)
            ev["scan"] = _smactl(["scan", "--channel", iface])
            ev["get_new"] = _smactl(["param", "--channel", iface, "--node", str(NEW_NODE),
                                     "--timeout", "5", "get", "can.node"])
            time.sleep(0.5)
        finally:
            _stop(b)
            ev["sim_err"] = b.stderr.read().decode(errors="replace")[-2000:]
    finally:
        _candump_stop(*dump)
    with open(os.path.join(out, "boards.json"), "w") as f:
        json.dump(res, f, indent=1)
    return 0


def scan_rows(text):
    """smactl scan's table: {node: [columns]} (the header skipped)."""
    rows = {}
    for line in text.splitlines()[1:]:
        c = line.split()
        if c and c[0].isdigit():
            rows[int(c[0])] = c
    return rows


def check(out):
    import protocol
    proto = protocol.Protocol()
    with open(os.path.join(REPO, "VERSION")) as f:
        version = f.read().strip()
    with open(os.path.join(out, "boards.json")) as f:
        res = json.load(f)
    fails = []

    def expect(ok, what):
        print("test_boards: %s %s" % ("ok  " if ok else "FAIL", what))
        if not ok:
            fails.append(what)

    # --- three boards
    ev = res["three"]
    expect(all(ev["up"]), "three boards up (a heartbeat from each): %s" % ev["up"])
    print("test_boards: smactl scan (rc %s):\n%s%s" % (ev["scan"]["rc"], ev["scan"]["out"],
                                                     ev["scan"]["err"]))
    rows = scan_rows(ev["scan"]["out"])
    expect(ev["scan"]["rc"] == 0 and sorted(rows) == list(NODES),
           "scan lists nodes %s: %s" % (list(NODES), sorted(rows)))
    serials = [rows[n][3] for n in NODES if n in rows]
    expect(len(set(serials)) == len(NODES) and all(len(s) == 24 for s in serials),
           "three distinct 96-bit serials: %s" % serials)
    expect(all(rows[n][1] == version for n in NODES if n in rows) and len(rows) == 3,
           "each board's version is the tree's %s" % version)
    expect(all(len(rows[n][2]) == 8 and rows[n][2] != "?" and rows[n][4] == "DISARMED"
               for n in NODES if n in rows), "each has a build id and is DISARMED")
    for n in NODES:
        g = ev["get"][str(n)]
        expect(g["rc"] == 0 and g["out"].strip() == "can.node = %d" % n,
               "param get can.node at node %d answered from node %d: %r %s" % (
                   n, n, g["out"].strip(), g["err"].strip()))
    fr = candump_frames(os.path.join(out, "three.log"))
    t0, t1 = ev["stream_from"], ev["stream_to"]
    span = t1 - t0
    for n in NODES:
        hb = [t for t, i, _ in fr if i == (HB_FUNC << 5) | n and t0 <= t <= t1]
        force = [t for t, i, _ in fr if i == (FORCE_FUNC << 5) | n and t0 <= t <= t1]
        ident = sorted({i >> 5 for _, i, _ in fr if i & 0x1F == n and (i >> 5) in IDENT_FUNCS})
        # Rates from the streams (heartbeat 10 Hz, tlm_force 5000 / FORCE_DIV):
        # at least half of each over the window, an allowance for TCG's
        # scheduling of three real-time processes on two vCPUs (a board
        # that stops streaming sends nothing at all).
        hb_rate = proto.by_name["heartbeat"].rate_hz
        expect(len(hb) >= 0.5 * hb_rate * span,
               "node %d: %d heartbeats in %.1f s (>= %.0f)" % (n, len(hb), span,
                                                               0.5 * hb_rate * span))
        expect(len(force) >= 0.5 * 5000.0 / FORCE_DIV * span,
               "node %d: %d tlm_force frames in %.1f s (>= %.0f)" % (
                   n, len(force), span, 0.5 * 5000.0 / FORCE_DIV * span))
        expect(ident == sorted(IDENT_FUNCS), "node %d answered IDENTIFY with identify, uid_lo, "
               "uid_hi: funcs %s" % (n, ["0x%02x" % f for f in ident]))
    # --- the node survives a reset
    ev = res["node"]
    expect(ev["up_1"], "the fresh board answers at the default node 1")
    for k in ("set_node", "set_cal", "save"):
        expect(ev[k]["rc"] == 0, "smactl %s: rc %s %s %s" % (" ".join(ev[k]["argv"][-3:]),
                                                          ev[k]["rc"], ev[k]["out"].strip(),
                                                          ev[k]["err"].strip()))
    expect(ev["still_1"]["rc"] == 0 and ev["still_1"]["out"].strip() == "can.node = %d" % NEW_NODE,
           "before the reset the board still answers at node 1, can.node = %d live: %r" % (
               NEW_NODE, ev["still_1"]["out"].strip()))
    expect(ev["up_new"], "after the reset a heartbeat from node %d" % NEW_NODE)
    fr = candump_frames(os.path.join(out, "node.log"))
    after = [i for t, i, _ in fr if t > ev["restart_at"]]
    old_hb = sum(1 for i in after if i == (HB_FUNC << 5) | 1)
    new_hb = sum(1 for i in after if i == (HB_FUNC << 5) | NEW_NODE)
    expect(new_hb > 0 and old_hb == 0, "after the reset: %d heartbeats from node %d, %d from node 1"
           % (new_hb, NEW_NODE, old_hb))
    print("test_boards: smactl scan after the reset (rc %s):\n%s%s" % (
        ev["scan"]["rc"], ev["scan"]["out"], ev["scan"]["err"]))
    rows = scan_rows(ev["scan"]["out"])
    serial = rows[NEW_NODE][3] if NEW_NODE in rows else None
    expect(sorted(rows) == [NEW_NODE], "scan finds the board at node %d only: %s" % (
        NEW_NODE, sorted(rows)))
    # host_sim's UID has the serial as word 0 (hal/sim/hal_id_sim.h), the
    # last 8 of scan's 24 hex digits.
    expect(serial is not None and serial.endswith("%08X" % SERIAL),
           "its serial is still the one of --serial %d: %s" % (SERIAL, serial))
    g = ev["get_new"]
    expect(g["rc"] == 0 and g["out"].strip() == "can.node = %d" % NEW_NODE,
           "param get can.node at node %d: %r %s" % (NEW_NODE, g["out"].strip(), g["err"].strip()))
    print("test_boards: %s" % ("FAIL (%d)" % len(fails) if fails else "PASS"))
    return 1 if fails else 0


def main():
    from sma_pytest import vm_main
    return vm_main("test_boards", __file__, inside, check, "boards.json", 480)


if __name__ == "__main__":
    sys.exit(main())
