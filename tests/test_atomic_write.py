"""``_io.atomic_write`` under Ctrl-C: a file is complete or absent, and no temporary file is left."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

_SCRIPT = textwrap.dedent("""
    import os, signal, sys, tempfile
    from drakevia import _io
    from drakevia._interrupt import handle_sigint

    real = tempfile.mkstemp

    def mkstemp_then_ctrl_c(*args, **kwargs):  # Ctrl-C lands just after the file is made
        made = real(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGINT)
        return made

    _io.tempfile.mkstemp = mkstemp_then_ctrl_c
    with handle_sigint():
        try:
            _io.atomic_write(os.path.join(sys.argv[1], "plan.json"), lambda fh: fh.write("{}"))
        except KeyboardInterrupt:
            sys.exit(130)
    sys.exit(0)
""")


def test_ctrl_c_as_the_temporary_file_is_made_leaves_nothing(tmp_path):
    """Measured before: 1 run in 30 pressed at random left '.plan.json.XXXX.tmp' beside the outputs."""
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, str(tmp_path)], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(root)}, timeout=120)
    assert proc.returncode == 130, proc.stderr
    assert list(tmp_path.iterdir()) == []
