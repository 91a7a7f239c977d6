"""DAgger's documented ``python -m training`` steps run in the DAgger process
(``dagger.run_training_here``): the same weights as the command's own process, its log
lines and errors in the loop's log, and this process's logging left as it was."""

import logging
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from common.errors import BcpilotError
from training.experiments import dagger

REPO = Path(__file__).resolve().parents[3]


def _weights(path: Path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=True)["state_dict"]


def test_a_training_here_is_the_training_in_its_own_process(tmp_path, synth_dataset):
    data, _ = synth_dataset
    args = ["train", str(data), "--config", "configs/train/bcpilot.yaml", "--epochs", "2",
            "--seed", "5", "--no-progress"]  # fmt: skip
    own = subprocess.run([sys.executable, "-m", "training", *args, "--out", str(tmp_path / "a.pt")],
                         cwd=REPO, capture_output=True, text=True, timeout=300)  # fmt: skip
    assert own.returncode == 0, own.stderr[-2000:]
    root = logging.getLogger()
    before = (root.handlers[:], root.level)
    with open(tmp_path / "here.log", "w") as log:
        code = dagger.run_training_here([*args, "--out", str(tmp_path / "b.pt")], log)
    assert code == 0
    assert (root.handlers, root.level) == before  # this process's logging is untouched
    a, b = _weights(tmp_path / "a.pt"), _weights(tmp_path / "b.pt")
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    text = (tmp_path / "here.log").read_text()
    assert "INFO training.train: saved" in text  # its log lines, in the command's format
    assert [ln for ln in own.stderr.splitlines() if "saved" in ln][0].split(": ", 1)[1].replace(
        "a.pt", "b.pt").replace("a.policy", "b.policy") in text  # fmt: skip


def test_a_failing_step_here_names_its_log(tmp_path, monkeypatch):
    cmd = [sys.executable, "-m", "training", "train", str(tmp_path / "missing.npz"), "--out",
           str(tmp_path / "m.pt"), "--no-progress"]  # fmt: skip
    with (
        open(tmp_path / "d.log", "w") as log,
        pytest.raises(BcpilotError, match=r"exit \d+ from .*d\.log"),
    ):
        dagger._run(cmd, log)  # fmt: skip
    assert "missing.npz" in (tmp_path / "d.log").read_text()
    assert not (tmp_path / "m.pt").exists()
    with open(tmp_path / "e.log", "w") as log:  # argparse's own error and exit code
        assert dagger.run_training_here(["train", "--no-such-flag"], log) == 2
    assert "error: the following arguments are required" in (tmp_path / "e.log").read_text()

    import training.train

    def boom(_args):
        raise RuntimeError("a bug in the step")

    monkeypatch.setattr(training.train, "run", boom)
    with open(tmp_path / "f.log", "w") as log:  # an exception: its traceback, exit 1
        assert dagger.run_training_here(["train", "x.npz", "--out", "y.pt"], log) == 1
    text = (tmp_path / "f.log").read_text()
    assert "Traceback" in text and "RuntimeError: a bug in the step" in text


def test_other_commands_still_run_as_processes(tmp_path):
    with open(tmp_path / "g.log", "w") as log:
        dagger._run([sys.executable, "-c", "print('from a child')"], log)
        with pytest.raises(BcpilotError, match="exit 3"):
            dagger._run([sys.executable, "-c", "raise SystemExit(3)"], log)
    assert "from a child" in (tmp_path / "g.log").read_text()
