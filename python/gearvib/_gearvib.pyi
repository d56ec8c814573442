"""Type stubs of the native module gearvib._gearvib (python/src/lib.rs)."""

from typing import Callable, List, Optional, Tuple

__version__: str

class GearvibError(Exception):
    """An error of gearvib: an invalid model (with its file, line, column and key), a refused
    option or a failed run; the message is the one the command line prints."""

def run(args: List[str], progress: Optional[Callable[[str, Optional[float], str], None]] = None) -> None:
    """Runs the gearvib command ``args`` (without the program name) in-process, the GIL
    released; Ctrl-C stops it and raises KeyboardInterrupt. ``progress(stage, fraction,
    detail)`` is called (GIL held) whenever the run's progress changed and once at its end:
    ``fraction`` 0 to 1, or ``None`` for a stage that does not know; an exception it raises
    stops the run and is raised."""

def validate(text: str, path: str, plausibility: bool = True) -> Tuple[str, List[str]]:
    """Validates model text as the file ``path``; returns (canonical TOML, warnings)."""

def set_number(text: str, key: str, value: float) -> str:
    """Sets the numeric key path ``key`` of model text to ``value`` (not validated)."""

def numeric_keys(text: str) -> List[str]:
    """The numeric key paths of model text."""
