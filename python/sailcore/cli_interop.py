"""``sailcore import`` and ``sailcore export``: modes and decks of other FE programs.

    sailcore export --format calculix --out sail.inp [--pressure PA] [--n-modes N] [--set NAME=VALUE ...]
    sailcore export --format npz --out modes.npz [--body BODY.npz | --n-modes N]
    sailcore export --format fmu --out sail.fmu [--scenario S.toml | --body BODY.npz | --n-modes N] [--pressure PA]
    sailcore import [--format calculix] DECK.inp RESULTS.frd --out body.npz
    sailcore import [--format nastran] MODES.op2 [--bdf MODEL.bdf | --mass MASS.npy] --out body.npz
    sailcore import [--format npz] MODES.npz --out body.npz

A format is one entry of :data:`EXPORT_FORMATS` or :data:`IMPORT_FORMATS` (a help line, the
file suffixes it takes, the function that runs it): a new format is one more entry.
``import`` builds the ``ModalBody`` with ``orthonormalize=True`` (``--no-orthonormalize``
refuses modes that are not orthonormal on the lumped masses instead) and saves it.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Callable

__all__ = ["EXPORT_FORMATS", "IMPORT_FORMATS", "register"]


@dataclasses.dataclass(frozen=True)
class Format:
    """One file format of ``sailcore import``/``export``."""

    help: str
    suffixes: tuple
    run: Callable


def _value(text: str):
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _sail(settings: list):
    from .structure import SquareSail

    params = {}
    for item in settings or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise ValueError(f"--set: expected NAME=VALUE, got {item!r}")
        params[name.strip()] = _value(value.strip())
    return SquareSail(**params)


def _export_calculix(args) -> str:
    from .interop import write_calculix
    from .loads import PAPER_PRESSURE

    pressure = PAPER_PRESSURE if args.pressure is None else args.pressure
    path = write_calculix(args.out, _sail(args.set), pressure=pressure, n_modes=args.n_modes)
    return (f"CalculiX deck {path} (pretension, {pressure:g} Pa, {args.n_modes} prestressed modes); "
            f"run it with: ccx -i {path.with_suffix('')}")


def _body(args):
    """The body to export: ``--body FILE.npz``, else the sail of ``--set`` (default: the
    default sail) with ``--n-modes`` modes."""
    if args.body:
        from .body import ModalBody

        return ModalBody.load(args.body)
    from .structure import default_sail

    if args.set:
        return _sail(args.set).analyze(n_modes=args.n_modes).body
    return default_sail(args.n_modes)


def _export_npz(args) -> str:
    from .interop import write_modes_npz

    body = _body(args)
    path = write_modes_npz(args.out, body)
    return f"neutral modes file {path}: {body.n_nodes} nodes, {body.n_modes} modes"


def _export_vtk(args) -> str:
    from .files import load_result
    from .viewers import write_vtk

    if args.every < 1:
        raise ValueError(f"--every: expected an integer >= 1 (every N-th sample), got {args.every}")
    # a Result file, or one run of a run set (sailcore run --out): --formulation names it
    result = load_result(args.result, args.formulation) if args.result else None
    if result is not None and result.mesh is not None and not args.body:
        paths = write_vtk(args.out, None, result, stride=args.every)  # a full FE run carries its mesh
        return f"{len(paths)} VTK files in {args.out}: open result.pvd (the full FE run) in ParaView"
    paths = write_vtk(args.out, _body(args), result, stride=args.every)
    series = " and result.pvd (the run)" if result is not None else ""
    return f"{len(paths)} VTK files in {args.out}: open modes.pvd{series} in ParaView"


def _export_png(args) -> str:
    from .plotting import mode_shape_figures

    Path(args.out).mkdir(exist_ok=True)  # its parent must exist, as for vtk
    paths = mode_shape_figures(_body(args), args.out)
    return f"{len(paths)} mode-shape pictures in {args.out}"


def _export_fmu(args) -> str:
    from . import fmu

    if args.scenario:
        model = args.scenario
    else:
        from ._core import Model, SolarPressure

        model = Model(_body(args), loads=[SolarPressure(args.pressure)] if args.pressure is not None else [])
    path = fmu.build(model, args.out)
    return f"FMI 3.0 FMU {path} (model exchange and co-simulation; docs/integration.md)"


#: Formats of ``sailcore export`` (name -> Format); a suffix "" is a directory.
EXPORT_FORMATS: dict = {
    "calculix": Format("CalculiX input deck of the sail (.inp)", (".inp",), _export_calculix),
    "npz": Format("neutral modes .npz of a body (docs/formats.md)", (".npz",), _export_npz),
    "vtk": Format("VTK files for ParaView into a directory: the mesh, each mode, and with --result a run (needs sailcore[vtk])",
                  ("",), _export_vtk),
    "png": Format("one mode-shape picture per mode into a directory (needs matplotlib)", ("",), _export_png),
    "fmu": Format("FMI 3.0 FMU of a model (--scenario, or --body/--n-modes with --pressure as its constant solar pressure)",
                  (".fmu",), _export_fmu),
}


def _import_calculix(args):
    from .interop import read_calculix

    inputs = [Path(p) for p in args.inputs]
    decks = [p for p in inputs if p.suffix == ".inp"]
    frds = [p for p in inputs if p.suffix == ".frd"]
    if len(decks) != 1 or len(frds) != 1 or len(inputs) != 2:
        raise ValueError(f"import --format calculix: expected DECK.inp RESULTS.frd, got {' '.join(args.inputs)}")
    return read_calculix(decks[0], frds[0])


def _import_nastran(args):
    from .interop import read_nastran

    if len(args.inputs) != 1:
        raise ValueError(f"import --format nastran: expected one MODES.op2, got {' '.join(args.inputs)}")
    return read_nastran(args.inputs[0], bdf=args.bdf, mass=args.mass)


def _import_npz(args):
    from .interop import read_modes_npz

    if len(args.inputs) != 1:
        raise ValueError(f"import --format npz: expected one MODES.npz, got {' '.join(args.inputs)}")
    return read_modes_npz(args.inputs[0])


#: Formats of ``sailcore import`` (name -> Format); the suffixes pick the format when
#: ``--format`` is not given.
IMPORT_FORMATS: dict = {
    "calculix": Format("CalculiX deck (.inp) and frequency-step results (.frd)", (".frd", ".inp"), _import_calculix),
    "nastran": Format("NASTRAN SOL 103 results (.op2), needs sailcore[nastran]", (".op2",), _import_nastran),
    "npz": Format("neutral modes .npz (docs/formats.md)", (".npz",), _import_npz),
}


def _guess(inputs: list) -> str:
    suffixes = {Path(p).suffix for p in inputs}
    for name, fmt in IMPORT_FORMATS.items():
        if suffixes & set(fmt.suffixes):
            return name
    raise ValueError(f"import: cannot tell the format of {' '.join(inputs)}: pass --format "
                     f"({', '.join(IMPORT_FORMATS)})")


def _cmd_export(args) -> int:
    fmt = EXPORT_FORMATS[args.format]
    if Path(args.out).suffix not in fmt.suffixes:
        what = "directory (no suffix)" if fmt.suffixes == ("",) else f"{' or '.join(fmt.suffixes)} file"
        raise ValueError(f"--out: the {args.format} format writes a {what}, got {args.out!r}")
    if not 1 <= args.n_modes <= 10_000:
        raise ValueError(f"--n-modes: expected an integer from 1 to 10000, got {args.n_modes}")
    message = fmt.run(args)
    if not args.quiet:
        print(f"sailcore: {message}")
    return 0


def _cmd_import(args) -> int:
    if Path(args.out).suffix != ".npz":
        raise ValueError(f"--out: expected a .npz file (a ModalBody), got {args.out!r}")
    name = args.format or _guess(args.inputs)
    imported = IMPORT_FORMATS[name].run(args)
    body = imported.body(orthonormalize=not args.no_orthonormalize)
    body.save(args.out)
    if not args.quiet:
        print(f"sailcore: {imported.source}: {body!r} -> {args.out}")
        shift = body.frequency_shift
        for k, f in enumerate(body.frequencies_hz):
            moved = "" if shift is None else f" ({100 * shift[k]:+.3f} % from the given {body.given_omega[k] / (2 * math.pi):.6g} Hz)"
            print(f"  mode {k + 1}: {f:.6g} Hz{moved}")
    return 0


def register(sub) -> None:
    """Add ``import`` and ``export`` to the ``sailcore`` subcommands ``sub``."""
    exp = sub.add_parser("export", help="write the sail for another FE program, or modes as a neutral .npz",
                         description="Write a file for another program: "
                                     + "; ".join(f"{k}: {v.help}" for k, v in EXPORT_FORMATS.items()) + ".")
    exp.add_argument("--format", required=True, choices=sorted(EXPORT_FORMATS), help="the file format")
    exp.add_argument("--out", required=True, metavar="FILE", help="the file to write")
    exp.add_argument("--pressure", type=float, metavar="PA", help="pressure of the static step (default 9.12e-6 Pa)")
    exp.add_argument("--n-modes", type=int, default=10, metavar="N", help="number of modes (default 10)")
    exp.add_argument("--set", action="append", metavar="NAME=VALUE", help="a SquareSail parameter (repeatable)")
    exp.add_argument("--body", metavar="FILE.npz", help="npz, vtk, png: a saved ModalBody instead of the sail")
    exp.add_argument("--result", metavar="RUN.npz",
                     help="vtk: a saved Result, or the output of 'sailcore run --out', to write as a time series "
                          "(of --body's body; a full FE run carries its own mesh)")
    exp.add_argument("--formulation", metavar="NAME",
                     help="vtk: the run of a --result run set to write (e.g. foreshortening, conventional, full)")
    exp.add_argument("--every", type=int, default=1, metavar="N", help="vtk: write every N-th sample (and the last)")
    exp.add_argument("--scenario", metavar="SCENARIO.toml", help="fmu: the body, formulation and loads of a scenario (its first variant)")
    exp.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    exp.set_defaults(func=_cmd_export)
    imp = sub.add_parser("import", help="read modes of another FE program into a ModalBody (.npz)",
                         description="Read modes: " + "; ".join(f"{k}: {v.help}" for k, v in IMPORT_FORMATS.items())
                                     + ". The modes are re-solved on the lumped masses (orthonormalize=True).")
    imp.add_argument("inputs", nargs="+", metavar="FILE", help="the input files")
    imp.add_argument("--format", choices=sorted(IMPORT_FORMATS), help="the format (default: from the suffixes)")
    imp.add_argument("--out", required=True, metavar="FILE.npz", help="the ModalBody to write")
    imp.add_argument("--bdf", metavar="MODEL.bdf", help="nastran: the model, for CONM2 and element masses")
    imp.add_argument("--mass", metavar="MASS.npy", help="nastran: lumped masses, one per grid, kg")
    imp.add_argument("--no-orthonormalize", action="store_true",
                     help="refuse modes that are not orthonormal on the lumped masses")
    imp.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    imp.set_defaults(func=_cmd_import)
