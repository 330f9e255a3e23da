"""Running the command line as a user does: a real subprocess, and its one-line errors."""

import os
import subprocess
import sys
from pathlib import Path

EXE = [sys.executable, "-c", "from paint_data.cli import main; main()"]
ROOT = Path(__file__).resolve().parents[1]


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


def run_in_process(*args, timeout=30):
    """``paint_data.cli.main`` with ``args`` in this process (no interpreter start: a few ms
    where a subprocess takes seconds), as a CompletedProcess. An exception escaping ``main``
    is what a user would see as a traceback: its text goes to stderr with status 1. Runs past
    ``timeout`` seconds are stopped the same way (SIGALRM)."""
    import io
    import signal
    import traceback
    from contextlib import redirect_stderr, redirect_stdout

    from paint_data.cli import main

    def expire(signum, frame):
        raise TimeoutError(f"paint-data {' '.join(args)} ran past {timeout} s")

    out, err, code = io.StringIO(), io.StringIO(), 0
    argv, previous = sys.argv, signal.signal(signal.SIGALRM, expire)
    sys.argv = ["paint-data", *args]
    signal.alarm(timeout)
    try:
        with redirect_stdout(out), redirect_stderr(err):
            main()
    except SystemExit as done:
        code = done.code if isinstance(done.code, int) else int(done.code is not None)
    except Exception:  # noqa: BLE001 - any escaping exception is a traceback to the user
        err.write(traceback.format_exc())
        code = 1
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        sys.argv = argv
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


def pipeline_refuses(script: str, option: str, value: str, out: Path) -> None:
    """``python pipelines/<script> OPTION VALUE --out OUT`` exits 2 with one last line naming
    the option, no traceback, and writes nothing at ``out``."""
    done = subprocess.run([sys.executable, f"pipelines/{script}", option, value, "--out",
                           str(out)], cwd=ROOT, capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr and not out.exists()
    assert option in done.stderr.splitlines()[-1]
