"""The repository a command line runs in: where its default inputs and outputs are,
and the environment of the processes it starts."""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Checkout:
    """The checkout at ``root``; ``env`` the environment the bench's processes run in
    (``scripts/autosim_env.py``'s ``runtime_env()``)."""

    root: Path
    env: Mapping[str, str]

    def campaign(self, name: str) -> Path:
        """The campaign file ``campaigns/<name>.yaml``."""
        return self.root / "campaigns" / f"{name}.yaml"

    @property
    def runs(self) -> Path:
        """Where new run folders go by default."""
        return self.root / "runs"

    @property
    def sources(self) -> Path:
        """The ROS packages' sources (``ros2_ws/src``)."""
        return self.root / "ros2_ws" / "src"

    @property
    def results(self) -> Path:
        """``docs/RESULTS.md``, whose generated blocks the studies replace."""
        return self.root / "docs" / "RESULTS.md"

    @property
    def ground_truths(self) -> Path:
        """The committed ground truths (``docs/results/ground_truth``)."""
        return self.root / "docs" / "results" / "ground_truth"

    @property
    def figures(self) -> Path:
        """The figures of docs/RESULTS.md (``docs/results/figures``)."""
        return self.root / "docs" / "results" / "figures"

    def relative(self, path: Path) -> str:
        """``path`` relative to the checkout when inside it, else as given."""
        try:
            return str(path.resolve().relative_to(self.root))
        except ValueError:
            return str(path)


__all__ = ["Checkout"]
