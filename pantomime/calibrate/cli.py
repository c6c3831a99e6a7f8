"""``pantomime calibrate pendulum|torsion|hooke|geometry|servo|apply``.

Each fit reads a raw-measurement CSV, prints the result with 1-sigma uncertainties and
the residuals, and writes ``OUT/<csv stem>.result.json`` (for ``apply``) and
``OUT/<csv stem>.png``. ``apply`` writes the results into the model files.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..cli.options import number, output_dir
from ..cli.outputs import plan_outputs

DEFAULT_OUT = "calibration/results"
DEFAULT_RECORDS = "calibration/records"
MAX_BOUND = 0.2  # [m] a path point moved further than this is not the muscle the file describes


#: subcommand -> one-line help (``pantomime --help`` lists these without importing the rest)
COMMANDS = {
    "calibrate": "fit raw measurements; write results into the model files",
}


def _print_residuals(residuals: dict, indent: str = "  ", limit: int = 12) -> None:
    for key, value in residuals.items():
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            continue  # already in the summary
        if isinstance(value, dict):
            print(f"{indent}{key}:")
            _print_residuals({k: v for k, v in value.items()}, indent + "  ", limit)
            for k, v in value.items():
                if isinstance(v, (int, float)) and not isinstance(v, bool):
                    print(f"{indent}  {k} = {v:.4g}")
        elif isinstance(value, list):
            shown = value[:limit]
            if shown and isinstance(shown[0], dict):
                print(f"{indent}{key} ({len(value)}):")
                for row in shown:
                    print(
                        f"{indent}  "
                        + ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items())
                    )
            else:
                print(
                    f"{indent}{key} = ["
                    + ", ".join(f"{v:.3g}" if isinstance(v, float) else str(v) for v in shown)
                    + "]"
                )
            if len(value) > limit:
                print(f"{indent}  ... {len(value) - limit} more in the result file")


def _finish(result, args, stem: str) -> int:
    from .results import save_result

    out = Path(args.out)
    print(result.summary())
    print("  residuals:")
    _print_residuals(result.residuals, "    ")
    path = save_result(result, out / f"{stem}.result.json")
    print(f"wrote {path}")
    if not args.no_plot:
        print(f"wrote {out / f'{stem}.png'}")
    return 0


def _fit_outputs(args) -> list[Path]:
    """What a fit writes in --out: STEM.result.json, STEM.png (unless --no-plot), servo's STEM.rig.toml."""
    out, stem = Path(args.out), Path(args.data).stem
    files = [out / f"{stem}.result.json"] + ([] if args.no_plot else [out / f"{stem}.png"])
    return files + ([out / f"{stem}.rig.toml"] if args.calibrate_command == "servo" else [])


def _plot_path(args, stem):
    return None if args.no_plot else str(Path(args.out) / f"{stem}.png")


def _run_pendulum(args) -> int:
    from .pendulum import fit_pendulum

    stem = Path(args.data).stem
    return _finish(fit_pendulum(args.data, plot=_plot_path(args, stem)), args, stem)


def _run_torsion(args) -> int:
    from .torsion import fit_torsion

    stem = Path(args.data).stem
    return _finish(fit_torsion(args.data, plot=_plot_path(args, stem)), args, stem)


def _run_hooke(args) -> int:
    from .hooke import fit_hooke

    stem = Path(args.data).stem
    return _finish(fit_hooke(args.data, plot=_plot_path(args, stem)), args, stem)


def _run_geometry(args) -> int:
    from .geometry import fit_geometry

    stem = Path(args.data).stem
    result = fit_geometry(
        args.data,
        urdf=args.urdf,
        muscles=args.muscles,
        plot=_plot_path(args, stem),
        only=args.only,
        bound=args.bound,
        curves=args.curves,
    )
    return _finish(result, args, stem)


def _run_servo(args) -> int:
    from .servo import fit_servo, rig_toml

    stem = Path(args.data).stem
    result = fit_servo(args.data, horn=args.horn, plot=_plot_path(args, stem))
    code = _finish(result, args, stem)
    rig = Path(args.out) / f"{stem}.rig.toml"
    rig.write_text(rig_toml(result), encoding="utf-8")
    print(f"wrote {rig} (per-channel pulse maps for the rig file)")
    return code


def _sig(sigma) -> str:
    if isinstance(sigma, list):
        return "[" + ", ".join(f"{s:.2g}" for s in sigma) + "]"
    return "?" if sigma is None else f"{sigma:.2g}"


def _value(v) -> str:
    if isinstance(v, dict):  # a tubing curve
        return "{" + ", ".join(f"{k} {x:.6g}" if isinstance(x, float) else f"{k} {x}" for k, x in v.items()) + "}"
    return str(v)


def _unit(u) -> str:
    return ", ".join(u) if isinstance(u, list) else str(u)


def _run_apply(args) -> int:
    from .apply import apply_results

    report = apply_results(args.results, urdf=args.urdf, muscles=args.muscles, records_dir=args.records)
    for c in report.changes:
        if c.get("note"):
            print(f"  {c['target']}: {c['field']}: {c['note']}")
            continue
        print(
            f"  {c['target']:18s} {c['field']:22s} {_value(c['old'])} -> {_value(c['new'])} "
            f"(+/- {_sig(c['sigma'])}) [{_unit(c['unit'])}]  "
            f"from {Path(c['data_file'].split(',')[0]).name}"
        )
    for note in report.notes:
        print(f"  note: {note}")
    if not report.written:
        print(f"nothing to change: {report.urdf} and {report.muscles} already hold these values (nothing written)")
        return 0
    for path in (report.urdf, report.muscles):
        n = sum(1 for c in report.changes if c["file"] == str(path) and not c.get("note", "").startswith("no muscle"))
        print(f"updated {path} ({n} values)" if path in report.written else f"unchanged {path}")
    print(f"record  {report.record}")
    print("backups " + ", ".join(str(b) for b in report.backups))
    print(f"records and backups go in {Path(args.records).resolve()} (--records; the record says how to undo)")
    return 0


def add_parser(subparsers) -> None:
    """Register ``calibrate`` and its subcommands."""
    parser = subparsers.add_parser(
        "calibrate",
        help=COMMANDS["calibrate"],
        description="Calibration: fit raw measurements (CSV, SI units, calibration/PROTOCOL.md) "
        "and apply the results to the URDF and muscle file.",
        epilog="examples:\n  pantomime calibrate hooke calibration/data/hooke_blue.csv\n"
        "  pantomime calibrate apply calibration/results/hooke_blue.result.json --urdf my-arm/pantomime_arm.urdf",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    sub = parser.add_subparsers(dest="calibrate_command", metavar="MEASUREMENT", required=True)

    def fit_parser(name, help_text, func, example):
        p = sub.add_parser(
            name,
            help=help_text,
            description=help_text + " (calibration/PROTOCOL.md says how to measure).",
            epilog=f"example:\n  pantomime calibrate {name} {example}",
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        p.add_argument("data", help="raw-measurement CSV")
        output_dir(
            p,
            "-o",
            "--out",
            default=DEFAULT_OUT,
            help=f"directory for the result JSON and PNG (default {DEFAULT_OUT})",
        )
        p.add_argument("--no-plot", action="store_true", help="skip the PNG plot")
        p.set_defaults(func=func)
        plan_outputs(p, _fit_outputs)
        return p

    data = "calibration/data"
    fit_parser(
        "pendulum",
        "transverse inertias (and centre of mass) from pendulum swings",
        _run_pendulum,
        f"{data}/pendulum_upper_arm.csv",
    )
    fit_parser("torsion", "long-axis inertia from a bifilar suspension", _run_torsion, f"{data}/torsion_upper_arm.csv")
    fit_parser(
        "hooke",
        "tubing force law (toe curve and linear range) from force versus elongation",
        _run_hooke,
        f"{data}/hooke_blue.csv",
    )
    g = fit_parser(
        "geometry",
        "muscle path points from tensions at many poses",
        _run_geometry,
        f"{data}/geometry_tensions.csv --urdf my-arm/pantomime_arm.urdf --muscles my-arm/muscles.toml",
    )
    g.add_argument("--urdf", help="URDF (default: the bundled arm)")
    g.add_argument("--muscles", help="muscle file (default: muscles.toml beside the URDF)")
    g.add_argument("--only", nargs="+", metavar="MUSCLE", help="fit only these muscles")
    g.add_argument(
        "--curves",
        choices=("fit", "hold"),
        default="fit",
        help="fit: each tubing colour's force curve is fitted with its muscles' points and cords, the muscle "
        "file's covariance its prior (default); hold: the curves stay at the muscle file's values",
    )
    g.add_argument(
        "--bound",
        type=number(0.0, MAX_BOUND, "m"),
        default=0.02,
        help=f"box half-width around the nominal points [m], in (0, {MAX_BOUND:g}] (default %(default)s)",
    )
    s = fit_parser(
        "servo",
        "per-channel pulse-width maps and horn radii",
        _run_servo,
        f"{data}/servo_pulse.csv --horn {data}/servo_horn.csv",
    )
    s.add_argument("--horn", help="CSV of cord paid out versus horn turns")
    _add_apply(sub)


def _add_apply(sub) -> None:
    a = sub.add_parser(
        "apply",
        help="write result files into the URDF and muscle file",
        description="Write fitted values into the model files; backups and a provenance record go under --records.",
        epilog="example:\n  pantomime calibrate apply calibration/results/*.result.json "
        "--urdf my-arm/pantomime_arm.urdf --muscles my-arm/muscles.toml",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    a.add_argument("results", nargs="+", help="*.result.json files from the fits")
    a.add_argument(
        "--urdf",
        help="URDF to update (required; copy the bundled urdf/pantomime_arm.urdf and muscles.toml first)",
    )
    a.add_argument("--muscles", help="muscle file to update (default: muscles.toml beside the --urdf file)")
    output_dir(
        a,
        "--records",
        default=DEFAULT_RECORDS,
        help=f"directory for records and backups (default {DEFAULT_RECORDS})",
    )
    a.set_defaults(func=_run_apply)
    plan_outputs(a, lambda args: [])  # its records and backups are named by a fresh time stamp (records.unique_stamp)
