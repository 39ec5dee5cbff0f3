"""The ``sailcore`` command line: run a maneuver, plot it, list the sail's modes.

    sailcore run [SCENARIO] [--out results.npz|.csv] [--plot figure.png] [--probe NAME] [--dpi N]
    sailcore modes [--out FILE.npz]

With no scenario, ``run`` runs the translational maneuver (Fig. 4) on ``default_sail()``.
Errors in the input end the program with status 2 and one line on stderr.
"""

from __future__ import annotations

import argparse
import difflib
import math
import os
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from . import progress as _progress
from .scenario import EXAMPLES_DIR, ScenarioError, load_scenario, parse_scenario
from .loads import PAPER_PRESSURE
from .structure import default_sail

__all__ = ["main"]

#: The scenario ``sailcore run`` runs without one: maneuver 1 on the built-in sail
#: (``examples/translational.toml`` is the same scenario, commented).
DEFAULT_SCENARIO = {
    "name": "translational",
    "description": "translational maneuver (Fig. 4): 9.12e-6 Pa along body z",
    "body": {"kind": "default_sail", "n_modes": 3},
    "model": {"formulations": ["foreshortening", "conventional"], "stiffness": ["original"]},
    "loads": [{"type": "solar_pressure", "pressure": PAPER_PRESSURE, "varying": False}],
    "integrator": {"t_end": 400.0, "rtol": 1e-8, "atol": 1e-10},
    "output": {"dt": 0.5, "probes": ["tip1", "tip2", "tip3", "tip4"], "kind": "translational"},
}


class _UsageError(Exception):
    """A command-line error found by argparse (reported in one line, status 2)."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # argparse would print the usage and exit; main reports it
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def _shipped() -> list:
    return sorted(p.stem for p in EXAMPLES_DIR.glob("*.toml")) if EXAMPLES_DIR.is_dir() else []


def _shipped_path(arg: str) -> Path | None:
    """The shipped scenario that ``arg`` names when no such file exists here: ``NAME``,
    ``NAME.toml`` or ``examples/NAME.toml`` (the source tree's path, which works outside a
    checkout too: the scenarios ship inside the package, ``sailcore/scenarios``)."""
    path = Path(arg)
    if path.suffix not in ("", ".toml") or len(path.parts) > 2:
        return None
    if len(path.parts) == 2 and path.parts[0] != "examples":
        return None
    candidate = EXAMPLES_DIR / f"{path.stem}.toml"
    return candidate if candidate.is_file() else None


def _resolve_scenario(arg: str | None):
    if arg is None:
        return parse_scenario(DEFAULT_SCENARIO)
    path = Path(arg)
    if not path.exists():
        path = _shipped_path(arg) or path
    if not path.exists():
        names = _shipped()
        close = difflib.get_close_matches(path.stem, names, n=3, cutoff=0.6)
        hint = f"; did you mean {' or '.join(map(repr, close))}?" if close else ""
        shipped = f" (shipped scenarios: {', '.join(names)})" if names else ""
        raise ScenarioError(f"{arg}: no such scenario file{hint}{shipped}")
    return load_scenario(path)


def _check_output(opt: str, value: str | None, suffixes: tuple) -> None:
    """Refuse an output file the run could not write, before the run."""
    if value is None:
        return
    path = Path(value)
    if path.suffix not in suffixes:
        raise ScenarioError(f"{opt}: expected a {' or '.join(suffixes)} file, got {value!r}")
    folder = path.parent
    if not folder.is_dir():
        raise ScenarioError(f"{opt}: cannot write {value!r}: no such folder {str(folder)!r}")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ScenarioError(f"{opt}: cannot write {value!r}: folder {str(folder)!r} is not writable")
    if path.is_dir():
        raise ScenarioError(f"{opt}: cannot write {value!r}: it is a folder")


def _cmd_run(args) -> int:
    scenario = _resolve_scenario(args.scenario)
    if args.t_end is not None and not (math.isfinite(args.t_end) and args.t_end > 0):
        raise ScenarioError(f"--t-end: expected a finite number > 0 (s), got {args.t_end!r}")
    _check_output("--out", args.out, (".npz", ".csv"))
    _check_output("--plot", args.plot, (".png", ".pdf", ".svg"))
    _check_output("--compare", args.compare, (".png", ".pdf", ".svg"))
    if args.every < 1:
        raise ScenarioError(f"--every: expected an integer >= 1 (every N-th sample), got {args.every}")
    if args.vtk is not None:
        vtk = Path(args.vtk)
        if vtk.exists() and not vtk.is_dir():
            raise ScenarioError(f"--vtk: cannot write into {args.vtk!r}: not a folder")
        if not vtk.parent.is_dir():
            raise ScenarioError(f"--vtk: cannot write into {args.vtk!r}: no such folder {str(vtk.parent)!r}")
        from .viewers import require_meshio

        require_meshio()
    if args.compare and not any(v.formulation == "full" for v in scenario.variants):
        raise ScenarioError("--compare: needs the full FE model among model.formulations (add \"full\")")
    if args.body is not None and not Path(args.body).is_file():
        kind = ("it is a folder" if Path(args.body).is_dir() else
                "a device, a FIFO or a socket, not a regular file" if Path(args.body).exists() else "no such file")
        raise ScenarioError(f"--body: cannot read {args.body!r}: {kind}")
    if not 10 <= args.dpi <= 1200:
        raise ScenarioError(f"--dpi: expected an integer from 10 to 1200, got {args.dpi}")
    if args.plot or args.compare:  # fail before the runs, not after
        from .plotting import require_matplotlib

        require_matplotlib()
    # a bar on a terminal (or with --progress), never in a log or a pipe (sailcore.progress)
    show = bool(args.progress or (sys.stderr.isatty() and not args.quiet))
    _progress.set_default(show)
    cpu0 = time.process_time()
    if args.body is not None:
        from .body import ModalBody

        try:
            body = ModalBody.load(args.body)
        except OSError as exc:
            raise ScenarioError(f"--body: cannot read {args.body!r} ({exc.strerror or exc})") from None
        except ValueError as exc:  # InputError: the message names the file and what is wrong with it
            raise ScenarioError(f"--body: {exc}") from None
        body_label = f"body {Path(args.body).name}"
    else:  # the FE analysis shows its own bar on a terminal
        body = scenario.build_body()
        body_label = scenario.body_label()
    cpu_body = time.process_time() - cpu0
    probes = _plot_probes(scenario, body, args.probe)
    runs = scenario.run(body, t_end=args.t_end)
    if args.out:
        runs.save(args.out)
    if args.plot:
        _figure(scenario, runs, probes, body_label, args)
    if args.compare:  # the reduced runs against the full FE model (sailcore.comparison)
        from .comparison import comparison_figure

        for probe in probes:  # one figure per probe: FILE.png, FILE_tip3.png, ...
            comparison_figure(runs.results, kind=scenario.kind, probe=probe, angle_axis=scenario.output["angle_axis"],
                              title=f"{scenario.description or scenario.name}: reduced against full FE ({probe})",
                              path=_probe_path(args.compare, probe, probes), dpi=args.dpi)
    if args.vtk:  # every run side by side for ParaView: <key>.pvd (the full FE run on its own mesh)
        from .viewers import write_vtk

        keys = {v.label: v.key for v in scenario.variants}
        write_vtk(args.vtk, runs.body)
        for label, res in runs.results.items():
            write_vtk(args.vtk, runs.body, res, name=keys[label], stride=args.every, modes=False)
    if not args.quiet:
        _summary(scenario, runs, body_label, cpu_body, probes, args)
    return 0


def _probe_path(path: str, probe: str, probes: list) -> str:
    """The figure of ``probe``: ``path`` for the first, ``<stem>_<probe><suffix>`` after."""
    if probe == probes[0]:
        return path
    p = Path(path)
    return str(p.with_name(f"{p.stem}_{probe}{p.suffix}"))


def _plot_probes(scenario, body, chosen) -> list:
    """The probes to plot and summarise: ``--probe`` (repeatable; ``all``: every output
    probe of the scenario), by default the first output probe and every probe a point force
    acts on (the rotational maneuvers' loaded tip 3)."""
    output = list(scenario.output["probes"]) or ["tip1"]
    source = {}  # where a default probe came from, for the message
    if chosen:
        names = []
        for name in chosen:
            for n in (output if name == "all" else [name]):
                if n not in names:
                    names.append(n)
    else:
        names = output[:1]
        source[names[0]] = "output.probes[0]"
        for i, load in enumerate(scenario.loads):
            if load["type"] == "point_force" and isinstance(load["probe"], str) and load["probe"] not in names:
                names.append(load["probe"])
                source[load["probe"]] = f"loads[{i}].probe"
    for name in names:
        if name not in body.probes:
            close = difflib.get_close_matches(name, list(body.probes), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            if name in source:  # not given on the command line: name the scenario's field
                raise ScenarioError(f"{source[name]}: expected one of {sorted(body.probes)}, got {name!r}{hint}")
            raise ScenarioError(f"--probe: expected one of {sorted(body.probes)} or 'all', got {name!r}{hint}")
    return names


def _display_labels(scenario) -> dict:
    """Legend labels: the variant labels, with the stiffness named ("original": constant
    modal stiffness, "revised": from the stiffness table) when the scenario compares them."""
    if len({v.stiffness for v in scenario.variants}) < 2:
        return {v.label: v.label for v in scenario.variants}
    return {v.label: f"{v.formulation}, {v.stiffness}" for v in scenario.variants}


def _figure(scenario, runs, probes, body_label, args) -> None:
    from .plotting import maneuver_figure, rigid_acceleration

    names = _display_labels(scenario)
    results = {names.get(label, label): res for label, res in runs.results.items()}
    labels = list(results)
    difference = None
    if len(labels) == 2 and np.array_equal(results[labels[0]].t, results[labels[1]].t):
        difference = tuple(labels)
    accel = None
    if scenario.kind == "translational" and not any(l.get("varying") for l in scenario.loads):
        accel = rigid_acceleration(runs.body, scenario.resolve_loads(runs.body))
    maneuver_figure(results, kind=scenario.kind, probe=probes, angle_axis=scenario.output["angle_axis"],
                    title=f"{scenario.description or scenario.name}\n{body_label}, {runs.body.n_modes} modes",
                    path=args.plot, dpi=args.dpi, difference=difference, rigid_acceleration=accel)


def _signed_peak(y: np.ndarray) -> float:
    """The sample of largest magnitude, with its sign."""
    return float(y[np.argmax(np.abs(y))]) if len(y) else 0.0


def _summary(scenario, runs, body_label, cpu_body, probes, args) -> None:
    from .plotting import hub_angle, hub_displacement

    print(f"sailcore: {scenario.name}: {scenario.description or scenario.kind} — {body_label} "
          f"({runs.body.n_modes} modes, {runs.body.total_mass:.2f} kg), {runs.t_end:g} s simulated")
    if cpu_body > 0.05:
        print(f"  body built in {cpu_body:.2f} s CPU")
    names = _display_labels(scenario)
    width = max(len(n) for n in names.values()) if names else 28
    for label, res in runs.results.items():
        if scenario.kind == "rotational":
            axis = scenario.output["angle_axis"]
            hub = f"hub angle about {axis} {np.degrees(hub_angle(res, axis)[-1]):+.4g} deg"
        else:
            hub = f"hub displacement {hub_displacement(res)[-1]:+.5g} m"
        cpu = runs.cpu[label]
        cpu = f"{cpu:.3f} s" if cpu >= 0.1 else f"{1e3 * cpu:.2g} ms"
        print(f"  {names.get(label, label):<{width}s} CPU {cpu}, {res.nsteps} steps; {hub} at {res.t[-1]:g} s")
        for probe in probes:
            u = res.probe(probe)
            print(f"  {'':<{width}s} peak {probe} deflection u_z {_signed_peak(u[:, 2]):+.4g} m, "
                  f"stretching u_x {1e3 * _signed_peak(u[:, 0]):+.3g} mm")
    for opt, value in (("results", args.out), ("figure", args.plot)):
        if value:
            print(f"  {opt}: {value}")
    if args.compare:
        names = ", ".join(_probe_path(args.compare, p, probes) for p in probes)
        print(f"  comparison with the full FE model: {names}")
    if args.vtk:
        print(f"  VTK files: {args.vtk} (open {', '.join(v.key + '.pvd' for v in scenario.variants)} in ParaView)")


def _cmd_modes(args) -> int:
    if not 1 <= args.n_modes <= 10_000:
        raise ScenarioError(f"--n-modes: expected an integer from 1 to 10000, got {args.n_modes}")
    _check_output("--out", args.out, (".npz",))
    _progress.set_default(bool(args.progress or (sys.stderr.isatty() and not args.quiet)))
    body = default_sail(args.n_modes)  # the FE analysis shows its own bar
    if args.out:
        body.save(args.out)
    if not args.quiet:
        print(f"sailcore: default_sail: {body!r}")
        c = body.center_of_mass
        j = body.inertia
        print(f"  centre of mass ({c[0]:.5g}, {c[1]:.5g}, {c[2]:.5g}) m; "
              f"Ixx {j[0, 0]:.6g}, Iyy {j[1, 1]:.6g}, Izz {j[2, 2]:.6g} kg m^2 about O")
        for k, f in enumerate(body.frequencies_hz):
            print(f"  mode {k + 1}: {f:.6g} Hz (period {1 / f:.4g} s)")
        if args.out:
            print(f"  body: {args.out}")
    return 0


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="sailcore",
        description="Reduced flexible solar-sail dynamics (Li, Ma & Wang 2011): run the paper's maneuvers.",
        epilog=(f"Example scenarios: {EXAMPLES_DIR} (translational, rotational, long_term, boom_cross)."
                if EXAMPLES_DIR.is_dir() else "Example scenarios: examples/ in the source tree."),
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    run = sub.add_parser("run", help="run a maneuver scenario (default: maneuver 1 on default_sail())",
                         description="Run a scenario (TOML) and print a summary; with no scenario, the "
                                     "translational maneuver (Fig. 4) on default_sail().")
    run.add_argument("scenario", nargs="?", metavar="SCENARIO",
                     help="scenario file (.toml), or a shipped example: NAME or examples/NAME.toml")
    run.add_argument("--out", metavar="FILE", help="write the results (.npz or .csv)")
    run.add_argument("--plot", metavar="FILE.png",
                     help="write the four-panel figure: FILE.png, FILE.pdf or FILE.svg, by its suffix (needs matplotlib)")
    run.add_argument("--probe", action="append", metavar="NAME",
                     help="probe to plot and summarise (repeatable; 'all': every output probe of the scenario; "
                          "default: the first output probe and the probes a point force acts on)")
    run.add_argument("--dpi", type=int, default=90, metavar="N", help="resolution of a PNG figure (default 90)")
    run.add_argument("--compare", metavar="FILE.png",
                     help="write the figure of the reduced runs against the full FE model (.png, .pdf or .svg; needs "
                          "'full' in model.formulations); one per --probe: FILE.png, FILE_<probe>.png, ...")
    run.add_argument("--vtk", metavar="DIR",
                     help="write every run as a VTK time series into DIR for ParaView (<formulation>.pvd side by side; "
                          "the full FE run on its own mesh; needs meshio)")
    run.add_argument("--every", type=int, default=1, metavar="N", help="--vtk: every N-th sample (and the last)")
    run.add_argument("--body", metavar="FILE.npz", help="use this saved ModalBody instead of the scenario's body")
    run.add_argument("--t-end", type=float, metavar="S", help="override integrator.t_end (s)")
    run.add_argument("--progress", action="store_true", help="show the progress bar even when not on a terminal")
    run.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    run.set_defaults(func=_cmd_run)
    modes = sub.add_parser("modes", help="build default_sail() and list its modes",
                           description="Build the built-in sail, print its mass properties and modes.")
    modes.add_argument("--out", metavar="FILE.npz", help="save the ModalBody (.npz)")
    modes.add_argument("--n-modes", type=int, default=3, metavar="N", help="number of modes (default 3)")
    modes.add_argument("--progress", action="store_true", help="show the progress indicator even when not on a terminal")
    modes.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    modes.set_defaults(func=_cmd_modes)
    from .cli_interop import register as register_interop  # import, export (cli_interop.py)

    register_interop(sub)
    return p


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as the command line shows it: "sailcore: warning: ..." on one line of
    stderr (Python's default adds the file, line and source of the warning call)."""
    print(f"sailcore: warning: {' '.join(str(message).split())} ({category.__name__})", file=sys.stderr)


def main(argv=None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``) and return the exit status:
    0 done, 1 an internal error (a bug), 2 bad input (one line on stderr), 130 interrupted.
    It raises nothing for bad input (``--help`` returns 0)."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as exc:
        print(f"sailcore: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except SystemExit as exc:  # --help: argparse printed it
        return exc.code if isinstance(exc.code, int) else 0
    if args.command is None:
        parser.print_help()
        return 0
    import sailcore

    try:
        with warnings.catch_warnings():
            warnings.showwarning = _warning_line  # one line each, no source line
            return args.func(args)
    except BrokenPipeError:  # e.g. `sailcore run | head`: stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except (ScenarioError, sailcore.SailcoreError, ValueError, TypeError, OSError, ImportError) as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"sailcore: error: {msg}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("sailcore: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # a bug: one line unless SAILCORE_DEBUG asks for the traceback
        if os.environ.get("SAILCORE_DEBUG"):
            raise
        msg = " ".join(str(exc).split())
        print(f"sailcore: internal error: {type(exc).__name__}: {msg} (SAILCORE_DEBUG=1 shows the traceback)",
              file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
