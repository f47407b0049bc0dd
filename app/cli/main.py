"""The ``rigscope`` command: the window, or batch screenshots, exports and movies."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from app.cli import lint
from app.cli.usage import Parser, UsageError
from app.model.state import UP_AXES, DisplayMode
from app.render.mesh_formats import EXPORT_SUFFIXES, FRAME_MESH_FORMATS, holds_rig

USAGE_ERROR = 2
CANCELLED = 130  # as a shell reports a command stopped by Ctrl+C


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


def _fps(text: str) -> float:
    try:
        fps = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"frames per second is a number, not {text!r}") from None
    if not 0 < fps <= 240:
        raise argparse.ArgumentTypeError(f"frames per second must be in (0, 240], not {text}")
    return fps


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="rigscope",
        description="Look inside a skinned character: skeleton, skin and weights "
        "(6.837 rigs and glTF 2.0 files).",
        epilog="With --screenshot, --export, --movie, --frames, --export-frames or "
        "--save-weights, nothing is shown: the work is done off-screen and rigscope exits "
        "(0 on success, 2 on any error, 130 when cancelled by Ctrl+C, leaving no partial "
        "file). `rigscope lint RIG` checks a rig's weights instead (see rigscope lint -h).",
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
        help="open only skin K of a glTF file, by index from 0 (default: the whole scene, "
        "every mesh node; the window asks when the file holds several skins)",
    )
    parser.add_argument("--pose", metavar="POSE.json", help="pose file to apply")
    parser.add_argument("--screenshot", metavar="OUT.png", help="render an image and exit")
    parser.add_argument(
        "--export",
        metavar="OUT",
        help="write the posed mesh (.obj, .ply, .stl or .vtp) or the posed rig (.glb, "
        "binary glTF; .usda, .usdc or .usdz, UsdSkel) and exit",
    )
    _add_view_arguments(parser)
    _add_clip_arguments(parser)
    _add_skinning_arguments(parser)
    lint.add_repair_arguments(parser)
    return parser


def _add_view_arguments(parser: argparse.ArgumentParser) -> None:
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
        "--up",
        choices=UP_AXES,
        help="the world axis the views take as up (default: the file's own, as a USD stage "
        "says, else y as glTF defines; z turns a file that breaks the rule; the window "
        "remembers it for the file)",
    )
    parser.add_argument(
        "--transparent",
        action="store_true",
        help="screenshot (or --frames PNGs) with a transparent background",
    )


def _add_clip_arguments(parser: argparse.ArgumentParser) -> None:
    clips = parser.add_argument_group(
        "animation", "play a clip off-screen: every frame from its start to its end"
    )
    source = clips.add_mutually_exclusive_group()
    source.add_argument(
        "--animation",
        metavar="NAME_OR_INDEX",
        help="one of the glTF file's own animations, by name or by index from 0",
    )
    source.add_argument(
        "--clip",
        metavar="FILE",
        help="a rigscope-clip .json file of keys, for any rig (6.837 ones included), or "
        "another glTF, FBX or USD file whose first animation is matched to the rig's "
        "joints by name (a Mixamo animation without skin)",
    )
    clips.add_argument("--movie", metavar="OUT.gif|OUT.mp4", help="render the clip as a movie")
    clips.add_argument("--frames", metavar="DIR", help="render the clip as numbered PNGs in DIR")
    clips.add_argument(
        "--export-frames",
        metavar="DIR",
        help="write the skin posed at each frame in DIR, one mesh a frame (see --format)",
    )
    clips.add_argument(
        "--format",
        choices=FRAME_MESH_FORMATS,
        default="obj",
        help="mesh format of --export-frames (default obj)",
    )
    clips.add_argument(
        "--fps", type=_fps, default=30.0, help="frames per second of the clip (default 30)"
    )
    clips.add_argument("--quiet", action="store_true", help="no progress or report lines on stderr")


def _add_skinning_arguments(parser: argparse.ArgumentParser) -> None:
    methods = parser.add_argument_group("skinning methods")
    methods.add_argument(
        "--skinning",
        choices=("lbs", "dqs", "cor"),
        help="skinning method of --screenshot, --export, --movie, --frames and "
        "--export-frames: linear blend (default), dual quaternions, centres of rotation",
    )
    methods.add_argument(
        "--report",
        action="store_true",
        help="print, per method, the volume ratio, area change percentiles, the largest "
        "difference from LBS and the joints whose regions change area most (at --pose, "
        "or over --animation / --clip at each method's worst frame)",
    )
    methods.add_argument("--json", metavar="OUT.json", help="also write the report as JSON")


def _is_batch(args: argparse.Namespace) -> bool:
    return bool(
        args.screenshot
        or args.export
        or args.movie
        or args.frames
        or args.export_frames
        or args.save_weights
        or args.report
        or args.json
    )


def main(argv: list[str] | None = None) -> int:
    args_list = sys.argv[1:] if argv is None else argv
    if args_list and args_list[0] == "lint":
        return lint.main(args_list[1:])
    parser = build_parser()
    try:
        args = parser.parse_args(args_list)
        if _is_batch(args):
            return _batch(args)
        if args.animation is not None or args.clip:
            raise UsageError(
                "--animation and --clip need --movie, --frames, --export-frames or --export"
            )
        if args.repairs or args.auto_weights:
            raise UsageError("weight repairs need --save-weights, --export or another output")
    except UsageError as error:
        print(f"rigscope: error: {error}", file=sys.stderr)
        return USAGE_ERROR
    except KeyboardInterrupt:
        print("rigscope: cancelled: nothing written", file=sys.stderr)
        return CANCELLED
    except Exception as error:  # no traceback reaches the user
        print(f"rigscope: error: {type(error).__name__}: {error}", file=sys.stderr)
        return USAGE_ERROR
    from app.window.launch import run_window  # Qt only when a window is wanted

    return run_window(args)


def load_state(args: argparse.Namespace):
    """The ViewerState the flags describe. Raises UsageError with a one-line reason."""
    from app.model import rig_source
    from app.model.state import ViewerState, to_radians
    from app.resources import SAMPLE_RIG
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
        report = None if getattr(args, "quiet", False) else _report_line
        automatic = args.max_influences if getattr(args, "auto_weights", False) else None
        rig = lint.repaired(rig, getattr(args, "repairs", []), report, automatic)
        state = ViewerState()
        state.set_rig(rig)
        _set_skinning(state, getattr(args, "skinning", None), report)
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
    state.set_up_axis(getattr(args, "up", None) or rig.up_axis or "y")  # the window's default
    return state


def _set_skinning(state, chosen: str | None, report) -> None:
    """Skin by ``chosen`` (--skinning), else by what the rig's file asks for (DQS), else
    LBS; ``report`` (or None) gets the line saying what the file asked for."""
    from app.model.state import file_skinning, method_label

    asked, text = file_skinning(state.rig)
    method = chosen or asked
    if method:
        state.set_skinning_method(method)
    if text and report is not None:
        shown = method_label(state.skinning_method) + (" (--skinning)" if chosen else "")
        report(f"{state.rig.name}: {text}; skinned by {shown}")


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


def _check_outputs(args: argparse.Namespace, movie_suffixes: tuple[str, ...]) -> bool:
    """Whether a clip is asked for; UsageError if the outputs asked for do not go together
    or a file's suffix is not one it can have."""
    if args.export and Path(args.export).suffix.lower() not in EXPORT_SUFFIXES:
        raise UsageError(f"--export: use one of {', '.join(EXPORT_SUFFIXES)}")
    if args.screenshot and Path(args.screenshot).suffix.lower() != ".png":
        raise UsageError("--screenshot: the image must be a .png file")
    if args.movie and Path(args.movie).suffix.lower() not in movie_suffixes:
        raise UsageError(f"--movie: use one of {', '.join(movie_suffixes)}")
    plays = args.movie or args.frames or args.export_frames
    has_clip = args.animation is not None or args.clip
    if plays and not has_clip:
        raise UsageError("--movie, --frames and --export-frames need --animation or --clip")
    if has_clip and args.export and not holds_rig(args.export):
        raise UsageError(
            "--export: only a .glb or USD file holds the clip; use --export-frames DIR for meshes"
        )
    if args.movie and args.transparent:
        raise UsageError("--transparent: a movie has no transparency; use --frames DIR")
    if args.save_weights and Path(args.save_weights).suffix.lower() != ".attach":
        raise UsageError("--save-weights: the weights file must be a .attach file")
    if args.json and not args.report:
        raise UsageError("--json: writes the report; add --report")
    if args.skinning not in (None, "lbs") and args.export and holds_rig(args.export):
        raise UsageError(
            "--skinning: a .glb or USD file holds the rig, which glTF and UsdSkel skin by LBS"
        )
    return bool(has_clip)


def _run_batch(args: argparse.Namespace) -> int:
    from app.render import offscreen

    has_clip = _check_outputs(args, offscreen.MOVIE_SUFFIXES)
    state = load_state(args)
    clip = load_clip(args, state.rig) if has_clip else None
    _prepare_skinning(args, state)
    progress = None if args.quiet else _ProgressLine()
    try:
        if args.save_weights:
            from skeleton_core import write_attach

            write_attach(args.save_weights, state.rig)
        if args.export:
            offscreen.export_posed_mesh(state, args.export, clip)
        if args.screenshot:
            offscreen.render_screenshot(
                state, args.screenshot, args.size, args.transparent, view=args.view
            )
        if args.movie:
            offscreen.write_movie(
                state, clip, args.movie, args.fps, args.size, args.view, progress=progress
            )
        if args.frames:
            offscreen.write_frame_images(
                state,
                clip,
                args.frames,
                args.fps,
                args.size,
                args.view,
                args.transparent,
                progress=progress,
            )
        if args.export_frames:
            offscreen.export_frame_meshes(
                state, clip, args.export_frames, args.fps, args.format, progress=progress
            )
        if args.report:
            from app.cli import report

            report.run(state, clip, args.fps, args.pose, args.json, progress=progress)
    except OSError as error:
        raise UsageError(f"cannot write {error.filename or ''}: {error.strerror}") from None
    except ValueError as error:
        raise UsageError(str(error)) from None
    finally:
        if progress is not None:
            progress.finish()
    return 0


def load_clip(args: argparse.Namespace, rig):
    """The Clip ``--animation`` or ``--clip`` names, for ``rig``. Raises UsageError."""
    from skeleton_core import RigFormatError, load_animations, read_clip
    from skeleton_core.io import holds_animations

    model = Path(args.model) if args.model else None
    if args.clip and holds_animations(args.clip):
        return _clip_from_file(args, rig)
    if args.clip:
        try:
            keys = read_clip(args.clip, rig.skeleton)
        except RigFormatError as error:
            raise UsageError(f"--clip: {error}") from None
        if len(keys) == 0:
            raise UsageError(f"--clip: {Path(args.clip).name} has no keys")
        return keys.to_clip(rig.skeleton)
    if model is None or not holds_animations(model):
        raise UsageError(
            "--animation: only a glTF or FBX file holds animations; give a rig's keys with --clip"
        )
    try:
        clips = load_animations(model, rig)
    except RigFormatError as error:
        raise UsageError(f"--animation: {error}") from None
    return choose_clip(clips, args.animation, model.name)


def _clip_from_file(args: argparse.Namespace, rig):
    """The first animation of the file ``--clip`` names, retargeted onto ``rig``; the
    match report on stderr. Raises UsageError."""
    from skeleton_core import RigFormatError
    from skeleton_core.animation import retarget
    from skeleton_core.io import load_skeleton_and_clips

    name = Path(args.clip).name
    try:
        source, clips = load_skeleton_and_clips(args.clip)
    except RigFormatError as error:
        raise UsageError(f"--clip: {error}") from None
    if not clips:
        raise UsageError(f"--clip: {name} has no animations")
    clip, match = retarget(clips[0], source, rig.skeleton)
    if not match.pairs:
        raise UsageError(f"--clip: no joint of {name} has a name of the rig's joints")
    if not args.quiet:
        _report_line(f"{name} {clip.name!r}: {match.line()}")
    return clip


def choose_clip(clips: list, wanted: str, file_name: str = "the file"):
    """The clip named ``wanted``, or else at index ``wanted``. UsageError naming the
    clips there are."""
    for clip in clips:
        if clip.name == wanted:
            return clip
    try:
        index = int(wanted)
    except ValueError:
        index = None
    if index is not None and 0 <= index < len(clips):
        return clips[index]
    if not clips:
        raise UsageError(f"--animation: {file_name} has no animations")
    listed = ", ".join(f"{k} {clip.name!r}" for k, clip in enumerate(clips))
    raise UsageError(
        f"--animation: no animation {wanted!r} in {file_name}; it has {len(clips)}: {listed}"
    )


def _prepare_skinning(args: argparse.Namespace, state) -> None:
    """Bind the methods the work needs now, CoR's precompute with a progress line."""
    from app.cli import report
    from app.render import offscreen

    methods = [state.skinning_method, *(report.available_methods() if args.report else ())]
    make = None if args.quiet else (lambda label: _ProgressLine(label=label))
    report.prepare_methods(state.rig, methods, offscreen.cache_folder(), make)


def _report_line(line: str) -> None:
    print(line, file=sys.stderr)


class _ProgressLine:
    """ "frame 12/60" on stderr, rewritten in place; ``finish`` ends the line."""

    def __init__(self, stream=None, label: str = "frame") -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.label = label
        self.shown = False

    def __call__(self, done: int, total: int) -> None:
        self.stream.write(f"\r{self.label} {done}/{total}")
        self.stream.flush()
        self.shown = True

    def finish(self) -> None:
        if self.shown:
            self.stream.write("\n")
            self.stream.flush()
            self.shown = False
