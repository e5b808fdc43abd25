"""Type stubs of the Rust extension module (see platoon/__init__.py for the documented API)."""

from os import PathLike
from typing import Any, List, Mapping, Optional, Tuple, Union

_RawTrace = Tuple[List[str], bytes]

class Scenario:
    """A loaded scenario: TOML text (a file, a bundled spec, a string) plus overrides.

    Immutable and picklable; loading happens when the object is made, so a bad
    file or override raises :class:`platoon.ScenarioError` with its line.
    """

    @staticmethod
    def load(path_or_name: Union[str, PathLike[str]]) -> Scenario:
        """A TOML file, or a bundled scenario by name (``paper/speed-plus-permanent``)."""
    @staticmethod
    def from_toml(text: str, name: str = "<string>") -> Scenario:
        """A scenario from its TOML text; ``name`` is what errors call it."""
    def with_set(self, overrides: Mapping[str, Union[float, int, bool, str]]) -> Scenario:
        """A new scenario with ``--set``-style overrides, e.g. ``{"attack1.value": 3.0}``."""
    @staticmethod
    def _restore(arg: str, source_name: str, text: str, sets: List[Tuple[str, str]]) -> Scenario: ...
    def __reduce__(self) -> Tuple[Any, Tuple[str, str, str, List[Tuple[str, str]]]]: ...
    @property
    def name(self) -> str:
        """The scenario's ``name`` field."""
    @property
    def source(self) -> str:
        """A path, ``bundled:<name>``, or the name given to ``from_toml``."""
    @property
    def text(self) -> str: ...
    @property
    def sets(self) -> List[Tuple[str, str]]:
        """The overrides applied, in order."""
    @property
    def semantics(self) -> str: ...
    @property
    def h(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def horizon(self) -> float: ...
    @property
    def attacks(self) -> List[str]: ...
    @property
    def cars(self) -> int: ...
    @property
    def properties(self) -> List[str]: ...

def specs() -> List[Tuple[str, str]]: ...
def spec_text(name: str) -> Optional[str]: ...
def simulate(
    scenario: Scenario, properties: Optional[List[str]] = None, stop_at_collision: bool = False
) -> Tuple[str, str, _RawTrace]: ...
def simulate_svg(scenario: Scenario, stop_at_collision: bool = False) -> str: ...
def verify(
    scenario: Scenario,
    properties: Optional[List[str]] = None,
    domain: str = "affine",
    max_splits: int = 64,
    timeout: Optional[float] = None,
    stealthy: bool = False,
) -> Tuple[str, List[Optional[_RawTrace]]]: ...
def threshold(
    scenario: Scenario,
    attack: Optional[str] = None,
    direction: Optional[str] = None,
    property: str = "no-collision",
    eps: float = 1e-3,
    max: Optional[float] = None,
    timeout: Optional[float] = None,
    stealthy: bool = False,
    tolerance: Optional[str] = None,
    gain: Optional[str] = None,
) -> Tuple[str, Optional[_RawTrace]]: ...
def worst(
    scenario: Scenario,
    property: str = "no-collision",
    stealthy: bool = False,
    domain: str = "affine",
    eps: float = 1e-3,
    max_splits: int = 64,
    timeout: Optional[float] = None,
) -> Tuple[str, Optional[_RawTrace]]: ...
def paper(semantics: str = "authors", eps: float = 1e-3) -> str: ...
def sweep(scenario: Scenario, vary: List[str], stop_at_collision: bool = False) -> str: ...
def grid_points(vary: List[str]) -> Tuple[List[str], List[List[float]]]: ...
def cells(
    scenario: Scenario,
    task: str,
    keys: List[str],
    points: List[List[float]],
    options: str = "{}",
    threads: int = 1,
) -> str: ...
