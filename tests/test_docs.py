"""The docstrings' examples run as written (the API site runs them too, `sphinx-build -b
doctest docs`), and every public name has a docstring that help() shows."""

import doctest
import importlib
import inspect

import pytest

import sailcore

MODULES_WITH_EXAMPLES = ["sailcore.files", "sailcore.result", "sailcore.scenario"]
PUBLIC_MODULES = ["sailcore", "sailcore.io", "sailcore.viewers", "sailcore.plotting", "sailcore.comparison",
                  "sailcore.sweeps", "sailcore.scenario", "sailcore.batch", "sailcore.interop", "sailcore.attitude", "sailcore.kinematics",
                  "sailcore.examples", "sailcore.files", "sailcore.progress", "sailcore.result", "sailcore.simulator",
                  "sailcore.structure"]


@pytest.mark.parametrize("name", MODULES_WITH_EXAMPLES)
def test_docstring_examples_run(name):
    module = importlib.import_module(name)
    failures, tried = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert tried > 0 and failures == 0


def _undocumented():
    missing = []
    for m in PUBLIC_MODULES:
        module = importlib.import_module(m)
        for n in module.__all__:
            obj = getattr(module, n)
            if not (inspect.isclass(obj) or callable(obj)):
                continue
            if not (obj.__doc__ or "").strip():
                missing.append(f"{m}.{n}")
            if inspect.isclass(obj):
                for k, v in vars(obj).items():
                    if k.startswith("_"):
                        continue
                    if isinstance(v, (staticmethod, classmethod)):
                        v = v.__func__
                    if callable(v) or isinstance(v, property) or type(v).__name__ in (
                            "getset_descriptor", "method_descriptor", "classmethod_descriptor"):
                        if not (getattr(v, "__doc__", None) or "").strip():
                            missing.append(f"{m}.{n}.{k}")
    return sorted(set(missing))


def test_every_public_class_and_function_has_a_docstring():
    assert _undocumented() == []


def test_help_shows_the_docstrings_not_wrappers():
    text = pydoc_text(sailcore.Simulator(sailcore.examples.boom_cross(n_modes=2)).restore)
    assert "functools.partial" not in text and "Continue from ``checkpoint`` exactly" in text
    assert "restore(checkpoint" in text
    body_help = pydoc_text(sailcore.ModalBody)
    for word in ("parents", "normalize", "orthonormalize", "foreshortening path tree"):
        assert word in body_help


def pydoc_text(obj) -> str:
    import pydoc

    return pydoc.render_doc(obj, renderer=pydoc.plaintext)
