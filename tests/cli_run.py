"""Running the command line as a user does: a real subprocess, and its one-line errors."""

import os
import subprocess
import sys

EXE = [sys.executable, "-c", "from paint_data.cli import main; main()"]


def run(*args, env=None, cwd=None, timeout=300):
    return subprocess.run(EXE + list(args), capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})}, cwd=cwd)


def one_error_line(result, *needles, info_lines_allowed=False):
    """Exit status 2, one ``error:`` line on stderr holding every needle, no traceback."""
    assert result.returncode == 2, result.stderr
    lines = [line for line in result.stderr.strip().splitlines() if line.strip()]
    if info_lines_allowed:  # progress notes may precede the error
        lines = [line for line in lines if line.startswith("error:")]
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error:") and "Traceback" not in result.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]
