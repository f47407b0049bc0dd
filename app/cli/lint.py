"""Weights in batch: ``rigscope lint RIG`` reports what is wrong with a rig's weights, and
the ``--clean``, ``--limit``, ``--normalize`` and ``--smooth`` flags of ``rigscope`` repair
them, in the order given, before the rig is saved or exported.

No Qt here: both run from a build script with no display.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence

import numpy as np

from app.cli.usage import Parser, UsageError, number
from skeleton_core.weights import REPAIRS

# Exit statuses of ``rigscope lint``: a build script gates on 1.
CLEAN, ERRORS, USAGE_ERROR = 0, 1, 2
CANCELLED = 130  # as a shell reports a command stopped by Ctrl+C


_positive_int = number(
    int,
    lambda v: v >= 1,
    "a whole number is needed, not {text!r}",
    "must be at least 1, not {value}",
)
_epsilon = number(
    float,
    lambda v: 0 <= v < 1,
    "a number is needed, not {text!r}",
    "a weight threshold lies in [0, 1), not {text}",
)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="rigscope lint",
        description="Report what is wrong with a rig's skin weights: rows that do not sum "
        "to 1, unweighted vertices (errors), too many influences, torn seams, islands, "
        "distant influences (warnings), abrupt gradients, negligible weights and weight "
        "on the root (info).",
        epilog="Exit status: 0 with warnings or info only (or none), 1 with errors (row "
        "sums, unweighted vertices, non-finite weights), 2 on bad usage or an unreadable "
        "rig.",
    )
    parser.add_argument(
        "model", help="the rig: a 6.837 rig's base path or one of its files, or .gltf/.glb"
    )
    parser.add_argument(
        "--max-influences",
        type=_positive_int,
        default=4,
        metavar="K",
        help="influences a vertex may have (default 4, as glTF players and game engines)",
    )
    parser.add_argument(
        "--json",
        metavar="OUT.json",
        help="also write the findings as a JSON document; '-' writes it to standard "
        "output and the table to standard error",
    )
    parser.add_argument(
        "--info",
        action="store_true",
        help="also list the info findings in the table (they are always in the JSON)",
    )
    parser.add_argument(
        "--format",
        choices=("text", "json"),
        default="text",
        help="json: the JSON document on standard output, the table on standard error "
        "(as --json -)",
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """``rigscope lint``: print the findings as a table; the exit status says what kind."""
    from skeleton_core import RigFormatError
    from skeleton_core.io.files import atomic_write_text
    from skeleton_core.weights import diagnose, has_errors, to_json

    try:
        args = build_parser().parse_args(list(sys.argv[2:] if argv is None else argv))
        if args.format == "json" and args.json not in (None, "-"):
            raise UsageError("--format json writes to standard output: drop --json FILE")
        to_stdout = args.format == "json" or args.json == "-"
        rig, weights = _load(args.model)
        findings = diagnose(rig, max_influences=args.max_influences, weights=weights)
        document = json_text(to_json(rig.name, findings, rig.skeleton))
        if args.json and not to_stdout:
            atomic_write_text(args.json, document)
    except (UsageError, RigFormatError) as error:
        return _fail(str(error))
    except OSError as error:
        return _fail(f"cannot write {error.filename or ''}: {error.strerror}")
    except KeyboardInterrupt:
        print("rigscope lint: cancelled: nothing written", file=sys.stderr)
        return CANCELLED
    except Exception as error:  # no traceback reaches the user
        return _fail(f"{type(error).__name__}: {error}")
    # Machine output on stdout, people's on stderr (as ruff --output-format json).
    print(format_table(rig, findings, args.info), file=sys.stderr if to_stdout else sys.stdout)
    if to_stdout:
        sys.stdout.write(document)
    return ERRORS if has_errors(findings) else CLEAN


def _load(path):
    """(rig, None), or, for a 6.837 rig whose .attach holds NaN, infinite or negative
    weights (which no Rig takes), (the rig with those weights zeroed, the weights as
    written): lint reports them as errors rather than refusing the file."""
    from app.model import rig_source
    from skeleton_core import Rig, RigFormatError, read_obj, read_skel
    from skeleton_core.io import is_gltf, rig_paths
    from skeleton_core.io.attach_format import read_attach

    try:
        return rig_source.load(path), None
    except RigFormatError as error:
        if is_gltf(path) or not str(error.path).endswith(".attach"):
            raise
        skel_path, obj_path, attach_path = rig_paths(path)
        skeleton, mesh = read_skel(skel_path), read_obj(obj_path)
        try:
            weights = read_attach(
                attach_path, skeleton.num_joints, mesh.num_vertices, sound_only=False
            )
        except RigFormatError:
            raise error from None  # malformed in another way: say what the reader said
        if np.all(np.isfinite(weights) & (weights >= 0)):
            raise  # the trouble was not the values
        sound = np.where(np.isfinite(weights) & (weights >= 0), weights, 0.0)
        return Rig(skeleton, mesh, sound, name=skel_path.stem), weights


def json_text(document: dict) -> str:
    """The lint document as JSON text, one finding a line (vertex lists run long)."""
    findings = ",\n".join(f"  {json.dumps(finding)}" for finding in document["findings"])
    body = f"\n{findings}\n" if findings else ""
    head = ", ".join(
        f"{json.dumps(k)}: {json.dumps(v)}" for k, v in document.items() if k != "findings"
    )
    return f'{{{head}, "findings": [{body}]}}\n'


def _fail(message: str) -> int:
    print(f"rigscope lint: error: {message}", file=sys.stderr)
    return USAGE_ERROR


def format_table(rig, findings, show_info: bool = False) -> str:
    """The findings as an aligned text table (kind, severity, joint, vertices, message),
    then one summary line. Info findings are only counted unless ``show_info``."""
    from skeleton_core.weights import joint_label, summary_text

    name = rig.name or "rig"
    if not findings:
        return f"{name}: no problems found in {rig.num_vertices:,} vertices' weights"
    hidden = 0 if show_info else sum(f.severity == "info" for f in findings)
    note = f" (not listed: --info lists {'it' if hidden == 1 else 'them'})" if hidden else ""
    summary = f"{name}: {summary_text(findings)}{note}"
    findings = [f for f in findings if show_info or f.severity != "info"]
    if not findings:
        return summary
    header = ("kind", "severity", "joint", "vertices", "message")
    rows = [
        (
            f.kind,
            f.severity,
            "—" if f.joint is None else joint_label(rig.skeleton, f.joint),
            f"{f.num_vertices:,}",
            f.message,
        )
        for f in findings
    ]
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(4)]

    def line(cells) -> str:
        padded = [
            cell.rjust(w) if i == 3 else cell.ljust(w)
            for i, (cell, w) in enumerate(zip(cells, widths, strict=False))
        ]
        return "  ".join([*padded, cells[4]])

    return "\n".join([line(header), *(line(row) for row in rows), "", summary])


# --- repairs on the rigscope command line --------------------------------------


class _Repair(argparse.Action):
    """Appends (flag, value) to ``namespace.repairs``: the repairs run in the order given."""

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        repairs = list(getattr(namespace, "repairs", None) or [])
        repairs.append((option_string, values))
        namespace.repairs = repairs


def add_repair_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``rigscope`` flags that repair the weights headless, and --save-weights."""
    group = parser.add_argument_group(
        "weights",
        "repair the weights before anything is saved, exported or rendered, in the order "
        "the flags are given (each prints a report line on stderr unless --quiet)",
    )
    for repair in REPAIRS:  # the flag sets the repair's first parameter, if it has one
        parameter = repair.parameters[0] if repair.parameters else None
        if parameter is None:
            options = {"nargs": 0}
        else:
            value_type = _epsilon if parameter.kind is float else _positive_int
            options = {"type": value_type, "metavar": parameter.metavar}
        group.add_argument(repair.flag, action=_Repair, help=repair.help, **options)
    group.add_argument(
        "--auto-weights",
        action="store_true",
        help="replace the weights by automatic ones (bone heat, as Pinocchio and Blender "
        "make them) before the repairs",
    )
    group.add_argument(
        "--max-influences",
        type=_positive_int,
        default=4,
        metavar="K",
        help="the influences --auto-weights keeps per vertex (default 4)",
    )
    group.add_argument(
        "--save-weights",
        metavar="OUT.attach",
        help="write the (repaired) weights as a 6.837 .attach file and exit",
    )
    parser.set_defaults(repairs=[])


def repaired(
    rig,
    repairs: Sequence[tuple[str, object]],
    report: Callable[[str], None] | None,
    auto_weights: int | None = None,
):
    """``rig`` with ``repairs`` ((flag, value) pairs, as parsed) applied in order, each
    report line passed to ``report``; the rig itself if there are none. With
    ``auto_weights`` (K influences), bone heat weights replace the rig's first."""
    if auto_weights is not None:
        from skeleton_core.weights import auto_weights as heat

        result = heat(rig, max_influences=auto_weights)
        if report is not None:
            report(result.report)
        rig = rig.with_weights(result.weights)
    if not repairs:
        return rig
    by_flag = {repair.flag: repair for repair in REPAIRS}
    weights = rig.weights
    for flag, value in repairs:
        repair = by_flag[flag]
        values = {repair.parameters[0].name: value} if repair.parameters else {}
        result = repair.run(rig, weights, **values)
        weights = result.weights
        if report is not None:
            report(result.report)
    return rig.with_weights(weights)
