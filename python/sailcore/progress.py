"""Progress bars of long work, drawn by tqdm.

Every long call takes ``progress``: ``None`` (the default) shows a bar when someone is
watching -- standard error is a terminal, or the code runs in a Jupyter notebook (a widget
through ``tqdm.auto``) -- and never in non-interactive output (a log, a pipe, CI); ``True``
shows it anyway, ``False`` never; a callable ``f(fraction)`` receives the fraction done
instead of a bar.  A bar appears only once the work has lasted a second (tqdm's ``delay``),
so quick calls print nothing.

The fraction comes from Rust through the hook the interrupt poll uses
(``sailcore_core::Interrupt::progress``): the simulator reports the share of
``[t0, t_end]`` reached, a batch the share of all its runs' simulated time, the FE transient
``t / t_end``; the FE analysis (statics, eigensolver) knows no extent and reports NaN (the
bar shows the elapsed time).  The callable is called on the calling thread about every
50 ms (20 ms in a batch) while the work lasts; an exception it raises stops the work like
Ctrl-C.
"""

from __future__ import annotations

import contextlib
import math
import sys
from typing import Callable

__all__ = ["bar", "task", "interactive", "set_default", "Bar", "Scaled"]

#: What ``progress=None`` means: None (automatic: :func:`interactive`), True or False.
_DEFAULT = None


def set_default(value: bool | None) -> None:
    """Make ``progress=None`` mean ``value`` in this process (None: automatic, the default);
    the command line sets it from ``--progress`` and ``--quiet``."""
    global _DEFAULT
    if value not in (None, True, False):
        raise TypeError(f"invalid value: expected None, True or False, got {value!r}")
    _DEFAULT = value


def interactive(stream=None) -> bool:
    """Whether a person is watching ``stream`` (default ``sys.stderr``): a terminal, or a
    Jupyter kernel (ipykernel's ZMQ shell)."""
    stream = sys.stderr if stream is None else stream
    try:
        if stream is not None and stream.isatty():
            return True
    except (AttributeError, ValueError):  # a closed or odd stream
        pass
    shell = getattr(sys.modules.get("IPython"), "get_ipython", lambda: None)()
    return type(shell).__name__ == "ZMQInteractiveShell"


class Bar:
    """A tqdm bar fed with fractions: ``bar(fraction)`` moves it to ``fraction * total``
    (NaN: only the elapsed time); ``close(ok)`` ends it (at 100 % when ``ok``)."""

    def __init__(self, total: float | None, desc: str, unit: str):
        from tqdm.auto import tqdm

        self.total = None if total is None else float(total)
        fmt = "{l_bar}{bar}| {n:.4g}/{total:.4g} " + unit + " [{elapsed}<{remaining}]" if unit and total else None
        self._bar = tqdm(total=self.total, desc=desc, unit=unit or "it", delay=1.0, leave=True, file=sys.stderr,
                         dynamic_ncols=True, **({"bar_format": fmt} if fmt else {}))

    def __call__(self, fraction: float) -> None:
        if self.total is None or not math.isfinite(fraction):
            self._bar.update(0)  # the elapsed time (tqdm redraws at most every 0.1 s, after its delay)
            return
        n = min(max(fraction, 0.0), 1.0) * self.total
        self._bar.update(max(n - self._bar.n, 0.0))

    def close(self, ok: bool = True) -> None:
        """End the bar: at 100 % when ``ok`` (the work ended), as it stands otherwise."""
        if ok and self.total is not None and self._bar.n < self.total:
            self._bar.update(self.total - self._bar.n)
        self._bar.close()


class Scaled:
    """A fraction callback that maps its ``[0, 1]`` onto ``[start, stop]`` of ``target``'s
    (one piece of longer work: a variant of a scenario, the body builds of a sweep)."""

    def __init__(self, target: Callable[[float], None], start: float, stop: float):
        self.target, self.start, self.stop = target, start, stop

    def __call__(self, fraction: float) -> None:
        if math.isfinite(fraction):
            self.target(self.start + (self.stop - self.start) * min(max(fraction, 0.0), 1.0))
        else:
            self.target(math.nan)

    def close(self, ok: bool = True) -> None:
        """Report ``stop`` when ``ok`` (this piece of the work ended)."""
        if ok:
            self.target(self.stop)


class _Callback:
    """A user's callable behind the bar interface (``close`` does nothing)."""

    def __init__(self, f: Callable[[float], None]):
        self.f = f

    def __call__(self, fraction: float) -> None:
        self.f(fraction)

    def close(self, ok: bool = True) -> None:
        pass


def bar(progress=None, total: float | None = 1.0, desc: str = "", unit: str = ""):
    """What ``progress`` asks for: ``None`` for no bar, else a callable ``f(fraction)`` with
    ``close(ok)``: a :class:`Bar` of ``total`` (``None``: unknown extent) for ``True``, and
    for ``None`` when :func:`interactive`; the callable itself (wrapped) when one is given.
    ``TypeError`` naming ``progress`` for anything else."""
    if progress is None:
        progress = interactive() if _DEFAULT is None else _DEFAULT
    if progress is False:
        return None
    if progress is True:
        return Bar(total, desc, unit)
    if callable(progress):
        return progress if isinstance(progress, (Bar, Scaled, _Callback)) else _Callback(progress)
    raise TypeError(f"invalid progress: expected None, True, False or a callable f(fraction), got {type(progress).__name__}")


@contextlib.contextmanager
def task(progress=None, total: float | None = 1.0, desc: str = "", unit: str = ""):
    """``with task(progress, ...) as f:`` the :func:`bar` of ``progress`` (None when no bar),
    closed at the end: at 100 % when the block ends normally."""
    b = bar(progress, total, desc, unit)
    ok = False
    try:
        yield b
        ok = True
    finally:
        if b is not None:
            b.close(ok)
