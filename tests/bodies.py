"""The example bodies of ``sailcore.examples`` (built by the Rust core) as dicts of arrays,
for the NumPy reference model and the tests that edit a body's arrays."""

from __future__ import annotations

import numpy as np

from sailcore import examples

KEYS = ("nodes", "mass", "modes", "rotations", "omega", "area", "normals", "probes", "parents")


def arrays(body) -> dict:
    """The constructor arrays of a ModalBody (writable copies)."""
    out = {k: getattr(body, k) for k in KEYS}
    return {k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def boom_cross(**kw) -> dict:
    return arrays(examples.boom_cross(**kw))


def cantilever_beam(**kw) -> dict:
    return arrays(examples.cantilever_beam(**kw))
