"""The study's run folder (``study.py``): where each stage's files are."""

from __future__ import annotations

import sys
from pathlib import Path

from .study_config import Recipe


class StudyDir:
    """The run folder's layout."""

    def __init__(self, root: Path, *, fresh: bool = False) -> None:
        self.root = root
        self.fresh = fresh
        """``--fresh``: ignore the work already in the folder."""
        self.flights = root / "flights.json"
        self.result = root / "study.json"
        self.plot = root / "study.png"
        self.markdown = root / "STUDY.md"
        self.timings = root / "timings.json"
        self.config = root / "study_config.json"

    def demos(self, recipe: Recipe, j: int) -> Path:
        return self.root / "demos" / recipe.demo_key / f"set{j}"

    def set_dir(self, recipe: Recipe, j: int) -> Path:
        return self.root / recipe.name / f"set{j}"

    def train_dir(self, recipe: Recipe, j: int) -> Path:
        """Where the set's policy was trained: the row's own folder, or for a ``policy_of``
        row the folder of the recipe whose training it shares."""
        return self.root / (recipe.policy_of or recipe.name) / f"set{j}"

    def dataset(self, recipe: Recipe, j: int) -> Path:
        """The set's demonstrations as a dataset (DAgger: round 0's, before any relabelling)."""
        if recipe.dagger is not None:
            return self.train_dir(recipe, j) / "dagger" / "round0" / "dataset.npz"
        return self.train_dir(recipe, j) / "dataset.npz"

    def checkpoint(self, recipe: Recipe, j: int) -> Path:
        """The trained checkpoint (``policy_of``: the shared recipe's)."""
        if recipe.dagger is not None:
            return self.train_dir(recipe, j) / "dagger" / "policy.pt"
        return self.train_dir(recipe, j) / "policy.pt"

    def policy(self, recipe: Recipe, j: int) -> Path:
        """The row's policy as ``MODEL.pt``, whose ``MODEL.policy.npz`` beside it is the file
        the companion flies: the checkpoint itself, or for a ``policy_of`` row a name in the
        row's own folder (only its export is written there; the checkpoint stays shared)."""
        if recipe.policy_of is not None:
            return self.set_dir(recipe, j) / "policy.pt"
        return self.checkpoint(recipe, j)

    def policy_file(self, recipe: Recipe, j: int) -> Path:
        """The policy file the row's companion flies."""
        return self.policy(recipe, j).with_suffix(".policy.npz")


def python_m(*args: str) -> list[str]:
    return [sys.executable, "-m", *args]
