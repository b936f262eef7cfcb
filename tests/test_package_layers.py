"""The ROS packages import one way (docs/architecture.md): test_manager may use the
cores of vessel_sim, bcmpc_ca and stl_monitor; those three import none of the other
project packages, only autosim_msgs in their nodes. Read from the sources with ast."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parent.parent / "ros2_ws" / "src"
PROJECT = ("vessel_sim", "bcmpc_ca", "stl_monitor", "test_manager")


def imported_packages(path: Path) -> set[str]:
    """The top-level packages ``path`` imports absolutely (relative imports stay inside)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    names = {alias.name for node in ast.walk(tree) if isinstance(node, ast.Import)
             for alias in node.names}
    names |= {node.module for node in ast.walk(tree)
              if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module}
    return {name.split(".")[0] for name in names}


@pytest.mark.parametrize("package", ["vessel_sim", "bcmpc_ca", "stl_monitor"])
def test_the_simulator_planner_and_monitor_import_no_other_project_package(package):
    sources = sorted((SRC / package / package).rglob("*.py"))
    assert sources
    found = [f"{path.relative_to(SRC)} imports {other}" for path in sources
             for other in sorted(imported_packages(path) & set(PROJECT)) if other != package]
    assert not found, "; ".join(found)
