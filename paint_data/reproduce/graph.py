"""A graph of stages, each one command, cached by a hash of what it reads, resumable.

A :class:`Stage` is a command line whose placeholders name its directory (``{out}``) and the
directories of the stages it reads (``{table2}``: the ``table2`` stage's); those placeholders
*are* its dependencies. Its key hashes the command as written, the contents of the repository
files it names in ``inputs`` and the keys of its dependencies, so a change anywhere upstream
reruns everything downstream, and nothing else.

Layout of a reproduction directory::

    DIR/<stage>/               what the stage's command wrote
    DIR/<stage>/.pending.json  the key of a run in progress (or killed), when it started
    DIR/<stage>/stage.json     written last: key, seconds, commit, command (the stage is done)
    DIR/<stage>/log.txt        the command's output
    DIR/results/<stage>.json   the stage's results as data (see :mod:`.results`)

A stage whose ``stage.json`` holds its key is reused. A stage killed mid-way (SIGKILL
included) has only ``.pending.json``: rerunning continues in the same directory with the same
key (the commands reuse what they finished: a trained method, a collected episode) and
starts afresh under any other key. Commands run in child processes that the kernel kills
when the runner dies (Linux ``PR_SET_PDEATHSIG``); their own workers, which would outlive
them, carry the stage's directory in their environment (``PAINT_REPRODUCE_STAGE``). A runner
stopped by Ctrl-C or SIGTERM kills them itself; after a SIGKILL the next run kills whatever
of them is left before it touches that directory, so no writer of a killed run remains.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shutil
import signal
import string
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from paint_data.datasets.writer import write_json_atomic
from paint_data.errors import ConfigError
from paint_data.provenance import REPRODUCE_STAGE_ENV, file_sha256, git_commit

__all__ = ["Stage", "StageRun", "dependencies", "stage_keys", "run_graph", "order"]

DONE, PENDING, LOG = "stage.json", ".pending.json", "log.txt"


@dataclass(frozen=True)
class Stage:
    """One step of the reproduction.

    Attributes:
        name: the stage's name and directory (``[a-z0-9_]+``).
        argv: the command; ``{out}`` is this stage's directory, ``{NAME}`` another stage's
            (which makes that stage a dependency), ``{python}`` this interpreter.
        inputs: repository files (paths relative to the repository root) whose content the
            command reads: the shipped models, the pipeline script.
        about: one line: what the stage measures.
        resume_args: appended to the command when it continues a killed run of the stage
            whose directory holds ``resume_when`` (e.g. ``--resume`` once a dataset exists).
    """

    name: str
    argv: tuple[str, ...]
    inputs: tuple[str, ...] = ()
    about: str = ""
    resume_args: tuple[str, ...] = ()
    resume_when: str | None = None


@dataclass
class StageRun:
    """What happened to one stage in :func:`run_graph`: ``status`` is ``cached``, ``ran``,
    ``resumed`` or ``failed``; ``seconds`` the command's wall time, summed over the attempts a
    resumed stage took (a killed attempt: until its log's last write), the recorded one when
    cached."""

    name: str
    status: str
    seconds: float
    key: str


def dependencies(stage: Stage) -> list[str]:
    """The stages ``stage``'s command names, in order of first mention."""
    names = []
    for part in stage.argv:
        for _, field, _, _ in string.Formatter().parse(part):
            if field and field not in ("out", "python") and field not in names:
                names.append(field)
    return names


def order(stages: list[Stage]) -> list[Stage]:
    """``stages`` in an order where each comes after its dependencies; ConfigError names an
    unknown dependency or a cycle."""
    by_name = {s.name: s for s in stages}
    done: list[str] = []
    visiting: set[str] = set()

    def visit(name: str, chain: tuple[str, ...]) -> None:
        if name in done:
            return
        if name not in by_name:
            raise ConfigError(f"stage {chain[-1]!r} reads stage {name!r}, which does not exist")
        if name in visiting:
            raise ConfigError(f"stages form a cycle: {' -> '.join(chain + (name,))}")
        visiting.add(name)
        for dep in dependencies(by_name[name]):
            visit(dep, chain + (name,))
        visiting.discard(name)
        done.append(name)

    for stage in stages:
        visit(stage.name, ())
    return [by_name[name] for name in done]


def stage_keys(stages: list[Stage], root: Path) -> dict[str, str]:
    """Each stage's key: a hash of its command, its input files' contents (relative to
    repository ``root``) and its dependencies' keys."""
    keys: dict[str, str] = {}
    for stage in order(stages):
        missing = [p for p in stage.inputs if not (root / p).is_file()]
        if missing:
            raise ConfigError(f"stage {stage.name!r} reads {missing[0]}, which is not in "
                              f"{root}; run reproduce from a clone of the repository")
        record = {"argv": list(stage.argv),
                  "inputs": {p: file_sha256(root / p) for p in stage.inputs},
                  "deps": {d: keys[d] for d in dependencies(stage)}}
        keys[stage.name] = hashlib.sha256(json.dumps(record, sort_keys=True).encode()
                                          ).hexdigest()[:16]
    return keys


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def _die_with_parent() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _raise_on_sigterm(signum, frame):  # noqa: ARG001 - a signal handler's signature
    raise SystemExit(128 + signum)


def stage_processes(folder: Path) -> list[int]:
    """Pids of live processes started for the stage in ``folder`` (any depth: the command's
    own workers inherit its environment), read from ``/proc``; none where there is no
    ``/proc``."""
    marker = f"{REPRODUCE_STAGE_ENV}={folder}".encode() + b"\0"
    pids = []
    for entry in Path("/proc").glob("[0-9]*"):
        try:
            if marker in (entry / "environ").read_bytes() and int(entry.name) != os.getpid():
                pids.append(int(entry.name))
        except (OSError, ValueError):
            continue
    return pids


def kill_stage_processes(folder: Path, timeout_s: float = 10.0) -> None:
    """SIGKILL what is left of an earlier run of the stage in ``folder`` (the workers of a
    killed runner's command outlive it) and wait until it is gone."""
    deadline = time.monotonic() + timeout_s
    while (pids := stage_processes(folder)) and time.monotonic() < deadline:
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        time.sleep(0.1)


def _last_write(folder: Path) -> float:
    """The latest modification time (s since the epoch) of any file under ``folder``: a
    stage's own log may be written only when it starts, its commands' files all along."""
    times = [path.stat().st_mtime for path in folder.rglob("*")
             if path.is_file() and path.name != PENDING]
    return max(times, default=0.0)


def _prepare(stage: Stage, out: Path, key: str) -> str:
    """Make ``out`` ready to run ``stage`` under ``key``: ``cached``, ``resumed`` or ``ran``."""
    done = _read_json(out / DONE)
    if done is not None and done.get("key") == key:
        return "cached"
    kill_stage_processes(out)
    pending = _read_json(out / PENDING)
    if done is None and pending is not None and pending.get("key") == key:
        if "started" in pending:  # a killed attempt ran until its last write in ``out``
            spent = max(0.0, _last_write(out) - pending["started"])
            write_json_atomic(out / PENDING, {"key": key, "earlier_seconds": round(
                pending.get("earlier_seconds", 0.0) + spent, 1)})
        return "resumed"
    if out.exists():
        if done is None and pending is None and any(out.iterdir()):
            raise ConfigError(f"{out} exists and was not written by reproduce (no {DONE} or "
                              f"{PENDING}); it is left alone: choose another --out")
        shutil.rmtree(out)
    out.mkdir(parents=True)
    write_json_atomic(out / PENDING, {"key": key})
    return "ran"


def run_graph(stages: list[Stage], out: str | Path, root: str | Path, jobs: int = 1,
              only: list[str] | None = None, env: dict | None = None,
              on_event: Callable[[str, StageRun], None] | None = None,
              after_stage: Callable[[Stage, Path, float], None] | None = None
              ) -> list[StageRun]:
    """Run ``stages`` (``only`` and what they read, if given) into ``out``, ``jobs`` at a time.

    ``root`` is the repository (the commands run there); ``env`` extra environment of every
    command; ``on_event("start" | "end", run)`` reports progress; ``after_stage(stage, dir,
    seconds)`` runs in this process after each stage's command succeeds, before it is marked
    done (``seconds``: its wall time as ``stage.json`` records it). A failed command stops new
    stages from starting, lets running ones finish and raises ConfigError naming the stage and
    its log.
    """
    out, root = Path(out), Path(root)
    by_name = {s.name: s for s in stages}
    unknown = [n for n in (only or []) if n not in by_name]
    if unknown:
        raise ConfigError(f"unknown stage {unknown[0]!r}; stages: {', '.join(by_name)}")
    wanted = set(only or by_name)
    for stage in reversed(order(stages)):
        if stage.name in wanted:
            wanted.update(dependencies(stage))
    todo = [s for s in order(stages) if s.name in wanted]
    keys = stage_keys(todo, root)
    dirs = {s.name: (out / s.name).resolve() for s in stages}
    command_env = {**os.environ, **(env or {})}
    commit = git_commit()  # of the code the commands run
    runs: dict[str, StageRun] = {}
    running: dict[str, tuple[subprocess.Popen, float, str]] = {}
    failed: list[str] = []
    # `kill` (SIGTERM) stops the commands and their workers as Ctrl-C does, not the runner alone
    previous = (signal.signal(signal.SIGTERM, _raise_on_sigterm)
                if threading.current_thread() is threading.main_thread() else None)
    try:
        while len(runs) < len(todo):
            for stage in todo:
                if stage.name in runs or stage.name in running or failed or len(running) >= jobs:
                    continue
                if not all(runs.get(d) and runs[d].status != "failed"
                           for d in dependencies(stage)):
                    continue
                status = _prepare(stage, dirs[stage.name], keys[stage.name])
                if status == "cached":
                    recorded = _read_json(dirs[stage.name] / DONE) or {}
                    runs[stage.name] = StageRun(stage.name, "cached", recorded.get("seconds", 0.0),
                                                keys[stage.name])
                    if on_event:
                        on_event("end", runs[stage.name])
                    continue
                argv = [part.format(out=dirs[stage.name], python=sys.executable,
                                    **{d: dirs[d] for d in dependencies(stage)})
                        for part in stage.argv]
                if status == "resumed" and stage.resume_when and (
                        dirs[stage.name] / stage.resume_when).exists():
                    argv += list(stage.resume_args)
                pending = _read_json(dirs[stage.name] / PENDING) or {}
                write_json_atomic(dirs[stage.name] / PENDING, {**pending, "started": time.time()})
                log = open(dirs[stage.name] / LOG, "a")  # noqa: SIM115 - closed with the process
                log.write(f"$ {' '.join(argv)}\n")
                log.flush()
                process = subprocess.Popen(
                    argv, cwd=root, env={**command_env, REPRODUCE_STAGE_ENV: str(dirs[stage.name])},
                    stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                    preexec_fn=_die_with_parent)
                log.close()
                running[stage.name] = (process, time.perf_counter(), status)
                if on_event:
                    on_event("start", StageRun(stage.name, status, 0.0, keys[stage.name]))
            if not running:
                if failed:
                    break
                continue
            time.sleep(0.2)
            for name, (process, started, status) in list(running.items()):
                if process.poll() is None:
                    continue
                del running[name]
                seconds = time.perf_counter() - started + (
                    _read_json(dirs[name] / PENDING) or {}).get("earlier_seconds", 0.0)
                if process.returncode == 0:
                    try:
                        if after_stage:
                            after_stage(by_name[name], dirs[name], round(seconds, 1))
                    except Exception as error:  # noqa: BLE001 - reported as the stage's failure
                        with open(dirs[name] / LOG, "a") as log:
                            log.write(f"results: {type(error).__name__}: {error}\n")
                        process.returncode = 1
                if process.returncode == 0:
                    write_json_atomic(dirs[name] / DONE, {
                        "key": keys[name], "seconds": round(seconds, 1), "status": status,
                        "commit": commit, "argv": list(process.args),
                        "finished": time.strftime("%Y-%m-%dT%H:%M:%S")})
                    (dirs[name] / PENDING).unlink(missing_ok=True)
                    runs[name] = StageRun(name, status, seconds, keys[name])
                else:
                    runs[name] = StageRun(name, "failed", seconds, keys[name])
                    failed.append(name)
                if on_event:
                    on_event("end", runs[name])
    except BaseException:  # Ctrl-C, SIGTERM and the like: stop the commands, keep the finished
        for name, (process, _, _) in running.items():
            process.kill()
            process.wait()
            kill_stage_processes(dirs[name])
        raise
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
    if failed:
        tail = (dirs[failed[0]] / LOG).read_text().strip().splitlines()[-1:] or [""]
        raise ConfigError(f"stage {failed[0]!r} failed ({tail[0][:200]}); its output: "
                          f"{dirs[failed[0]] / LOG}; fix it and rerun (finished stages are "
                          "kept)")
    return [runs[s.name] for s in todo]
