"""The subcommand dispatcher: help, lazy imports, a clear error for a missing module."""

import pytest

from training import __main__ as cli


def test_help_lists_every_subcommand(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in ("record", "dataset", "train", "finetune", "export", "eval", "demo"):
        assert name in out


@pytest.mark.parametrize("name", ["record", "dataset", "train", "finetune", "export"])
def test_each_subcommand_has_help(name, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main([name, "--help"])
    assert exc.value.code == 0
    assert "usage: python -m training " + name in capsys.readouterr().out


def test_missing_module_is_a_clear_error(monkeypatch, capsys):
    monkeypatch.setitem(cli.SUBCOMMANDS, "eval", ("training.not_written_yet", "placeholder"))
    assert cli.main(["eval", "x"]) == 1
    err = capsys.readouterr().err
    assert "'eval' is not available" in err and "training.not_written_yet" in err


def test_a_broken_dependency_is_not_hidden(monkeypatch):
    """Only the subcommand's own module may be missing; its imports' errors surface."""
    import importlib

    def boom(name):
        raise ModuleNotFoundError("No module named 'somedep'", name="somedep")

    monkeypatch.setattr(importlib, "import_module", boom)
    with pytest.raises(ModuleNotFoundError, match="somedep"):
        cli.main(["train", "--help"])


def test_usage_error_exit_code(capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["train"])  # missing DATA and --out
    assert exc.value.code == 2
