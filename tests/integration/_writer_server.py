"""A warmed ``iicontrol`` command line that forks one writer per request (the fault and concurrency tests).

Started as ``python _writer_server.py WARM_ARGV_JSON``: imports iicontrol, runs ``WARM_ARGV`` once (so the
compiled kernels and the libraries are loaded), prints ``ready``, then answers JSON lines on stdin:

- ``{"op": "fork", "argv": [...], "gate": bool, "stderr": path}``: fork a child that runs
  ``iicontrol.cli.main(argv)`` with its stderr in ``path``; with ``gate`` the child first waits until
  ``{"op": "go", "pid": N}`` (so that a tracer can attach before it goes on); answers ``{"pid": N}``.
- ``{"op": "wait", "pid": N}``: wait for it; answers ``{"signal": S or null, "code": C or null}``.

Figures are replaced by a one-line text file per figure folder (drawing them is what takes time; their
files are written like every other file of the run directory). Each child is a separate process running
the command line's own ``main``, so a kill there is a kill of a real ``iicontrol run``.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path


def _figure_stub(_results, figures_dir, *_args, **_kwargs):
    folder = Path(figures_dir)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "figure.txt").write_text("figure\n")
    return []


def main() -> None:
    """Warm up, then serve fork and wait requests until stdin closes."""
    import iicontrol.experiments.common as common
    import iicontrol.plots.runs as runs
    from iicontrol.cli import main as cli_main

    runs.draw_run_figures = _figure_stub
    common.draw_comparison = lambda _scn, res, fdir, _title: _figure_stub(res, fdir)
    proto = os.fdopen(os.dup(1), "w")
    sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - the command line's tables go nowhere
    cli_main(json.loads(sys.argv[1]))
    print("ready", file=proto, flush=True)
    gates: dict[int, int] = {}  # pid -> write end of the pipe its child waits on
    for line in sys.stdin:
        request = json.loads(line)
        if request["op"] == "fork":
            gate = os.pipe() if request.get("gate") else None
            pid = os.fork()
            if pid == 0:
                err = os.open(request["stderr"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
                os.dup2(err, 2)
                if gate is not None:  # wait until the tracer has attached (a read: no call the tests count)
                    os.close(gate[1])
                    os.read(gate[0], 1)
                    os.close(gate[0])
                code = cli_main(request["argv"])
                sys.stderr.flush()
                os._exit(code if isinstance(code, int) else 0)
            if gate is not None:
                os.close(gate[0])
                gates[pid] = gate[1]
            answer = {"pid": pid}
        elif request["op"] == "go":
            os.write(gates[request["pid"]], b"g")
            os.close(gates.pop(request["pid"]))
            answer = {}
        else:
            _, status = os.waitpid(request["pid"], 0)
            answer = {
                "signal": os.WTERMSIG(status) if os.WIFSIGNALED(status) else None,
                "code": os.WEXITSTATUS(status) if os.WIFEXITED(status) else None,
            }
        print(json.dumps(answer), file=proto, flush=True)


if __name__ == "__main__":
    main()
