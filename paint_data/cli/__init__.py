"""``paint-data``: the command line, a thin layer over the library.

Every error a user can cause prints one line (``error: ...``) and exits with status 2.
"""

from __future__ import annotations

import sys

import typer
from typer._click import exceptions as click_exceptions  # typer vendors click

from paint_data.cli import (  # noqa: F401 (register the commands)
    bench_commands,
    data_commands,
    estimator_commands,
    sim_commands,
)
from paint_data.cli.common import app, console
from paint_data.errors import PaintDataError

__all__ = ["app", "main"]


def main() -> None:
    """Console entry point: run the app, turning user errors into one line and exit 2."""
    try:
        code = app(standalone_mode=False)  # returns typer.Exit's code instead of exiting
        if isinstance(code, int) and code:
            sys.exit(code)
    except PaintDataError as error:
        console.print(f"[red]error:[/red] {error}", highlight=False, soft_wrap=True)
        sys.exit(2)
    except click_exceptions.UsageError as error:
        console.print(f"[red]error:[/red] {error.format_message()}", highlight=False,
                      soft_wrap=True)
        sys.exit(2)
    except typer.Abort:
        console.print("aborted")
        sys.exit(130)
    except typer.Exit as done:
        sys.exit(done.exit_code)
    except KeyboardInterrupt:
        console.print("interrupted: committed episodes are kept; rerun with --resume")
        sys.exit(130)
