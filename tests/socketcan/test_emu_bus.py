#!/usr/bin/env python3
"""The emulated board on a real SocketCAN bus, driven by smactl and can-utils
exactly as a board is (docs/firmware.md "Processor in the loop").

Through tools/vm/run.sh (natively where this kernel has vcan, else in the
small qemu VM), on the CAN FD bus: `sma_emu run --can` runs the flashed image
(fig5.4's bed, booted disarmed, nothing but the bus driving it) while candump
records the bus; then `smactl cmd mode single`, `smactl cmd arm` (each waits
for the board's ACK), `smactl param get force.kp`, a `cansend` ESTOP, and the
board runs on until its duration ends. On the host, the checks:

  - smactl got "ok" for the mode and ARM, and the stored force.kp (70);
  - the candump log holds the board's heartbeats: DISARMED before the ARM,
    RUNNING in mode single after it, ESTOP (fault 12) after the cansend;
  - the board's own record of what it sent (--candump) and what candump saw
    on the bus hold the same heartbeat frames, byte for byte.

Usage: test_emu_bus.py (env SMA_EMU, SMA_ELF, SMA_BIN); --inside runs the
bus part (what run.sh calls). Exit 77 (CTest SKIP) when run.sh finds
neither vcan nor a VM.
"""

import os
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
SMACTL = os.path.join(REPO, "tools", "smactl", "smactl.py")
sys.path.insert(0, os.path.join(REPO, "tests", "support"))
from sma_pytest import candump_frames, vm_run  # noqa: E402
NODE = 1
HB_ID = (0x01 << 5) | NODE
DURATION_S = 8.0    # board time; under TCG the emulator runs at about 0.07x real time


def inside(out):
    iface = os.environ.get("SMA_CAN_FD", "vcan1")
    dump_f = open(os.path.join(out, "bus.log"), "w")
    dump = subprocess.Popen(["candump", "-L", "-r", str(8 << 20), iface], stdout=dump_f,
                            stderr=subprocess.DEVNULL)
    time.sleep(1.0)
    emu_out = open(os.path.join(out, "emu.txt"), "w")
    emu = subprocess.Popen([os.environ["SMA_EMU"], "run", "--elf", os.environ["SMA_ELF"],
                            "--bin", os.environ["SMA_BIN"], "--scenario", "fig5.4",
                            "--duration", "%g" % DURATION_S, "--can", iface, "--idle-shortcut",
                            "--quiet", "--candump", os.path.join(out, "board.log")],
                           stdout=emu_out, stderr=subprocess.STDOUT)
    # The board is up at its first heartbeat.
    subprocess.run(["candump", "-n", "1", "%s,%03X:7FF" % (iface, HB_ID)], timeout=120,
                   capture_output=True)
    time.sleep(0.5)
    res = {}
    for name, argv in (("mode", ["cmd", "mode", "single"]), ("arm", ["cmd", "arm"]),
                       ("param", ["param", "get", "force.kp"])):
        p = subprocess.run(["/usr/bin/python3", SMACTL, argv[0], "--channel", iface, "--fd",
                            "--timeout", "30"] + argv[1:], capture_output=True, text=True,
                           timeout=120)
        res[name] = (p.returncode, p.stdout.strip(), p.stderr.strip())
        with open(os.path.join(out, name + ".txt"), "w") as f:
            f.write("%d\n%s\n%s\n" % res[name])
    time.sleep(3.0)
    subprocess.run(["cansend", iface, "%03X#04" % ((0x10 << 5) | NODE)])  # command ESTOP
    try:
        emu.wait(timeout=600)
    except subprocess.TimeoutExpired:
        emu.send_signal(signal.SIGTERM)
        emu.wait(timeout=30)
    time.sleep(0.5)
    dump.send_signal(signal.SIGINT)
    dump.wait(timeout=10)
    dump_f.close()
    emu_out.close()
    return 0


def main():
    if "--inside" in sys.argv:
        return inside(os.environ["SMA_CAN_OUT"])
    out = os.environ.get("SMA_SOCKETCAN_OUT") or "/tmp/sma_emu_bus"
    os.makedirs(out, exist_ok=True)
    rc = vm_run("test_emu_bus", __file__, out, None, 900,
                {"SMA_VM_MEM_MB": "3072"})  # Unicorn's 1 GiB code buffer
    if rc == 77:
        return 77
    fails = []
    res = {}
    for name in ("mode", "arm", "param"):
        path = os.path.join(out, name + ".txt")
        res[name] = open(path).read().split("\n") if os.path.exists(path) else ["-1", "", ""]
        print("test_emu_bus: smactl %s: rc %s, %r" % (name, res[name][0], res[name][1]))
    if res["mode"][0] != "0" or not res["mode"][1].startswith("ok"):
        fails.append("smactl cmd mode single: no ok")
    if res["arm"][0] != "0" or not res["arm"][1].startswith("ok"):
        fails.append("smactl cmd arm: no ok")
    if res["param"][0] != "0" or "70" not in res["param"][1]:
        fails.append("smactl param get force.kp: not 70")
    bus = candump_frames(os.path.join(out, "bus.log")) if os.path.exists(os.path.join(out, "bus.log")) else []
    board = candump_frames(os.path.join(out, "board.log")) if os.path.exists(os.path.join(out, "board.log")) else []
    hb_bus = [d for _, i, d in bus if i == HB_ID]
    hb_board = [d for _, i, d in board if i == HB_ID]
    states = [(int(d[0:2], 16), int(d[2:4], 16), int(d[4:6], 16)) for d in hb_bus]
    print("test_emu_bus: %d frames on the bus, %d heartbeats (board's own record: %d); states %s" % (
        len(bus), len(hb_bus), len(hb_board), sorted(set(states))))
    # DISARMED (1), then RUNNING (3) in mode single (1), then ESTOP (5) fault 12.
    seq = []
    for s in states:
        key = (s[0], s[1] if s[0] == 3 else None, s[2] if s[0] == 5 else None)
        if not seq or seq[-1] != key:
            seq.append(key)
    want = [(1, None, None), (3, 1, None), (5, None, 12)]
    it = iter(seq)
    if not all(any(w == k for k in it) for w in want):
        fails.append("heartbeat states %s do not pass DISARMED, RUNNING single, ESTOP 12 in order" % seq)
    if not hb_bus or hb_bus != hb_board[:len(hb_bus)]:
        fails.append("the heartbeats on the bus are not the board's own (%d vs %d)" % (len(hb_bus), len(hb_board)))
    for f in fails:
        print("test_emu_bus: FAIL " + f)
    print("test_emu_bus: %s" % ("FAIL" if fails else "PASS"))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
