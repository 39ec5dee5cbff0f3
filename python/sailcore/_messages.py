"""How a value appears in an error message (the one helper of scenario.py and structure.py)."""

from __future__ import annotations

from typing import Any

import numpy as np


def show(value: Any) -> str:
    """``value`` for a message, compactly: floats by repr, huge integers by their size, long
    reprs cut."""
    if isinstance(value, (float, np.floating)) and not isinstance(value, bool):
        return repr(float(value))
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and abs(int(value)).bit_length() > 64:
        return f"an integer of about {int(abs(int(value)).bit_length() * 0.30103) + 1} digits"
    try:
        text = repr(value)
    except ValueError:  # e.g. an integer too large to print
        return f"a {type(value).__name__}"
    return text if len(text) <= 80 else f"{text[:70]}... (a {type(value).__name__})"
