"""A case process reused from case to case: ``python -m cosim.sweep.case_worker``.

Starting an interpreter and importing the master, fmpy and numpy cost about a second, more than
an all-native run of the paper scenario's work. So the local runner keeps one such process per
worker and hands it case after case: one JSON line on stdin per case (``{"folder": ...,
"timeout": ...}``), one JSON line back on stdout when the case has ended (``{"exit": code,
"retire": bool}``), the exit code being that of ``python -m cosim.sweep.case`` (0 completed, 1
not completed, 2 bad input). The case's own output (its messages, a C library's too: the file
descriptors are redirected) goes to the case folder's log, as for a case process of its own.

A case whose FMUs are all native leaves nothing behind in this process that the next case could
see: each run instantiates its FMUs anew from their own extracted copies. A PythonFMU FMU is not
so: pythonfmu imports its modules by name into this one interpreter (the module clash
``cosim.sweep.case`` avoids). So a worker that has loaded pythonfmu retires after that case
(``retire`` true) and the runner starts a fresh one for the next: a sweep on the Python builds
runs a process per case, as before, and one on the native builds reuses its processes.

SIGINT and SIGTERM during a case end its run cleanly at a step boundary, as in ``cosim run``;
an end of stdin ends the worker.
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

from cosim.fmu import pythonfmu_exit
from cosim.sweep import case
from cosim.sweep.runner import CASE_LOG


def run_logged(folder: Path, timeout) -> int:
    """Run the case in ``folder`` as ``python -m cosim.sweep.case`` would, its output to its log."""
    arguments = [str(folder), *(["--timeout", repr(timeout)] if timeout is not None else [])]
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(folder / CASE_LOG, "w", encoding="utf-8") as log:
        os.dup2(log.fileno(), 1)
        os.dup2(log.fileno(), 2)
        try:
            return case.main(arguments)
        except SystemExit as exc:  # argparse's refusal of its arguments
            return exc.code if isinstance(exc.code, int) else 2
        except Exception as exc:  # noqa: BLE001 -- a fault of the master: the case fails, the worker goes on
            print(f"cosim: error: {type(exc).__name__}: {exc}", file=sys.stderr)
            return 1
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            os.close(saved[0])
            os.close(saved[1])


def serve(requests=sys.stdin, replies=sys.stdout) -> None:
    """Run the case of every request line; reply to each; return at the end of the requests or
    after a case that loaded pythonfmu."""
    for line in requests:
        if not line.strip():
            continue
        request = json.loads(line)
        code = run_logged(Path(request["folder"]), request.get("timeout"))
        retire = "pythonfmu" in sys.modules
        replies.write(json.dumps({"exit": code, "retire": retire}) + "\n")
        replies.flush()
        if retire:
            return


def main() -> int:
    pythonfmu_exit.register()  # a case may load pythonfmu FMUs: release them before exit
    serve()
    return 0


if __name__ == "__main__":
    sys.exit(main())
