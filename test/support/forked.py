"""Run an entry point as its console script would, in a process forked from a clean fork server.

Forking the pytest process itself is fast but unsafe once rclpy has been initialised in it (a
test that runs a node in-process leaves DDS threads, and a fork keeps their locks, not the
threads: node rows then hung to their deadline when run after such a test). The fork server is
a fresh interpreter (multiprocessing's ``forkserver``) that imports the commands once and never
initialises rclpy, so every case still starts at once, from a state no other test has touched.
"""
from __future__ import annotations

import io
import multiprocessing
import os
import sys
import traceback
from pathlib import Path

_CONTEXT = None


def _context(preload: list[str]):
    global _CONTEXT
    if _CONTEXT is None:
        context = multiprocessing.get_context('forkserver')
        context.set_forkserver_preload(preload)
        _CONTEXT = context
    return _CONTEXT


def _load(entry: str):
    """``console:NAME`` (an installed console script's function) or ``module:function``."""
    kind, _, name = entry.partition(':')
    if kind == 'console':
        import importlib.metadata
        found = [ep for ep in importlib.metadata.entry_points(group='console_scripts')
                 if ep.name == name]
        if len(found) != 1:
            raise LookupError(f'no single console script {name!r} installed')
        return found[0].load()
    import importlib
    return getattr(importlib.import_module(kind), name)


def _child(entry: str, argv: list[str], prog: str, env: dict, out_path: str,
           err_path: str) -> None:
    """In the forked child: stdout/stderr to the files, ``sys.exit(function(argv))``, the exit
    status as the interpreter gives it (an uncaught exception: its traceback, status 1)."""
    code = 1
    try:
        out, err = os.open(out_path, os.O_WRONLY), os.open(err_path, os.O_WRONLY)
        os.dup2(out, 1)
        os.dup2(err, 2)
        sys.stdout = io.TextIOWrapper(os.fdopen(1, 'wb', closefd=False), line_buffering=True)
        sys.stderr = io.TextIOWrapper(os.fdopen(2, 'wb', closefd=False), line_buffering=True)
        os.environ.clear()
        os.environ.update(env)
        sys.argv = [prog, *argv]
        try:
            result = _load(entry)(argv)
            code = result if isinstance(result, int) else (0 if result is None else 1)
        except SystemExit as stop:
            code = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 1)
        except BaseException:  # noqa: BLE001 - the interpreter's own report of it
            traceback.print_exc()
            code = 1
        sys.stdout.flush()
        sys.stderr.flush()
    finally:
        os._exit(code)


def run_forked(entry: str, argv: list[str], *, prog: str, env: dict, out_path: Path,
               err_path: Path, deadline_s: float, preload: list[str]) -> int | None:
    """Exit status of the entry point run with argv; None if it was killed at the deadline."""
    out_path.write_bytes(b'')
    err_path.write_bytes(b'')
    process = _context(preload).Process(
        target=_child, args=(entry, list(argv), prog, dict(env), str(out_path), str(err_path)))
    process.start()
    process.join(deadline_s)
    if process.is_alive():
        process.kill()
        process.join()
        return None
    return process.exitcode
