"""The exceptions of platoon: the Rust libraries' typed errors, with their fields.

``str(e)`` is the message the CLI prints (with its ``help:`` line); the
attributes say where the bad input is, so a notebook can point at it.
"""

from __future__ import annotations

from typing import Optional


class PlatoonError(Exception):
    """Base class of every platoon error.

    Attributes:
        message: the whole message, as the CLI prints it.
        help: how to fix it, when the library knows (also in the message).
    """

    def __init__(self, message: str, help: Optional[str] = None) -> None:
        super().__init__(message)
        self.message = message
        self.help = help


class ScenarioError(PlatoonError, ValueError):
    """A scenario that cannot be loaded: a TOML error, a bad field, a bad override,
    or a path / bundled name that is not there.

    Attributes:
        file: the source name (a path, ``bundled:<name>``, or ``from_toml``'s name).
        line, column: 1-based position in the file, or None (an override, or no file).
        key: the override key (``with_set``) to blame, or None.
        field: the dotted field (``attack[0].period``) to blame, or None.
    """

    def __init__(
        self,
        message: str,
        help: Optional[str] = None,
        file: Optional[str] = None,
        line: Optional[int] = None,
        column: Optional[int] = None,
        key: Optional[str] = None,
        field: Optional[str] = None,
    ) -> None:
        super().__init__(message, help)
        self.file = file
        self.line = line
        self.column = column
        self.key = key
        self.field = field


class PropertyError(PlatoonError, ValueError):
    """A property (a built-in name, a scenario property or a formula) that does not resolve.

    Attributes:
        formula: the text ``column`` refers to.
        column: 1-based character column in it.
        property: the named property whose formula it is, or None.
    """

    def __init__(
        self,
        message: str,
        help: Optional[str] = None,
        formula: Optional[str] = None,
        column: Optional[int] = None,
        property: Optional[str] = None,
    ) -> None:
        super().__init__(message, help)
        self.formula = formula
        self.column = column
        self.property = property


class SimError(PlatoonError):
    """A simulation that cannot run (an uncertain parameter, a diverged run, a trace too large)."""


class ReachError(PlatoonError):
    """A reachability question the engine cannot take, or a defect of the engine.

    Attributes:
        is_input: True when the question is at fault (an input error), False for
            an engine defect (a sampled run outside its own enclosure).
    """

    def __init__(self, message: str, help: Optional[str] = None, is_input: bool = True) -> None:
        super().__init__(message, help)
        self.is_input = is_input


class InputError(PlatoonError, ValueError):
    """A bad argument of a call (an option out of range, a bad ``vary``, an unknown attack)."""


__all__ = [
    "PlatoonError",
    "ScenarioError",
    "PropertyError",
    "SimError",
    "ReachError",
    "InputError",
]
