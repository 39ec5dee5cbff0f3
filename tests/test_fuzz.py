"""A bounded, seeded fuzz run: mutated scenarios (from the shipped ones) through the scenario
reader and the command line in-process, mutated body and result files through the loaders.
Deterministic (fixed seeds, a fixed number of cases); a failure prints the seed and case to
reproduce it.  Bad input must end in ScenarioError / InputError (status 2 and one line on
stderr for the CLI), never in another exception."""

from __future__ import annotations

import copy
import io as _io
import json
import math
import sys

import numpy as np
import pytest

from sailcore import InputError, ModalBody, Result, Simulator, SolarPressure, examples
from sailcore.cli import main
from sailcore.scenario import EXAMPLES_DIR, Scenario, ScenarioError, load_scenario, parse_scenario

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

SHIPPED = sorted(EXAMPLES_DIR.glob("*.toml"))
TEXTS = {p.stem: p.read_text() for p in SHIPPED}
DATA = {name: tomllib.loads(text) for name, text in TEXTS.items()}

#: Values that replace a field: wrong types, huge, tiny, non-finite, negative, empty.
VALUES = [-1, 0, 1, -1.0, 0.0, 1e308, -1e308, 1e-308, 5e-324, math.nan, math.inf, -math.inf, 10**18, -(10**18),
          10**40, True, False, "", "x", "true", "1.0", "tip9", "\x00", [], [1], [1.0, 2.0], [[1.0]], ["a", "b"],
          [math.nan] * 3, [0, 0, 0, 0], [1e308] * 4, {}, {"a": 1}, None, 3.5, 7, 2**63]


def paths(data, prefix=()):
    """Every (path, value) in a nested scenario dict."""
    out = []
    if isinstance(data, dict):
        for k, v in data.items():
            out.append((prefix + (k,), v))
            out += paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out.append((prefix + (i,), v))
            out += paths(v, prefix + (i,))
    return out


def mutate(data, rng):
    """``data`` with 1-3 mutations: drop a key, replace a value, flip its type, add a key."""
    data = copy.deepcopy(data)
    for _ in range(int(rng.integers(1, 4))):
        all_paths = paths(data)
        if not all_paths:
            data["x"] = 1
            continue
        path, value = all_paths[int(rng.integers(len(all_paths)))]
        parent = data
        for p in path[:-1]:
            parent = parent[p]
        key = path[-1]
        op = rng.integers(5)
        if op == 0:  # drop
            del parent[key]
        elif op == 1:  # any value
            parent[key] = copy.deepcopy(VALUES[int(rng.integers(len(VALUES)))])
        elif op == 2:  # flip the type
            if isinstance(value, bool):
                parent[key] = int(value)
            elif isinstance(value, int):
                parent[key] = float(value)
            elif isinstance(value, float):
                parent[key] = str(value) if rng.random() < 0.5 else -value * 10.0 ** int(rng.integers(-300, 300))
            elif isinstance(value, str):
                parent[key] = [value]
            elif isinstance(value, list):
                parent[key] = value[0] if value else 0
            else:
                parent[key] = [value]
        elif op == 3 and isinstance(parent, dict):  # an unknown key beside it
            parent[f"{key}_extra"] = 1
        elif op == 4 and isinstance(parent, list):  # a list one longer or shorter
            if rng.random() < 0.5 and parent:
                parent.pop()
            else:
                parent.append(copy.deepcopy(parent[-1]) if parent else 0)
        else:
            parent[key] = copy.deepcopy(VALUES[int(rng.integers(len(VALUES)))])
    return data


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise ValueError(f"no TOML for {v!r}")


def _toml_key(k) -> str:
    k = str(k)
    return k if k and all(c.isascii() and (c.isalnum() or c in "_-") for c in k) else json.dumps(k)


def to_toml(data: dict) -> str:
    """A scenario dict as TOML (inline tables; None has no TOML and raises ValueError)."""
    return "\n".join(f"{_toml_key(k)} = {_toml_value(v)}" for k, v in data.items()) + "\n"


def mutate_text(text: str, rng) -> bytes:
    data = bytearray(text.encode())
    for _ in range(int(rng.integers(1, 6))):
        op = rng.integers(5)
        i = int(rng.integers(len(data) + 1))
        if op == 0 and data:  # flip a byte
            data[min(i, len(data) - 1)] = int(rng.integers(256))
        elif op == 1:  # random bytes
            data[i:i] = rng.bytes(int(rng.integers(1, 20)))
        elif op == 2:  # cut a piece
            del data[i:i + int(rng.integers(1, 40))]
        elif op == 3:  # a value replaced by something odd
            odd = [b"nan", b"inf", b"-1", b"1e999", b"99999999999999999999", b'"x"', b"[]", b"{}", b"true", b"-0.0"]
            j = data.find(b"=", i)
            if j >= 0:
                end = data.find(b"\n", j)
                data[j + 1:end if end >= 0 else len(data)] = b" " + odd[int(rng.integers(len(odd)))]
        else:  # a line duplicated (a duplicate key or table)
            lines = data.split(b"\n")
            k = int(rng.integers(len(lines)))
            lines.insert(k, lines[k])
            data = bytearray(b"\n".join(lines))
    return bytes(data)


@pytest.mark.parametrize("seed", range(4))
def test_mutated_scenario_dicts(seed):
    rng = np.random.default_rng(1000 + seed)
    names = sorted(DATA)
    for case in range(400):
        name = names[case % len(names)]
        data = mutate(DATA[name], rng)
        try:
            sc = parse_scenario(data)
        except ScenarioError as exc:
            assert "\n" not in str(exc) and len(str(exc)) < 400, (seed, case, str(exc))
            continue
        except Exception as exc:  # pragma: no cover - the failure report
            raise AssertionError(f"seed {seed} case {case} ({name}): {type(exc).__name__}: {exc}\n{data!r}") from exc
        assert isinstance(sc, Scenario)
        try:
            sc.sample_times()
        except ScenarioError:
            pass


@pytest.mark.parametrize("seed", range(2))
def test_mutated_scenario_files(seed, tmp_path):
    rng = np.random.default_rng(2000 + seed)
    names = sorted(TEXTS)
    path = tmp_path / "fuzz.toml"
    for case in range(400):
        name = names[case % len(names)]
        path.write_bytes(mutate_text(TEXTS[name], rng) if case % 10 else rng.bytes(int(rng.integers(0, 300))))
        try:
            load_scenario(path)
        except ScenarioError as exc:
            assert "\n" not in str(exc), (seed, case, str(exc))
        except Exception as exc:  # pragma: no cover
            raise AssertionError(f"seed {seed} case {case} ({name}): {type(exc).__name__}: {exc}\n"
                                 f"{path.read_bytes()!r}") from exc


@pytest.fixture(scope="module")
def small_body(tmp_path_factory):
    path = tmp_path_factory.mktemp("fuzz") / "body.npz"
    examples.boom_cross(n_elements=2, n_modes=3).save(path)
    return path


def test_mutated_scenarios_through_the_cli(small_body, tmp_path, capsys):
    rng = np.random.default_rng(3000)
    names = sorted(TEXTS)
    path = tmp_path / "fuzz.toml"
    codes = []
    for case in range(200):
        name = names[case % len(names)]
        text = None
        while case % 4 and text is None:  # 3 in 4: a mutated dict written as TOML, 1 in 4: mutated text
            try:
                text = to_toml(mutate(DATA[name], rng)).encode()
            except ValueError:  # a None drawn: no TOML for it
                pass
        path.write_bytes(text if text is not None else mutate_text(TEXTS[name], rng))
        argv = ["run", str(path), "--body", str(small_body), "--t-end", "0.2", "-q"]
        try:
            code = main(argv)
        except BaseException as exc:  # pragma: no cover
            raise AssertionError(f"case {case} ({name}): main raised {type(exc).__name__}: {exc}\n"
                                 f"{path.read_bytes()!r}") from exc
        out = capsys.readouterr()
        codes.append(code)
        if code == 0:
            assert out.err == "" and out.out == "", (case, out)
        else:
            lines = out.err.strip().splitlines()
            assert code == 2, (case, out.err, path.read_bytes())
            assert len(lines) == 1 and lines[0].startswith("sailcore: error: "), (case, out.err)
    assert codes.count(2) > 40 and codes.count(0) > 10, codes  # the fuzz reaches both sides


def _npz_bytes(arrays: dict) -> bytes:
    buf = _io.BytesIO()
    np.savez(buf, **arrays)
    return buf.getvalue()


def _mutate_arrays(arrays: dict, rng) -> dict:
    arrays = dict(arrays)
    keys = sorted(arrays)
    for _ in range(int(rng.integers(1, 3))):
        k = keys[int(rng.integers(len(keys)))]
        op = rng.integers(6)
        a = arrays.get(k)
        if op == 0:
            arrays.pop(k, None)
        elif op == 1 and a is not None and a.size:
            a = np.array(a)
            if a.dtype.kind == "f":
                a.flat[int(rng.integers(a.size))] = [math.nan, math.inf, -1e308, -1.0][int(rng.integers(4))]
            elif a.dtype.kind in "iu":
                a.flat[int(rng.integers(a.size))] = int(rng.integers(-5, 10**6))
            arrays[k] = a
        elif op == 2 and a is not None:
            arrays[k] = np.asarray(a).reshape(-1)[: max(0, np.asarray(a).size - int(rng.integers(1, 4)))]
        elif op == 3:
            arrays[k] = np.array("text")
        elif op == 4 and a is not None:
            arrays[k] = np.asarray(a).astype(np.float32 if a.dtype.kind != "U" else "U1")
        else:
            arrays[k] = rng.standard_normal(tuple(int(n) for n in rng.integers(0, 4, size=int(rng.integers(0, 3)))))
    return arrays


@pytest.mark.parametrize("kind", ["body", "result"])
def test_mutated_npz_files(kind, tmp_path):
    rng = np.random.default_rng(4000 + (kind == "result"))
    if kind == "body":
        src = tmp_path / "src.npz"
        examples.boom_cross(n_elements=2, n_modes=2).save(src)
        loader = ModalBody.load
    else:
        src = tmp_path / "src.npz"
        Simulator(examples.boom_cross(n_elements=2, n_modes=2), loads=[SolarPressure()]).run(
            1.0, t_eval=[0.0, 0.5, 1.0]).save(src)
        loader = Result.load
    with np.load(src) as f:
        arrays = {k: f[k] for k in f.files}
    raw = src.read_bytes()
    path = tmp_path / "fuzz.npz"
    outcomes = {"loaded": 0, "refused": 0}
    for case in range(300):
        if case % 3 == 0:
            data = _npz_bytes(_mutate_arrays(arrays, rng))
        elif case % 3 == 1:  # bytes flipped, cut, inserted
            b = bytearray(raw)
            for _ in range(int(rng.integers(1, 6))):
                i = int(rng.integers(len(b)))
                op = rng.integers(3)
                if op == 0:
                    b[i] = int(rng.integers(256))
                elif op == 1:
                    del b[i:i + int(rng.integers(1, 64))]
                else:
                    b[i:i] = rng.bytes(int(rng.integers(1, 64)))
            data = bytes(b)
        else:
            data = raw[: int(rng.integers(0, len(raw)))]
        path.write_bytes(data)
        try:
            loader(path)
            outcomes["loaded"] += 1
        except InputError as exc:
            assert str(exc).startswith(str(path)) and "\n" not in str(exc), (case, str(exc))
            outcomes["refused"] += 1
        except Exception as exc:  # pragma: no cover
            raise AssertionError(f"{kind} case {case}: {type(exc).__name__}: {exc}") from exc
    assert outcomes["refused"] > 100


#: The size mutations that found the three aborts of issue 21 (a failed allocation killed
#: the interpreter with SIGABRT): a boom cross of 30000-100000 elements per boom (inside the
#: reader's limit), millions of output samples under the 1e7-sample limit.
SIZE_MUTATIONS = [
    {"body": {"kind": "boom_cross", "n_modes": 3, "parameters": {"n_elements": 100000}}},
    {"body": {"kind": "boom_cross", "n_modes": 3, "parameters": {"n_elements": 30000, "in_plane": True}}},
    {"integrator": {"t_end": 4.0}, "output": {"dt": 5e-7}},
    {"integrator": {"t_end": 1e7}, "output": {"dt": 1.0}},
]


@pytest.mark.parametrize("mutation", range(len(SIZE_MUTATIONS)))
def test_size_mutations_are_refused_not_aborted(mutation):
    data = copy.deepcopy(DATA["boom_cross"])
    for section, values in SIZE_MUTATIONS[mutation].items():
        data[section] = {**data.get(section, {}), **values} if section != "body" else values
    sc = parse_scenario(data)
    with pytest.raises((InputError, ScenarioError), match="too large"):
        sc.run()
