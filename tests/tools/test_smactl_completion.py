"""smactl's bash completion (python3-argcomplete, docs/smactl_api.md): the
completer answers as bash's `complete -F` would call it, through
argcomplete's environment protocol (COMP_LINE, COMP_POINT, _ARGCOMPLETE;
the candidates come back on file descriptor 8)."""
import os
import subprocess
import sys
import unittest

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SMACTL = os.path.join(REPO, "tools", "smactl", "smactl.py")


def complete(line):
    env = dict(os.environ, COMP_LINE=line, COMP_POINT=str(len(line)), _ARGCOMPLETE="1",
               _ARGCOMPLETE_IFS="\n")
    # as bash's completion function runs it: candidates on fd 8, debug on 9
    p = subprocess.run(["bash", "-c", '/usr/bin/python3 "$0" 8>&1 9>/dev/null', SMACTL],
                       env=env, stdin=subprocess.DEVNULL, capture_output=True, text=True)
    return p.returncode, [c.strip() for c in p.stdout.split("\n") if c.strip()]


class Completion(unittest.TestCase):
    def test_subcommand(self):
        rc, c = complete("smactl.py sco")
        self.assertEqual(rc, 0)
        self.assertEqual(c, ["scope"])
        rc, c = complete("smactl.py s")
        self.assertEqual(sorted(c), ["scan", "scope", "sysid"])

    def test_cmd_verbs(self):
        sys.path.insert(0, os.path.join(REPO, "tools", "smactl"))
        from smactl.command import VERBS
        rc, c = complete("smactl.py cmd ")
        self.assertEqual(rc, 0)
        for v in VERBS:
            self.assertIn(v, c)

    def test_option(self):
        rc, c = complete("smactl.py log --abs")
        self.assertEqual(rc, 0)
        self.assertEqual(c, ["--abs-time"])


if __name__ == "__main__":
    unittest.main()
