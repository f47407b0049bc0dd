"""Batch work with no window and no X server: screenshots, posed-mesh exports, and a
clip's frames as a movie, numbered images or one mesh per frame.

The clip renderers take a ``progress(done, total)`` callback and a ``cancelled()``
check, so a window can drive them from a progress dialog with a Cancel button; the
command line prints a progress line and cancels by Ctrl+C. Whatever stops them
(``Cancelled``, KeyboardInterrupt, any error), they leave no half-written output: each
writes to a temporary file or folder beside its target and renames it at the end.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pyvista as pv

from app.model.state import ViewerState, clip_frame
from app.render.mesh_formats import frame_mesh_format, mesh_format
from app.render.scene import Scene, configure_plotter
from skeleton_core import Clip, Rig
from skeleton_core.errors import Cancelled  # what the ``cancelled`` checks raise

MOVIE_SUFFIXES = (".gif", ".mp4")
MAX_FRAMES = 100_000
# mp4 through libx264 at the quality imageio-ffmpeg calls 8 of 10 (0 worst, 10 best).
MP4_QUALITY = 8

Progress = Callable[[int, int], None]
CancelCheck = Callable[[], bool]


def cache_folder() -> Path:
    """The application's cache folder without Qt, where CoR's precomputation is kept:
    the folder the window's QStandardPaths.CacheLocation names on Linux,
    $XDG_CACHE_HOME (else ~/.cache) / Rigscope / Rigscope."""
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "Rigscope" / "Rigscope"


def render_screenshot(
    state: ViewerState,
    path: str | os.PathLike,
    size: tuple[int, int] = (1024, 768),
    transparent: bool = False,
    camera: pv.Camera | None = None,
    view: str = "front",
    camera_aspect: float | None = None,
) -> None:
    """Render the state's rig off-screen to a PNG: fitted and seen from ``view``, or
    through ``camera`` (the window's, for "the view as shown"; give the window's
    width / height as ``camera_aspect`` so all it showed stays in the picture)."""
    plotter = pv.Plotter(off_screen=True, window_size=size)
    scene = None
    try:
        configure_plotter(plotter, anti_aliasing="ssaa")
        scene = Scene(plotter, state)
        if camera is None:
            scene.view(view)
        else:
            plotter.camera = camera.copy()
            plotter.camera_set = True  # or pyvista resets the camera on first render
            if camera_aspect:
                _keep_visible(plotter.camera, camera_aspect, size[0] / size[1])
            plotter.reset_camera_clipping_range()
        if transparent:  # a gradient background is drawn opaque: drop it
            plotter.renderer.GradientBackgroundOff()
        plotter.screenshot(str(path), transparent_background=transparent)
    finally:
        _close(plotter, scene)


def _close(plotter: pv.Plotter, scene: Scene | None) -> None:
    """Take the scene off the state it follows, and close the plotter."""
    if scene is not None:
        scene.remove()
    plotter.close()


def _keep_visible(camera: pv.Camera, shown_aspect: float, image_aspect: float) -> None:
    """Widen the (vertical) view angle so the image holds everything the window showed."""
    tan_half = np.tan(np.radians(camera.view_angle) / 2)
    tan_half = max(tan_half, tan_half * shown_aspect / image_aspect)
    camera.view_angle = float(np.degrees(2 * np.arctan(tan_half)))


def export_posed_mesh(
    state: ViewerState, path: str | os.PathLike, clip: Clip | None = None
) -> None:
    """Write the skin on screen (``state.posed_points()``: the shown pose, a clip frame's
    translations, scales and morph weights included, skinned by the state's method) as
    OBJ (original vertex order and faces), PLY, STL or VTP; or, as .glb or USD (.usda,
    .usdc, .usdz), the whole rig (skeleton, skin, weights) in the shown pose, the shown
    morph weights applied (.glb) or as its blend shape weights (USD), with ``clip`` as its
    animation if given (only those hold one; their viewers skin by LBS, as the formats
    define)."""
    path = Path(path)
    chosen = mesh_format(path)
    if chosen.write_rig is not None:
        chosen.write_rig(state, path, clip)
        return
    if clip is not None:
        raise ValueError(
            f"cannot put an animation in {path.name}: only a .glb or USD file holds one"
        )
    chosen.write_skin(state.rig, state.posed_points(), path)


# --- clips ------------------------------------------------------------------------


def frame_times(clip: Clip, fps: float) -> np.ndarray:
    """The times of a clip's frames at ``fps``: evenly spaced from ``clip.start`` to
    ``clip.end``, both included, as near 1 / fps apart as a whole number of steps
    allows (round(duration * fps) steps); one frame for a clip of no duration."""
    if not fps > 0:
        raise ValueError(f"frames per second must be positive, not {fps}")
    steps = round(clip.duration * fps)
    if steps + 1 > MAX_FRAMES:
        raise ValueError(
            f"{clip.duration:g} s at {fps:g} fps is {steps + 1} frames (at most {MAX_FRAMES})"
        )
    return np.linspace(clip.start, clip.end, steps + 1)


class _ClipScene(Scene):
    """A Scene whose camera fits given bounds (the whole clip's) instead of the pose's."""

    fixed_bounds: tuple[float, ...] | None = None

    def bounds(self) -> tuple[float, ...]:
        return self.fixed_bounds if self.fixed_bounds is not None else super().bounds()


def clip_bounds(
    rig: Rig, clip: Clip, times: np.ndarray, pad: float, method: str = "lbs"
) -> tuple[float, ...]:
    """(x0, x1, y0, y1, z0, z1) holding the skin (skinned by ``method``) and the joints
    at every one of ``times``, padded by ``pad``: one camera that frames the whole
    motion."""
    low, high = np.full(3, np.inf), np.full(3, -np.inf)
    points = np.empty((rig.num_vertices, 3), dtype=np.float32)
    poses = clip.sample_many(times)
    for k in range(len(poses)):
        frame = clip_frame(poses, k)
        frame.skin(rig, method, out=points)
        joints = frame.world_transforms(rig)[:, :3, 3]
        low = np.minimum(low, np.minimum(points.min(axis=0), joints.min(axis=0)))
        high = np.maximum(high, np.maximum(points.max(axis=0), joints.max(axis=0)))
    low, high = low - pad, high + pad
    return (low[0], high[0], low[1], high[1], low[2], high[2])


def render_clip(
    state: ViewerState,
    clip: Clip,
    times: np.ndarray,
    on_frame: Callable[[int, np.ndarray], None],
    size: tuple[int, int] = (640, 480),
    view: str = "front",
    transparent: bool = False,
    progress: Progress | None = None,
    cancelled: CancelCheck | None = None,
) -> None:
    """Render ``clip`` at each of ``times`` off-screen, as the state shows the rig (mode,
    selected joint, colour map, skinning methods), calling ``on_frame(k, image)`` with
    each (H, W, 3) uint8 image (RGBA (H, W, 4) when ``transparent``), then
    ``progress(k + 1, len(times))``.

    One plotter and one scene serve every frame: each pose is written into the scene's
    arrays in place. The camera, seen from ``view``, is fitted once to the whole motion
    and stays fixed. Raises Cancelled when ``cancelled()`` turns true (checked before
    each frame).
    """
    rig = state.rig
    plotter = pv.Plotter(off_screen=True, window_size=size)
    scene = None
    try:
        configure_plotter(plotter, anti_aliasing="ssaa")
        scene = _ClipScene(plotter, state)
        scene.fixed_bounds = clip_bounds(rig, clip, times, scene.radius, state.skinning_method)
        scene.view(view)
        if transparent:
            plotter.renderer.GradientBackgroundOff()
        poses = clip.sample_many(times)
        for k in range(len(poses)):
            if cancelled is not None and cancelled():
                raise Cancelled("cancelled")
            scene.show(clip_frame(poses, k))
            plotter.reset_camera_clipping_range()
            plotter.render()  # screenshot renders only a plotter's first frame itself
            image = plotter.screenshot(transparent_background=transparent, return_img=True)
            on_frame(k, np.asarray(image))
            if progress is not None:
                progress(k + 1, len(poses))
    finally:
        _close(plotter, scene)


@contextmanager
def _temporary_file(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path``, with its suffix (writers go by the suffix),
    renamed to ``path`` if the block succeeds and removed whatever stops it."""
    fd, name = tempfile.mkstemp(
        prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent
    )
    os.close(fd)
    temporary = Path(name)
    temporary.chmod(0o666 & ~_UMASK)  # mkstemp's 0600 would stay on the result
    try:
        yield temporary
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise


@contextmanager
def _temporary_folder(folder: Path) -> Iterator[Path]:
    """A temporary folder beside ``folder``, renamed to it if the block succeeds (an
    existing ``folder`` must be empty) and removed with its contents whatever stops it."""
    _check_empty(folder)
    temporary = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".tmp", dir=folder.parent))
    temporary.chmod(0o777 & ~_UMASK)  # as a folder made by mkdir
    try:
        yield temporary
        _check_empty(folder)
        if folder.is_dir():
            folder.rmdir()
        os.replace(temporary, folder)
    except BaseException:
        shutil.rmtree(temporary, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once, at import: os.umask sets it to read it, which other threads would see.
_UMASK = _umask()


def _check_empty(folder: Path) -> None:
    if folder.exists() and (not folder.is_dir() or any(folder.iterdir())):
        what = "is not empty" if folder.is_dir() else "is a file, not a folder"
        raise ValueError(f"{folder} {what}: give a new or empty folder")


def frame_name(k: int, count: int, suffix: str) -> str:
    """``frame_0001.png``: frame k (from 0) of ``count``, numbered from 1, zero-padded
    to at least 4 digits so the names sort in order."""
    return f"frame_{k + 1:0{max(4, len(str(count)))}d}{suffix}"


def write_movie(
    state: ViewerState,
    clip: Clip,
    path: str | os.PathLike,
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
    view: str = "front",
    progress: Progress | None = None,
    cancelled: CancelCheck | None = None,
) -> int:
    """Render ``clip`` (see ``render_clip``) into a looping GIF or an H.264 mp4 at
    ``fps``; the number of frames. An mp4 of odd width or height gets one more column
    or row, repeating the edge (H.264's 4:2:0 colour needs even sides)."""
    import imageio.v3 as iio  # imported here: only movies need them

    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MOVIE_SUFFIXES:
        raise ValueError(f"cannot write {path.name}: a movie is one of {', '.join(MOVIE_SUFFIXES)}")
    times = frame_times(clip, fps)
    with _temporary_file(path) as temporary:
        if suffix == ".gif":
            frames: list[np.ndarray] = []
            render_clip(
                state,
                clip,
                times,
                lambda k, image: frames.append(image),
                size,
                view,
                progress=progress,
                cancelled=cancelled,
            )
            iio.imwrite(
                temporary,
                quantize_frames(frames, _movie_colormap(state)),
                plugin="pillow",
                extension=".gif",
                duration=1000.0 / fps,
                loop=0,
            )
        else:
            _write_mp4(state, clip, times, temporary, fps, size, view, progress, cancelled)
    return len(times)


# GIF colours: one palette for every frame (per-frame adaptive palettes flicker, and
# band the weights' colour bar): median cuts of the frames' grey pixels (background,
# unweighted skin) and of their coloured ones, each with its own share of the palette,
# plus GIF_COLORMAP_ENTRIES of the colour map itself.
GIF_COLORS = 256
GIF_COLORMAP_ENTRIES = 48
GIF_COLORED_SHARE = 0.45  # of what the colour map leaves, when there are coloured pixels
GIF_SAMPLED_FRAMES = 9
COLORED_CHROMA = 24  # max - min of R, G, B above which a pixel counts as coloured


def _movie_colormap(state: ViewerState) -> str | None:
    from app.model.state import DisplayMode

    return state.colormap if state.display_mode is DisplayMode.WEIGHTS else None


def _median_cut(pixels: np.ndarray, count: int) -> np.ndarray:
    """At most ``count`` colours (K, 3) uint8 standing for (N, 3) ``pixels``."""
    from PIL import Image

    if len(pixels) == 0 or count <= 0:
        return np.zeros((0, 3), dtype=np.uint8)
    cut = Image.fromarray(np.ascontiguousarray(pixels[None])).quantize(
        count, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE
    )
    used = np.unique(np.asarray(cut))
    return np.asarray(cut.getpalette()[: 3 * count], dtype=np.uint8).reshape(-1, 3)[used]


def quantize_frames(frames: list[np.ndarray], colormap: str | None = None) -> np.ndarray:
    """(T, H, W, 3) uint8: the RGB frames mapped, without dithering, onto one shared
    palette of at most 256 colours, so a GIF writer stores each frame exactly."""
    import matplotlib
    from PIL import Image

    step = max(1, len(frames) // GIF_SAMPLED_FRAMES)
    pixels = np.concatenate([f[..., :3].reshape(-1, 3) for f in frames[::step]])
    chroma = pixels.max(axis=1).astype(np.int16) - pixels.min(axis=1)
    colored, grey = pixels[chroma > COLORED_CHROMA], pixels[chroma <= COLORED_CHROMA]
    extra = np.zeros((0, 3), dtype=np.uint8)
    if colormap is not None:
        table = matplotlib.colormaps[colormap](np.linspace(0.0, 1.0, GIF_COLORMAP_ENTRIES))
        extra = (table[:, :3] * 255).round().astype(np.uint8)
    left = GIF_COLORS - len(extra)
    colored_count = round(GIF_COLORED_SHARE * left) if len(colored) else 0
    colors = np.vstack(
        [_median_cut(grey, left - colored_count), _median_cut(colored, colored_count), extra]
    )
    palette = Image.new("P", (1, 1))
    palette.putpalette(colors.reshape(-1).tolist())
    return np.stack(
        [
            np.asarray(
                Image.fromarray(np.ascontiguousarray(f[..., :3]))
                .quantize(palette=palette, dither=Image.Dither.NONE)
                .convert("RGB")
            )
            for f in frames
        ]
    )


def _write_mp4(state, clip, times, path, fps, size, view, progress, cancelled) -> None:
    import imageio_ffmpeg

    width, height = size[0] + size[0] % 2, size[1] + size[1] % 2
    writer = imageio_ffmpeg.write_frames(
        str(path),
        (width, height),
        fps=fps,
        codec="libx264",
        quality=MP4_QUALITY,
        macro_block_size=1,
        output_params=["-movflags", "+faststart"],
    )
    writer.send(None)  # start ffmpeg

    def send(k: int, image: np.ndarray) -> None:
        if image.shape[:2] != (height, width):
            image = np.pad(
                image,
                ((0, height - image.shape[0]), (0, width - image.shape[1]), (0, 0)),
                mode="edge",
            )
        writer.send(np.ascontiguousarray(image))

    try:
        render_clip(state, clip, times, send, size, view, progress=progress, cancelled=cancelled)
    finally:
        writer.close()


def write_frame_images(
    state: ViewerState,
    clip: Clip,
    folder: str | os.PathLike,
    fps: float = 30.0,
    size: tuple[int, int] = (640, 480),
    view: str = "front",
    transparent: bool = False,
    progress: Progress | None = None,
    cancelled: CancelCheck | None = None,
) -> int:
    """Render ``clip`` (see ``render_clip``) into ``folder`` (new, or empty) as numbered
    PNGs, ``frame_0001.png`` at ``clip.start``; the number of frames."""
    import imageio.v3 as iio

    folder = Path(folder)
    times = frame_times(clip, fps)
    with _temporary_folder(folder) as temporary:

        def save(k: int, image: np.ndarray) -> None:
            iio.imwrite(temporary / frame_name(k, len(times), ".png"), image, extension=".png")

        render_clip(
            state,
            clip,
            times,
            save,
            size,
            view,
            transparent,
            progress=progress,
            cancelled=cancelled,
        )
    return len(times)


def export_frame_meshes(
    state: ViewerState,
    clip: Clip,
    folder: str | os.PathLike,
    fps: float = 30.0,
    mesh_format: str = "obj",
    progress: Progress | None = None,
    cancelled: CancelCheck | None = None,
) -> int:
    """Write the skin posed at each frame of ``clip`` into ``folder`` (new, or empty) as
    ``frame_0001.obj`` ... (or .ply, .vtp): each frame's pose and morph weights skinned
    by the state's method, as the viewport shows that frame; the number of frames."""
    write_skin = frame_mesh_format(mesh_format).write_skin
    folder = Path(folder)
    rig = state.rig
    times = frame_times(clip, fps)
    poses = clip.sample_many(times)
    with _temporary_folder(folder) as temporary:
        for k in range(len(poses)):
            if cancelled is not None and cancelled():
                raise Cancelled("cancelled")
            points = clip_frame(poses, k).skin(rig, state.skinning_method)
            write_skin(rig, points, temporary / frame_name(k, len(times), f".{mesh_format}"))
            if progress is not None:
                progress(k + 1, len(poses))
    return len(times)
