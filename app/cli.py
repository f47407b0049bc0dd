"""The ``rigscope`` command: the window, or batch screenshots and exports."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from app.state import DisplayMode

USAGE_ERROR = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one clear line, not the usage block
        raise UsageError(message)


class UsageError(Exception):
    """Bad flags or a bad file: reported as one line on stderr, exit status 2."""


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 1024x768, not {text!r}") from None
    if not (16 <= width <= 8192 and 16 <= height <= 8192):
        raise argparse.ArgumentTypeError(f"size {text} outside 16..8192 pixels per side")
    return width, height


def _skin_index(text: str) -> int:
    try:
        index = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a skin is an index from 0, not {text!r}") from None
    if index < 0:
        raise argparse.ArgumentTypeError(f"a skin is an index from 0, not {index}")
    return index


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="rigscope",
        description="Look inside a skinned character: skeleton, skin and weights "
        "(6.837 rigs and glTF 2.0 files).",
        epilog="With --screenshot or --export, nothing is shown: the work is done off-screen "
        "and rigscope exits (0 on success, 2 on any error).",
    )
    parser.add_argument(
        "model",
        nargs="?",
        help="rig to open: a 6.837 rig's base path (path/Model1) or any of its "
        ".skel/.obj/.attach files, or a .gltf/.glb file (default: the bundled sample)",
    )
    parser.add_argument(
        "--skin",
        type=_skin_index,
        metavar="K",
        help="which skin of a glTF file holding several, by index from 0 (default: the "
        "window asks; batch mode takes the one with the most skinned vertices)",
    )
    parser.add_argument("--pose", metavar="POSE.json", help="pose file to apply")
    parser.add_argument("--screenshot", metavar="OUT.png", help="render an image and exit")
    parser.add_argument(
        "--export",
        metavar="OUT",
        help="write the posed mesh (.obj, .ply, .stl or .vtp) or the posed rig (.glb, "
        "binary glTF) and exit",
    )
    parser.add_argument(
        "--size",
        type=_size,
        default=(1024, 768),
        metavar="WxH",
        help="screenshot size in pixels (default 1024x768)",
    )
    parser.add_argument(
        "--mode",
        choices=[m.value for m in DisplayMode],
        help="display mode (default: both; the window remembers the last one used)",
    )
    parser.add_argument("--joint", metavar="NAME_OR_INDEX", help="joint to select / colour by")
    parser.add_argument(
        "--view",
        choices=("front", "side", "top", "iso"),
        default="front",
        help="screenshot camera direction (default front; iso is a three-quarter view)",
    )
    parser.add_argument(
        "--transparent", action="store_true", help="screenshot with a transparent background"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args_list = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
        if args.screenshot or args.export:
            return _batch(args)
    except UsageError as error:
        print(f"rigscope: error: {error}", file=sys.stderr)
        return USAGE_ERROR
    except Exception as error:  # no traceback reaches the user
        print(f"rigscope: error: {type(error).__name__}: {error}", file=sys.stderr)
        return USAGE_ERROR
    from app.gui import run_window  # Qt only when a window is wanted

    return run_window(args)


def load_state(args: argparse.Namespace):
    """The ViewerState the flags describe. Raises UsageError with a one-line reason."""
    from app import rig_source
    from app.resources import SAMPLE_RIG
    from app.state import ViewerState, to_radians
    from skeleton_core import RigFormatError, read_pose

    model = args.model or SAMPLE_RIG
    skin = getattr(args, "skin", None)
    try:
        if skin is not None:
            found = rig_source.skins(model)
            try:
                rig_source.check_skin(model, skin, found)
            except RigFormatError as error:
                raise UsageError(f"--skin: {error}") from None
        rig = rig_source.load(model, skin)
        state = ViewerState()
        state.set_rig(rig)
        if args.pose:
            state.set_pose(to_radians(read_pose(args.pose, rig.skeleton)))
    except RigFormatError as error:
        raise UsageError(str(error)) from None
    if args.joint is not None:
        try:
            state.select_joint(rig.skeleton.joint_index(args.joint))
        except KeyError as error:
            raise UsageError(f"--joint: {error.args[0]}") from None
    if args.mode:
        state.set_display_mode(DisplayMode(args.mode))
    return state


def _batch(args: argparse.Namespace) -> int:
    # No X server needed: VTK makes EGL render windows while this is set. Restored
    # afterwards, so a caller's own later windows are unaffected.
    saved = os.environ.get("VTK_DEFAULT_OPENGL_WINDOW")
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")
    try:
        return _run_batch(args)
    finally:
        if saved is None:
            os.environ.pop("VTK_DEFAULT_OPENGL_WINDOW", None)


def _run_batch(args: argparse.Namespace) -> int:
    from app import batch

    if args.export and Path(args.export).suffix.lower() not in batch.EXPORT_SUFFIXES:
        raise UsageError(f"--export: use one of {', '.join(batch.EXPORT_SUFFIXES)}")
    if args.screenshot and Path(args.screenshot).suffix.lower() != ".png":
        raise UsageError("--screenshot: the image must be a .png file")
    state = load_state(args)
    try:
        if args.export:
            batch.export_posed_mesh(state, args.export)
        if args.screenshot:
            batch.render_screenshot(
                state, args.screenshot, args.size, args.transparent, view=args.view
            )
    except OSError as error:
        raise UsageError(f"cannot write {error.filename or ''}: {error.strerror}") from None
    return 0
