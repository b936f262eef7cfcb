"""The scenario library: scenario files looked up by name, and the registry over it.

``SCENARIOS`` maps a scenario name to its ``ScenarioSpec``; the names are
the file names (without ``.yaml``) of every scenario file under the library
folder, in any subfolder (``paper/case1_radial.yaml`` is
``case1_radial``). ``make_scenario(name, params)`` builds one. A file is
read when its name is first looked up and again only when it changes, so
importing the core never reads or fails on a file.

The library folder is, in this order:

1. ``$AUTOSIM_SCENARIOS``, if set (it must be a directory);
2. ``scenarios/`` of the source checkout this module runs from (the repo,
   and the Docker image, whose colcon install symlinks the sources);
3. ``share/vessel_sim/scenarios`` of the install prefix this module is
   installed in (a colcon install that copies instead of symlinking; the
   package's ``setup.py`` installs the library there).
"""
from __future__ import annotations

import os
from collections.abc import Iterator, Mapping
from pathlib import Path

from .errors import ScenarioError
from .scenario import Scenario
from .scenario_file import load_scenario_file
from .scenarios import ScenarioSpec

#: Environment variable naming the library folder.
LIBRARY_ENV = "AUTOSIM_SCENARIOS"

_HERE = Path(__file__).resolve()


def _candidates() -> list[tuple[Path, str]]:
    # <repo>/ros2_ws/src/vessel_sim/vessel_sim/core/library.py
    repo = _HERE.parents[5] if len(_HERE.parents) > 5 else None
    found = []
    if repo is not None and (repo / "ros2_ws" / "src" / "vessel_sim").is_dir():
        found.append((repo / "scenarios", "the source checkout"))
    # <prefix>/lib/pythonX.Y/site-packages/vessel_sim/core/library.py
    if len(_HERE.parents) > 5:
        found.append((_HERE.parents[5] / "share" / "vessel_sim" / "scenarios",
                      "the install prefix"))
    return found


def library_root() -> Path:
    """The library folder (see the module docstring); raises ScenarioError if none exists."""
    configured = os.environ.get(LIBRARY_ENV)
    if configured:
        path = Path(configured)
        if not path.is_dir():
            raise ScenarioError(f"${LIBRARY_ENV} = {configured!r} is not a directory; it must "
                                "name the scenario library folder")
        return path
    candidates = _candidates()
    for path, _ in candidates:
        if path.is_dir():
            return path
    tried = "; ".join(f"{path} ({where})" for path, where in candidates) or "nothing"
    raise ScenarioError(f"no scenario library found (tried {tried}); set ${LIBRARY_ENV} to "
                        "the scenarios/ folder")


class ScenarioLibrary(Mapping[str, ScenarioSpec]):
    """Read-only mapping name -> ScenarioSpec over the scenario files of a folder.

    ``root`` None means :func:`library_root`, resolved at each lookup (so
    ``$AUTOSIM_SCENARIOS`` may be set after import). Two files with the same
    name anywhere under the root are an error, as is a file whose ``name:``
    differs from its file name.
    """

    def __init__(self, root: str | Path | None = None) -> None:
        self._root = Path(root) if root is not None else None
        self._cache: dict[Path, tuple[tuple[int, int], ScenarioSpec]] = {}

    @property
    def root(self) -> Path:
        return self._root if self._root is not None else library_root()

    def paths(self) -> dict[str, Path]:
        """Every scenario name and its file, sorted by name."""
        root = self.root
        found: dict[str, Path] = {}
        for path in sorted(root.rglob("*.yaml")):
            if path.stem in found:
                raise ScenarioError(f"scenario name {path.stem!r} is defined twice in the "
                                    f"library {root}: {found[path.stem]} and {path}")
            found[path.stem] = path
        return dict(sorted(found.items()))

    def path(self, name: str) -> Path:
        """The file of scenario ``name``; raises ScenarioError listing the known names."""
        paths = self.paths()
        if name not in paths:
            raise ScenarioError(f"unknown scenario {name!r}; known scenarios: "
                                f"{', '.join(paths) or '(none)'} (library {self.root})")
        return paths[name]

    def __getitem__(self, name: str) -> ScenarioSpec:
        path = self.paths().get(name)
        if path is None:
            raise KeyError(name)
        stat = path.stat()
        stamp = (stat.st_mtime_ns, stat.st_size)
        cached = self._cache.get(path)
        if cached is not None and cached[0] == stamp:
            return cached[1]
        spec = load_scenario_file(path)
        if spec.name != name:
            raise ScenarioError(f"{path}: declares name {spec.name!r}, but library scenarios "
                                f"are looked up by file name; rename the file or set "
                                f"name: {name}")
        self._cache[path] = (stamp, spec)
        return spec

    def __iter__(self) -> Iterator[str]:
        return iter(self.paths())

    def __len__(self) -> int:
        return len(self.paths())


SCENARIOS = ScenarioLibrary()


def make_scenario(name: str, params: Mapping[str, float]) -> Scenario:
    """Build the library scenario ``name`` from ``params`` (every declared
    parameter, user units). Raises ScenarioError for an unknown scenario or a
    bad parameter, naming it and listing what is allowed."""
    try:
        spec = SCENARIOS[name]
    except KeyError:
        SCENARIOS.path(name)  # raises, listing the known names
        raise
    return spec.make(params)
