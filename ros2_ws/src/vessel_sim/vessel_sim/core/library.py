"""The scenario library: scenario files looked up by name, and the registry over it.

``SCENARIOS`` maps a scenario name to its ``ScenarioSpec``; the names are
the file names (without ``.yaml``) of every scenario file under the library
folder, in any subfolder (``paper/case1_radial.yaml`` is
``case1_radial``). ``make_scenario(name, params)`` builds one, and
``make_scenario(name, params, source=text)`` builds it from a scenario
file's text instead (what the test manager sends with every run), so a
scenario need not be in any library. A file is read when its name is first
looked up and again only when it changes, so importing the core never reads
or fails on a file; a text is compiled once (``spec_from_source``).

``scenario_path(reference, base)`` is how an input file names a scenario:
a library name, or a path to a scenario file (relative to ``base``).

The library folder is, in this order:

1. ``$AUTOSIM_SCENARIOS``, if set (it must be a directory);
2. ``scenarios/`` of the source checkout this module runs from (the repo,
   and the Docker image, whose colcon install symlinks the sources);
3. ``share/vessel_sim/scenarios`` of the install prefix this module is
   installed in (a colcon install that copies instead of symlinking; the
   package's ``setup.py`` installs the library there).
"""
from __future__ import annotations

import functools
import os
from collections.abc import Iterator, Mapping
from pathlib import Path

from .errors import ScenarioError
from .scenario import Scenario
from .scenario_file import load_scenario_file, parse_scenario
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


#: Distinct scenario texts kept compiled (a campaign uses one per case).
_COMPILED_TEXTS = 64


@functools.lru_cache(maxsize=_COMPILED_TEXTS)
def spec_from_source(text: str, source: str) -> ScenarioSpec:
    """``parse_scenario(text, source)``, compiled once per distinct text and
    source (a run sends the same text again and again). Raises ScenarioFileError."""
    return parse_scenario(text, source)


def is_path_reference(reference: str) -> bool:
    """Whether ``reference`` names a file (it has a folder part or a YAML suffix)
    rather than a library scenario."""
    return "/" in reference or os.sep in reference or reference.endswith((".yaml", ".yml"))


def scenario_path(reference: str, base: str | Path | None = None) -> Path:
    """The scenario file ``reference`` names: a path (``is_path_reference``;
    relative to ``base``, default the working directory; absolute allowed) or
    the name of a library scenario. Raises ScenarioError naming what is missing."""
    if not is_path_reference(reference):
        return SCENARIOS.path(reference)
    given = Path(reference).expanduser()
    path = given if given.is_absolute() or base is None else Path(base) / given
    if not path.is_file():
        where = "" if given.is_absolute() or base is None else \
            f" (relative to {Path(base)})"
        problem = ("is a directory" if path.is_dir() else "is not a regular file"
                   if path.exists() else "does not exist")
        raise ScenarioError(f"scenario file {reference!r}{where} {problem}: {path}")
    return path


def make_scenario(name: str, params: Mapping[str, float], *, source: str | None = None
                  ) -> Scenario:
    """Build scenario ``name`` from ``params`` (every declared parameter, user
    units): from ``source``, the text of its scenario file, when given (the
    text must declare ``name``), else from the library file of that name.
    Raises ScenarioError for an unknown scenario, a bad file or a bad
    parameter, naming it and listing what is allowed."""
    if source is not None:
        spec = spec_from_source(source, f"{name}.yaml")
        if spec.name != name:
            raise ScenarioError(f"the scenario text given for {name!r} declares name "
                                f"{spec.name!r}")
        return spec.make(params)
    try:
        spec = SCENARIOS[name]
    except KeyError:
        SCENARIOS.path(name)  # raises, listing the known names
        raise
    return spec.make(params)
