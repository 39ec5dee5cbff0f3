"""The modal body: lumped-mass modal data of one flexible body (immutable).

``ModalBody`` is the Rust core's own object (``sailcore._core.ModalBody``): validated once
when built, shared by every model and simulator that uses it, and the very object that the
structural analysis returns.  Its arrays are read-only; ``save``/``load`` go through
``sailcore.io``.
"""

from ._core import MassProperties, ModalBody

__all__ = ["ModalBody", "MassProperties"]
