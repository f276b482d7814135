"""What the Python tests share (tests/tools, tests/socketcan, tests/sysid):
where the built sma_sim is, reading its CSV, and running smactl in process
with its output captured."""
import csv
import io
import os
import sys
from contextlib import redirect_stderr, redirect_stdout

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
for _d in (os.path.join(REPO, "proto"), os.path.join(REPO, "tools", "smactl")):
    if _d not in sys.path:
        sys.path.insert(0, _d)


def find_sim():
    """$SMA_SIM, else the host preset's build; None when neither runs."""
    for p in (os.environ.get("SMA_SIM"),
              os.path.join(REPO, "build", "host", "host_sim", "sma_sim")):
        if p and os.access(p, os.X_OK):
            return os.path.abspath(p)
    return None


def read_csv(path):
    """(header, rows as dicts keyed by the header)."""
    with open(path) as f:
        r = csv.reader(f)
        head = next(r)
        return head, [dict(zip(head, row)) for row in r]


def run_smactl(argv):
    """smactl.main(argv) in this process: (exit status, stdout, stderr)."""
    import smactl
    out, err = io.StringIO(), io.StringIO()
    with redirect_stdout(out), redirect_stderr(err):
        rc = smactl.main(argv)
    return rc, out.getvalue(), err.getvalue()


def candump_frames(path):
    """The frames of a candump log (`candump -l` or `-L`, sma_sim --candump):
    [(seconds, CAN id, data as hex)]. An FD frame's `ID##F DATA` loses its
    flags digit F; lines that are not frames are skipped."""
    out = []
    with open(path) as f:
        for line in f:
            p = line.split()
            if len(p) < 3 or "#" not in p[2]:
                continue
            cid, data = p[2].split("#", 1)
            if data.startswith("#"):
                data = data[2:]
            out.append((float(p[0].strip("()")), int(cid, 16), data))
    return out


def vm_run(name, script, out, record=None, timeout=480, env=None):
    """`script --inside` where the buses are (tools/vm/run.sh: natively with
    vcan, else in the qemu VM), its files in out. 77 where neither runs; 1,
    with one line on stderr, when it fails or leaves no `record` file in
    out; else 0."""
    import subprocess
    runner = os.path.join(REPO, "tools", "vm", "run.sh")
    if record is not None and os.path.exists(os.path.join(out, record)):
        os.unlink(os.path.join(out, record))
    rc = subprocess.call([runner, "--out", out, "--timeout", str(timeout), "--",
                          sys.executable, os.path.abspath(script), "--inside"],
                         env=dict(os.environ, **(env or {})))
    if rc == 77:
        return 77
    if rc != 0 or (record is not None and not os.path.exists(os.path.join(out, record))):
        sys.stderr.write("%s: error: the bus part exited %d without its record in %s\n"
                         % (name, rc, out))
        return 1
    return 0


def vm_main(name, script, inside, check, record, timeout):
    """The main of a bus test that runs sma_sim boards: `script --inside`
    runs inside(SMA_CAN_OUT) where the buses are; otherwise vm_run runs it
    there (skipped with SMA_SOCKETCAN_REUSE=1: the files of the last run are
    checked as they are) and check(out) reads its files. out is
    $SMA_SOCKETCAN_OUT, else /tmp/sma_<name without test_>."""
    if "--inside" in sys.argv:
        return inside(os.environ["SMA_CAN_OUT"])
    sim = find_sim()
    if sim is None:
        sys.stderr.write("%s: error: sma_sim not found (set SMA_SIM)\n" % name)
        return 1
    out = os.environ.get("SMA_SOCKETCAN_OUT") or "/tmp/sma_" + name.replace("test_", "", 1)
    os.makedirs(out, exist_ok=True)
    if os.environ.get("SMA_SOCKETCAN_REUSE") != "1":
        rc = vm_run(name, script, out, record, timeout, {"SMA_SIM": sim})
        if rc != 0:
            return rc
    return check(out)
