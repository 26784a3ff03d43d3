"""Commands test, probe and reproduce: bad arguments get one line and exit status 2."""

from __future__ import annotations

import pytest

from icubwords_lib.cli.commands import main


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["test", "--controllers", "missing.npz", "--out", "{tmp}"], "missing.npz"),
        (["test", "--controllers", "x.npz", "--out", "{tmp}", "--workers", "0"], "from 1 to 64"),
        (["test", "--controllers", "x.npz", "--out", "{tmp}", "--trials", "-3"], "from 1 to 10,000"),
        (["probe", "--controllers", "x.npz", "--out", "{tmp}", "--seed", "-1"], "from 0 to 4,294,967,295"),
        (["reproduce", "--workers", "-1", "--out", "{tmp}"], "from 1 to 64"),
        (["reproduce", "--out", "/proc/icubwords-no"], "cannot be created"),
        (["reproduce", "--fast"], "unrecognized arguments: --fast"),
        (["reproduce", "--fixation", "eyes", "--out", "{tmp}"], "invalid choice: 'eyes'"),
    ],
)
def test_bad_arguments(args, fragment, tmp_path, capsys):
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    with pytest.raises(SystemExit) as exc_info:
        code = main(args)
        raise SystemExit(code)
    assert exc_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and fragment in err[0], err


def test_probe_needs_a_controller_choice(tmp_path, capsys):
    import numpy as np

    from icubwords_lib.learning.files import save_controllers
    from icubwords_lib.learning.network import init_params, stack_params
    from icubwords_lib.learning.training import synthetic_training_set, train_replications

    result = train_replications(synthetic_training_set(), 2, seed=0, max_epochs=2)
    save_controllers(tmp_path / "c.npz", result)
    assert main(["probe", "--controllers", str(tmp_path / "c.npz"), "--out", str(tmp_path)]) == 2
    assert "--controller" in capsys.readouterr().err
    assert (
        main(["probe", "--controllers", str(tmp_path / "c.npz"), "--out", str(tmp_path), "--controller", "5"])
        == 2
    )
    assert "does not exist" in capsys.readouterr().err
    del init_params, stack_params, np
