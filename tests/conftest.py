"""Shared fixtures: one recording of each preset object, computed once per test session."""

from __future__ import annotations

import os
import signal
import subprocess

os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

from icubwords_lib.cli.commands import main  # noqa: E402
from icubwords_lib.experiments.reproduce_settings import ReproduceSettings  # noqa: E402
from icubwords_lib.runs import pipeline  # noqa: E402
from icubwords_lib.sim.objects import OBJECT_NAMES  # noqa: E402
from icubwords_lib.sim.recording import run_trial  # noqa: E402


@pytest.fixture(scope="session")
def trials():
    """A scripted 30-cycle trial of every preset object (sphere ... fixed-box), by name."""
    return {name: run_trial(name) for name in OBJECT_NAMES}


def _default_ctrl_c() -> None:
    """In the child, before it runs: SIGINT and SIGTERM neither ignored nor blocked."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})


def popen_with_ctrl_c(cmd: list[str], **kwargs) -> subprocess.Popen:
    """``subprocess.Popen(cmd, **kwargs)`` with Ctrl-C's default action, as when started from a terminal.

    A shell without job control (CI, ``nohup ... &``) starts its background jobs, and so a pytest
    run in one, with SIGINT ignored, an ignored signal stays ignored in child processes, and a
    blocked one stays blocked: without this, a test that sends SIGINT could wait forever.
    """
    return subprocess.Popen(cmd, preexec_fn=_default_ctrl_c, **kwargs)


def signal_state(pid: int) -> str:
    """The signal masks of process ``pid`` as Linux shows them (blocked, ignored, caught), for a message."""
    try:
        with open(f"/proc/{pid}/status") as f:
            return " ".join(line.strip() for line in f if line.startswith(("SigBlk", "SigIgn", "SigCgt")))
    except OSError:
        return "(no /proc status)"


def run_main(capsys, args: list[str]) -> tuple[int, list[str]]:
    """Run the command line in-process: (exit status, the lines it wrote on stderr)."""
    try:
        code = main(args)
    except SystemExit as exc:  # argparse errors
        code = exc.code
    return int(code), capsys.readouterr().err.strip().splitlines()


#: A tiny reproduction: 2 controllers of 30 epochs, 1 trial per condition, 1 probe trial.
TINY = ReproduceSettings(replications=2, trials=1, probe_trials=1, max_epochs=30, quick=True)


@pytest.fixture(scope="session")
def tiny_run(tmp_path_factory):
    """The tiny reproduction, run once per session: (its folder, its Results). Do not write into it."""
    out = tmp_path_factory.mktemp("tiny-run")
    return out, pipeline.reproduce(out, TINY, workers=1, show_progress=False, log=lambda s: None)


@pytest.fixture
def displays(monkeypatch):
    """What the notebook would show, in order: every object passed to IPython's ``display``.

    As JupyterLab's inline backend does, the flush that ``ipywidgets.interactive`` runs before
    and after each widget callback also shows every figure still open in pyplot (and closes
    it), so a callback that leaves a figure open shows it twice. No figure is open at the start.
    """
    import ipywidgets.widgets.interaction as interaction
    import matplotlib.pyplot as plt

    shown: list[object] = []

    def display(*objs, **_kwargs):
        shown.extend(objs)

    def flush_open_figures():
        shown.extend(plt.figure(num) for num in plt.get_fignums())
        plt.close("all")

    plt.close("all")
    monkeypatch.setattr("IPython.display.display", display)
    monkeypatch.setattr(interaction, "display", display)
    monkeypatch.setattr(interaction, "show_inline_matplotlib_plots", flush_open_figures)
    return shown
