"""The ``foma`` command line.

Every sub-command is a small function that takes the parsed arguments and returns
an exit status. :func:`main` is the one error boundary: every error becomes one line
on stderr and a documented exit status, never a traceback (unless ``--debug``):

- 0: done; 1: a run failed, or an internal error (one line with a hint; ``--debug``
  shows the traceback); 2: bad input (:class:`~scenarios.core.parameters.ParameterError`,
  :class:`CommandError`, a malformed command line); 3: a safe-state abort (``foma hil``);
  130: interrupted; 128 + N after signal N's safe stop.

Heavy modules are imported inside the sub-commands so ``foma --help`` stays fast.
"""

from __future__ import annotations

import argparse
import math
import sys
import traceback
from collections.abc import Callable, Sequence

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_ABORTED = 3
EXIT_INTERRUPTED = 130

#: longest ``--duration`` [s] of ``foma hil`` and ``foma rig``: one day, far beyond any scenario
#: (``duration_s`` at most 600 s) and any rig session; a larger number is a typo, not a plan
MAX_DURATION_S = 86_400.0


class CommandError(ValueError):
    """Bad command-line input; the message is printed as one line."""


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (usage is in ``--help``) and exit status 2."""

    def error(self, message: str):
        text = " ".join(message.split())
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {text} (usage: {self.prog} --help)\n")


def _number(text: str, unit: str) -> float:
    """``text`` as a float, or argparse's type error naming ``unit``."""
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of {unit}, got {text!r}") from None


def _seconds(text: str) -> float:
    """A finite duration in (0, :data:`MAX_DURATION_S`] seconds (argparse type)."""
    value = _number(text, "seconds")
    if not (math.isfinite(value) and 0.0 < value <= MAX_DURATION_S):
        raise argparse.ArgumentTypeError(f"expected seconds in (0, {MAX_DURATION_S:g}], got {text}")
    return value


def _milliseconds(text: str) -> float:
    """A finite, non-negative time in milliseconds (argparse type; the range is checked by the command)."""
    value = _number(text, "milliseconds")
    if not math.isfinite(value) or value < 0.0:
        raise argparse.ArgumentTypeError(f"expected a finite, non-negative number of milliseconds, got {text}")
    return value


def _count(text: str) -> int:
    """A non-negative integer (argparse type)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected 0 or more, got {value}")
    return value


def _cmd_validate(args: argparse.Namespace) -> int:
    from scenarios.apps.validate import run_validation_command

    presets = {"plant_preset": args.plant_preset, "rig_preset": args.rig_preset,
               "control_preset": args.control_preset, "compensate": args.compensate}
    return run_validation_command(out_dir=args.out, measured_csv=args.measured, quiet=args.quiet, presets=presets)


def _cmd_report(args: argparse.Namespace) -> int:
    from scenarios.outputs.report import write_report

    print(write_report(args.dir))
    return EXIT_OK


def _cmd_view(args: argparse.Namespace) -> int:
    from scenarios.outputs.viewer import open_viewer

    return open_viewer(args.path, serve_for_s=args.serve_for)


def _cmd_run(args: argparse.Namespace) -> int:
    from scenarios.apps.run import cmd_run

    return cmd_run(args.scenario, args.out, rrd=not args.no_rrd, view=args.view, report=args.report,
                   explain=args.explain)


def _cmd_list(args: argparse.Namespace) -> int:
    from scenarios.apps.run import cmd_list

    return cmd_list()


def _cmd_check(args: argparse.Namespace) -> int:
    from scenarios.apps.run import cmd_check

    return cmd_check(args.scenario)


def _cmd_show(args: argparse.Namespace) -> int:
    from scenarios.apps.run import cmd_show

    return cmd_show(args.scenario)


def _cmd_actuator(args: argparse.Namespace) -> int:
    from scenarios.apps.actuator import cmd_actuator

    return cmd_actuator(args.scenario, args.out)


def _add_quiet(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quiet", action="store_true",
                        help="no progress on stderr (progress is shown only when stderr is a terminal)")


def _cmd_schema(args: argparse.Namespace) -> int:
    from scenarios.apps.reference import json_text, schema_markdown

    print(schema_markdown() if args.markdown else json_text("sweep" if args.sweep else "scenario"), end="")
    return EXIT_OK


def _add_schema_command(sub) -> None:
    schema = sub.add_parser("schema", help="print the JSON Schema of a scenario file (or of a sweep file), or the "
                                           "Markdown reference of both")
    schema.add_argument("--sweep", action="store_true", help="the sweep file's schema instead of the scenario's")
    schema.add_argument("--markdown", action="store_true",
                        help="the reference of both as Markdown tables (docs/scenario-schema.md)")
    schema.set_defaults(func=_cmd_schema)


def _add_scenario_commands(sub) -> None:
    run = sub.add_parser("run", help="run every variant of a firing scenario and compare them")
    run.add_argument("scenario", metavar="SCENARIO.yaml", help="scenario file (or the name of a bundled one)")
    run.add_argument("--out", default=None, metavar="DIR", help="output folder (default: out/<scenario name>)")
    run.add_argument("--no-rrd", action="store_true", help="do not write the Rerun recording DIR/run.rrd")
    run.add_argument("--view", action="store_true", help="open the recording in the Rerun viewer afterwards")
    run.add_argument("--report", action="store_true", help="also write DIR/report.html and DIR/figures/*.png")
    run.add_argument("--explain", action="store_true", help="print a legend line for every column of the table")
    _add_quiet(run)
    run.set_defaults(func=_cmd_run)
    lst = sub.add_parser("list", help="list the bundled scenarios and sweeps with their files")
    lst.set_defaults(func=_cmd_list)
    check = sub.add_parser("check", help="validate a scenario and build its closed loops, or every run of a sweep "
                                         "(no run)")
    check.add_argument("scenario", metavar="FILE", help="scenario or sweep file (or the name of a bundled one)")
    _add_quiet(check)
    check.set_defaults(func=_cmd_check)
    show = sub.add_parser("show", help="print a scenario with every preset resolved (SI units)")
    show.add_argument("scenario", metavar="FILE", help="scenario file (or the name of a bundled one)")
    show.set_defaults(func=_cmd_show)
    act = sub.add_parser("actuator", help="the scenario's SIL actuator against its vehicle's aligning stiffness: "
                                          "steps, slew, bandwidth, compliance, deflection under the shot")
    act.add_argument("scenario", metavar="SCENARIO.yaml", help="scenario file (or the name of a bundled one)")
    act.add_argument("--out", default=None, metavar="DIR",
                     help="output folder for actuator.json and actuator.png (default: out/<scenario name>_actuator)")
    _add_quiet(act)
    act.set_defaults(func=_cmd_actuator)


def _cmd_sweep(args: argparse.Namespace) -> int:
    from scenarios.apps.sweep import cmd_sweep

    return cmd_sweep(args.sweep, args.out, args.workers, args.executor, args.scheduler)


def _cmd_tune(args: argparse.Namespace) -> int:
    from scenarios.apps.tune import cmd_tune

    return cmd_tune(args.sweep, args.out, variant=args.variant, method=args.method, maxiter=args.maxiter,
                    max_evaluations=args.max_evaluations, seed=args.seed, workers=args.workers,
                    executor=args.executor, scheduler=args.scheduler)


def _cmd_bench(args: argparse.Namespace) -> int:
    from scenarios.apps.bench import cmd_bench

    return cmd_bench(json_path=args.json, smoke=args.smoke, workers=args.workers)


def _add_sweep_bench_commands(sub) -> None:
    sweep = sub.add_parser("sweep", help="run a scenario over a grid or a sample of parameters")
    sweep.add_argument("sweep", metavar="SWEEP.yaml", help="sweep file (or the name of a bundled one)")
    sweep.add_argument("--out", default=None, metavar="DIR",
                       help="output folder (DIR/results.parquet, DIR/figures; default: out/<sweep name>)")
    sweep.add_argument("--workers", type=_count, default=None, metavar="N",
                       help="parallel runs (default: CPU count; 0: in this process)")
    sweep.add_argument("--executor", choices=("local", "dask"), default="local", help="default: %(default)s")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster)")
    _add_quiet(sweep)
    sweep.set_defaults(func=_cmd_sweep)
    tune = sub.add_parser("tune", help="tune a FOMA controller's gains over a sweep's cases, write a preset")
    tune.add_argument("sweep", metavar="SWEEP.yaml", help="sweep file (its runs are the cases; optional tune section)")
    tune.add_argument("--out", default=None, metavar="PRESET.yaml",
                      help="tuned preset (and PRESET.tune.json beside it; default: out/<sweep name>_<variant>.yaml)")
    tune.add_argument("--variant", default=None,
                      help="variant whose controller is tuned, e.g. foma_pid, foma_lqr, foma_ff (not the tune "
                           "section's variant: its default knobs are tuned)")
    tune.add_argument("--method", choices=("nelder-mead", "powell", "differential-evolution"), default=None,
                      help="scipy.optimize method (default: the tune section's, else nelder-mead)")
    tune.add_argument("--maxiter", type=_count, default=None, metavar="N",
                      help="optimiser iterations (default: the tune section's, else 30)")
    tune.add_argument("--max-evaluations", type=_count, default=None, metavar="N",
                      help="cost evaluations, each runs every case (default: the tune section's, else 40)")
    tune.add_argument("--seed", type=_count, default=None, metavar="N",
                      help="seed of differential-evolution (default: the tune section's, else 0)")
    tune.add_argument("--workers", type=_count, default=None, metavar="N",
                      help="parallel cases (default: min(CPUs, cases); 0: in this process)")
    tune.add_argument("--executor", choices=("local", "dask"), default="local",
                      help="where the cases run (default: %(default)s)")
    tune.add_argument("--scheduler", default=None, metavar="ADDRESS",
                      help="Dask scheduler, e.g. tcp://host:8786 (default: a LocalCluster of --workers processes)")
    _add_quiet(tune)
    tune.set_defaults(func=_cmd_tune)
    bench = sub.add_parser("bench", help="speed and accuracy of the flagship against a Radau reference")
    bench.add_argument("--json", default=None, metavar="FILE", help="also write the figures as JSON")
    bench.add_argument("--smoke", action="store_true", help="a 1 s case and a tiny sweep (CI)")
    bench.add_argument("--workers", type=_count, default=2, metavar="N",
                       help="workers of the sweep-throughput run (default: %(default)s)")
    _add_quiet(bench)
    bench.set_defaults(func=_cmd_bench)


def _cmd_identify(args: argparse.Namespace) -> int:
    from scenarios.apps.identify import cmd_identify

    return cmd_identify(args.logs, args.out, plant_preset=args.plant_preset, rig_preset=args.rig_preset,
                        control_preset=args.control_preset, compensate=args.compensate, free=args.free,
                        starts=args.starts, seed=args.seed, design_input=args.design_input)


def _add_identify_command(sub) -> None:
    ident = sub.add_parser("identify", help="fit plant and rig parameters to rig logs (validate --measured format) "
                                            "and write presets, or design an identification input")
    ident.add_argument("logs", nargs="*", metavar="LOG.csv", help="rig logs (time, command, wheel angle; optional "
                                                                 "column angle, motor current and voltage)")
    ident.add_argument("--plant-preset", default="paper", metavar="NAME",
                       help="plant preset (or a .yaml file) the fit starts from (default: %(default)s)")
    ident.add_argument("--rig-preset", default=None, metavar="NAME",
                       help="rig preset (or a .yaml file): overrides, encoders and dead time of the rig that "
                            "logged (default: the model alone)")
    ident.add_argument("--control-preset", default=None, metavar="NAME",
                       help="cascade of a closed-loop log (default: hils with a rig, else sils)")
    ident.add_argument("--compensate", action="store_true", help="the log was taken with friction compensation on")
    ident.add_argument("--free", nargs="+", default=None, metavar="PARAM",
                       help="parameters to fit (default: link friction, linkage stiffness and dead time on a rig; "
                            "kingpin friction, linkage stiffness and wheel damping on the model)")
    ident.add_argument("--starts", type=_count, default=3, metavar="N", help="least-squares starts (default: "
                                                                              "%(default)s)")
    ident.add_argument("--seed", type=_count, default=0, metavar="N", help="seed of the starts (default: %(default)s)")
    ident.add_argument("--design-input", action="store_true",
                       help="write a command that makes the free parameters identifiable (CSV) and its predicted "
                            "intervals (JSON beside it) instead of fitting")
    ident.add_argument("--out", default=None, metavar="PRESET.yaml",
                       help="plant preset (PRESET.rig.yaml and PRESET.identify.json beside it; default "
                            "out/identified.yaml); with --design-input the command CSV (default "
                            "out/identify_input.csv)")
    _add_quiet(ident)
    ident.set_defaults(func=_cmd_identify)


def _cmd_hil(args: argparse.Namespace) -> int:
    from scenarios.apps.hil import HilOptions, run_hil

    return run_hil(HilOptions(args.scenario, args.bus, rig=args.rig, out=args.out, duration_s=args.duration,
                              faults=tuple(args.fault), rig_faults=tuple(args.rig_fault), lockstep=args.lockstep,
                              live=args.live, rrd=not args.no_rrd, report=args.report, fifo_priority=args.fifo,
                              cpu=args.cpu, spin_s=args.spin_ms * 1e-3))


def _cmd_rig(args: argparse.Namespace) -> int:
    from hil.service import RigOptions, run_rig

    return run_rig(RigOptions(args.bus, args.duration, preset=args.preset, fifo_priority=args.fifo, cpu=args.cpu,
                              json_out=args.json, scenario=args.scenario, faults=tuple(args.fault), ideal=args.ideal))


def _add_rig_command(sub) -> None:
    rig = sub.add_parser("rig", help="run the emulated steering rig in real time on a CAN bus")
    rig.add_argument("--bus", required=True, metavar="SPEC",
                     help="INTERFACE[:CHANNEL][,key=value...], e.g. loopback:unix:/tmp/rig.sock,role=listen")
    rig.add_argument("--duration", type=_seconds, default=None, metavar="S",
                     help="seconds to run (default: until SIGINT/SIGTERM)")
    rig.add_argument("--preset", default="default",
                     help="link preset hil/presets/link_NAME.yaml (default: %(default)s)")
    rig.add_argument("--fifo", type=int, default=None, metavar="PRIO", help="try SCHED_FIFO at this priority")
    rig.add_argument("--cpu", type=int, default=None, metavar="N", help="try to pin to CPU N")
    rig.add_argument("--json", action="store_true", help="print the timing summary as one JSON line")
    rig.add_argument("--scenario", default=None, metavar="SCENARIO.yaml",
                     help="emulate that scenario's loaded steering rig (as foma hil --rig emulated) instead of the "
                          "preset's bench")
    rig.add_argument("--ideal", action="store_true",
                     help="with --scenario: the ideal bench (as foma hil --rig emulated-ideal)")
    rig.add_argument("--fault", action="append", default=[], metavar="SPEC",
                     help="inject a fault on the rig's feedback/status frames, KIND[@START[-END]][,key=value...] "
                          "(repeatable)")
    rig.set_defaults(func=_cmd_rig)


def _add_hil_command(sub) -> None:
    hil = sub.add_parser("hil", help="run a scenario's variants in real time with the steering rig over CAN")
    hil.add_argument("scenario", metavar="SCENARIO.yaml", help="scenario file (or the name of a bundled one)")
    hil.add_argument("--bus", required=True, metavar="SPEC",
                     help="INTERFACE[:CHANNEL][,key=value...], e.g. virtual:rig")
    hil.add_argument("--rig", choices=("emulated", "emulated-ideal", "none"), default="emulated",
                     help="start the emulated rig with its imperfections (default), the ideal bench (exact encoders, "
                          "no dead time), or use the rig on the bus")
    hil.add_argument("--out", default=None, metavar="DIR", help="output folder (default: out/<scenario name>_hil)")
    hil.add_argument("--duration", type=_seconds, default=None, metavar="S",
                     help="run only the first S seconds of each variant")
    hil.add_argument("--fault", action="append", default=[], metavar="SPEC",
                     help="inject a fault host->rig, KIND[@START[-END]][,key=value...] (repeatable)")
    hil.add_argument("--rig-fault", action="append", default=[], metavar="SPEC",
                     help="inject a fault rig->host on the emulated rig's frames (repeatable)")
    hil.add_argument("--fifo", type=int, default=None, metavar="PRIO",
                     help="try SCHED_FIFO at this priority (refusal reported)")
    hil.add_argument("--cpu", type=int, default=None, metavar="N", help="try to pin to CPU N (refusal reported)")
    hil.add_argument("--spin-ms", type=_milliseconds, default=0.2, metavar="MS",
                     help="spin this long before each deadline, sleep before that (default: %(default)s; the period "
                          "or more never sleeps: lowest lateness, one core busy; not with --fifo under the kernel's "
                          "RT throttling)")
    hil.add_argument("--live", action="store_true", help="stream to a running Rerun viewer")
    hil.add_argument("--lockstep", action="store_true",
                     help="simulated time, cycle by cycle (no pacing; deterministic)")
    hil.add_argument("--no-rrd", action="store_true", help="do not write DIR/run.rrd")
    hil.add_argument("--report", action="store_true", help="also write DIR/report.html")
    _add_quiet(hil)
    hil.set_defaults(func=_cmd_hil)


def _version() -> str:
    """The installed distribution's version (the source tree's when run without installing)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("foma")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="foma", description=__doc__.splitlines()[0])
    parser.add_argument("--debug", action="store_true", help="show the traceback of an internal error")
    parser.add_argument("--version", action="version", version=f"foma {_version()}")
    sub = parser.add_subparsers(dest="command", required=True)

    validate = sub.add_parser(
        "validate",
        help="reproduce the paper's steering experiments and compare with its figures",
    )
    validate.add_argument("--out", default="out/validation", metavar="DIR", help="output folder (default: %(default)s)")
    validate.add_argument(
        "--measured",
        default=None,
        metavar="FILE.csv",
        help="compare the model with a measured rig log instead (time, command and wheel-angle columns)",
    )
    validate.add_argument("--plant-preset", default=None, metavar="NAME",
                          help="with --measured: plant preset or .yaml file, e.g. one foma identify wrote "
                               "(default: paper)")
    validate.add_argument("--rig-preset", default=None, metavar="NAME",
                          help="with --measured: rig preset or .yaml file (overrides, encoders, dead time; "
                               "default: the model alone)")
    validate.add_argument("--control-preset", default=None, metavar="NAME",
                          help="with --measured: cascade of a closed-loop log (default: hils with a rig, else sils)")
    validate.add_argument("--compensate", action="store_true",
                          help="with --measured: the log was taken with friction compensation on")
    validate.add_argument("--quiet", action="store_true", help="print only the summary line, no progress")
    validate.set_defaults(func=_cmd_validate)

    report = sub.add_parser("report", help="write DIR/report.html (and DIR/figures/*.png) of a run or sweep folder")
    report.add_argument("dir", metavar="DIR", help="run folder of 'foma run' or 'foma hil' (summary.json, traces/), "
                                                   "or sweep folder of 'foma sweep' (results.parquet)")
    report.set_defaults(func=_cmd_report)

    view = sub.add_parser("view", help="open a run's recording (DIR/run.rrd or a .rrd file) in the Rerun viewer")
    view.add_argument("path", metavar="DIR_OR_FILE")
    view.add_argument("--serve-for", type=_seconds, default=None, metavar="S",
                      help="without a display the recording is served to the web viewer on 127.0.0.1 (its address "
                           "is printed): stop after S seconds (default: at Ctrl+C)")
    view.set_defaults(func=_cmd_view)
    _add_scenario_commands(sub)
    _add_schema_command(sub)
    _add_sweep_bench_commands(sub)
    _add_identify_command(sub)
    _add_rig_command(sub)
    _add_hil_command(sub)
    for command in sub.choices.values():  # --debug after the sub-command too
        command.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                             help="show the traceback of an internal error")
    return parser


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run the sub-command; every error is one line on stderr and an exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a malformed command line (2, one line said by _Parser.error)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    func: Callable[[argparse.Namespace], int] = args.func
    name = f"foma {args.command}"
    from scenarios.apps.progress import set_quiet

    set_quiet(getattr(args, "quiet", False))
    try:
        from scenarios.core.parameters import ParameterError  # here, not at the top: a SIGINT while it loads is caught

        return func(args)
    except KeyboardInterrupt:  # first: a SIGINT during the import above leaves ParameterError unbound
        print(f"{name}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except (ParameterError, CommandError) as exc:
        print(f"{name}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except Exception as exc:  # noqa: BLE001 - the boundary: one line, not a traceback
        if args.debug:
            traceback.print_exc()
        where = f" ({exc.filename})" if isinstance(exc, OSError) and exc.filename else ""
        hint = "" if args.debug else "; rerun with --debug for the traceback"
        print(f"{name}: internal error: {type(exc).__name__}{where}: {_one_line(exc)[:300]}{hint}", file=sys.stderr)
        return EXIT_FAILED


if __name__ == "__main__":
    raise SystemExit(main())
