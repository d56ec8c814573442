"""Optional progress bars (tqdm) for the long calls, fed by the library's own progress.

The native ``_gearvib.run`` polls the run's progress while it waits for it (the GIL released
in between, Ctrl-C honoured) and calls ``progress(stage, fraction, detail)`` when it changed:
the stage's name (``condensing the drive …``, ``reducing housing `h```, ``simulating``,
``sweep``, ``map``), its share done from 0 to 1 (``None`` for a stage that shows elapsed time
only) and what the share is made of (``t = 0.0123 s``, ``12/60 points``, ``18/40 modes``).
:class:`Bars` draws one tqdm bar per stage. tqdm is optional: without it there are no bars.
"""

from __future__ import annotations

import sys
from typing import Callable, Optional

ProgressCallback = Callable[[str, Optional[float], str], None]


def _interactive() -> bool:
    """Whether a bar would be seen: stderr is a terminal, or the call runs in a Jupyter kernel."""
    try:
        if sys.stderr is not None and sys.stderr.isatty():
            return True
    except (AttributeError, ValueError):
        pass
    ipython = sys.modules.get("IPython")
    if ipython is None:
        return False
    try:
        shell = ipython.get_ipython()
    except Exception:
        return False
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def _tqdm():
    """``tqdm.auto.tqdm`` (a widget in a notebook, text on a terminal), or ``None`` without tqdm."""
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None
    return tqdm


class Bars:
    """One tqdm bar per stage of a run, in percent, with the stage's detail beside it.

    A bar that fails (a broken tqdm, a closed notebook) is dropped, never the run: only
    KeyboardInterrupt passes through (it stops the run as Ctrl-C does).
    """

    def __init__(self, tqdm):
        self._tqdm = tqdm
        self._bar = None
        self._stage: Optional[str] = None
        self._broken = False

    def __call__(self, stage: str, fraction: Optional[float], detail: str) -> None:
        if self._broken:
            return
        try:
            if stage != self._stage:
                self.close()
                self._stage = stage
                if fraction is None:
                    self._bar = self._tqdm(total=None, desc=stage, bar_format="{desc}: {elapsed}{postfix}", leave=True)
                else:
                    self._bar = self._tqdm(
                        total=100,
                        desc=stage,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}{postfix}",
                        leave=True,
                    )
            if fraction is not None:
                self._bar.n = round(100.0 * fraction, 2)
            if detail:
                self._bar.set_postfix_str(detail, refresh=False)
            self._bar.refresh()
        except Exception:
            self._broken = True

    def close(self) -> None:
        """Ends the current stage's bar."""
        bar, self._bar = self._bar, None
        if bar is not None:
            try:
                bar.close()
            except Exception:
                self._broken = True


def bars(progress: Optional[bool]) -> Optional[Bars]:
    """The bars of a call: ``progress=False`` none; ``True`` whenever tqdm is importable;
    ``None`` (the default) when tqdm is importable and the call runs in a notebook or on a
    terminal. Without tqdm: none, and no error (tqdm is not a dependency)."""
    if progress is False or (progress is None and not _interactive()):
        return None
    tqdm = _tqdm()
    return Bars(tqdm) if tqdm is not None else None
