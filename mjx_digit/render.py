"""`python -m mjx_digit.render`: a video (MP4 or GIF) or a PNG snapshot of one native MuJoCo episode.

    python -m mjx_digit.render --policy hand-tuned-slope --terrain flat --seconds 10 --out runs/videos/walk.mp4

The episode is the one `python -m mjx_digit.evaluate --backend mujoco --episodes 1` runs with the same
policy, terrain, seed, noise and command options (see `python -m mjx_digit.evaluate --help` for the
policy and terrain specs). A camera tracks the robot from the front-right side. `--out` ending in .mp4
writes H.264 (needs the `video` extra: pip install -e '.[video]'); ending in .gif writes a GIF with
Pillow (GIF frame times are multiples of 10 ms, so 30 fps plays at about 33 fps). `--snapshot PATH.png`
writes the episode's last frame; alone it renders only that frame. On the box ground (`--ground boxes`,
a policy trained on it) the video shows the four boxes under the feet, the terrain's surface there, not
the whole terrain; `--ground hfield` draws it all.

OpenGL: with MUJOCO_GL unset this module selects OSMesa (software, any machine without a screen; needs
libOSMesa: apt-get install -y libosmesa6); set MUJOCO_GL=egl on a GPU machine. MUJOCO_GL is read when
mujoco is first imported, so import this module before mujoco (as `python -m` does).
Exit codes: 2 bad options, 3 no OpenGL backend or no video writer.
"""

from __future__ import annotations

import os

if "MUJOCO_GL" not in os.environ:
    os.environ["MUJOCO_GL"] = "osmesa"
    os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")

import argparse  # noqa: E402  (MUJOCO_GL must be set before mujoco is imported)
import pathlib  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

from mjx_digit import cli_args, disturbance, evaluate, evaluation, export, rollout  # noqa: E402
from mjx_digit.config import ControlConfig  # noqa: E402
from mjx_digit.model import indices  # noqa: E402

VIDEO_SUFFIXES = (".mp4", ".gif")
EXIT_NO_RENDERER = 3
# The tracking camera: distance (m) from the robot's centre of mass, azimuth (deg, 0 looks along +x, the
# walking direction; 135 looks back at the robot from its front-right) and elevation (deg, below horizon).
CAMERA_DISTANCE = 3.2
CAMERA_AZIMUTH = 135.0
CAMERA_ELEVATION = -25.0


class RendererUnavailable(RuntimeError):
    """No OpenGL context or no video writer could be created."""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m mjx_digit.render", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    evaluate.add_episode_options(p)
    p.add_argument("--out", type=pathlib.Path, help="video to write: PATH.mp4 or PATH.gif")
    p.add_argument("--snapshot", type=pathlib.Path, help="PNG of the last frame: PATH.png")
    p.add_argument("--fps", type=cli_args.positive_int, default=30, help="video frames per simulated second")
    p.add_argument("--width", type=cli_args.positive_int, default=640, help="frame width (px)")
    p.add_argument("--height", type=cli_args.positive_int, default=360, help="frame height (px)")
    return p


def _check(parser: argparse.ArgumentParser, args) -> None:
    if args.out is None and args.snapshot is None:
        parser.error("nothing to write: give --out PATH.mp4|PATH.gif and/or --snapshot PATH.png")
    if args.out is not None and args.out.suffix.lower() not in VIDEO_SUFFIXES:
        parser.error(f"--out {args.out}: expected a path ending in {' or '.join(VIDEO_SUFFIXES)}")
    if args.snapshot is not None and args.snapshot.suffix.lower() != ".png":
        parser.error(f"--snapshot {args.snapshot}: expected a path ending in .png")
    if args.out is not None and args.out.suffix.lower() == ".mp4" and (args.width % 2 or args.height % 2):
        parser.error(f"H.264 needs an even frame size, got --width {args.width} --height {args.height}")


def _gl_renderer(m: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    # The offscreen buffer in the model file is 1280x720; widen it in memory for larger frames.
    m.vis.global_.offwidth = max(m.vis.global_.offwidth, width)
    m.vis.global_.offheight = max(m.vis.global_.offheight, height)
    backend = os.environ.get("MUJOCO_GL", "")
    try:
        return mujoco.Renderer(m, height, width)
    except Exception as error:  # each GL backend fails in its own way (ImportError, OSError, mujoco.FatalError, ...)
        raise RendererUnavailable(
            f"no OpenGL context with MUJOCO_GL={backend!r}: {type(error).__name__}: {error}\n"
            "  without a screen: apt-get install -y libosmesa6, then MUJOCO_GL=osmesa (the default here);\n"
            "  on a GPU machine: MUJOCO_GL=egl") from error


class _Mp4Writer:
    """H.264 frames through imageio-ffmpeg (its wheel carries the ffmpeg binary)."""

    def __init__(self, path: pathlib.Path, fps: int):
        try:
            import imageio.v2 as imageio
        except ImportError as error:
            raise RendererUnavailable(f"writing {path} needs imageio and imageio-ffmpeg: "
                                      "pip install -e '.[video]' (or make video)") from error
        # macro_block_size=2: keep the (even) frame size instead of padding it to a multiple of 16.
        self._writer = imageio.get_writer(path, format="FFMPEG", fps=fps, codec="libx264",
                                          pixelformat="yuv420p", macro_block_size=2)

    def append(self, frame: np.ndarray) -> None:
        # The first frame starts ffmpeg by fork + exec in one call (subprocess), which JAX's warning
        # about os.fork in a multithreaded process (Python code run in the child) does not apply to.
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called", category=RuntimeWarning)
            self._writer.append_data(frame)

    def close(self) -> None:
        self._writer.close()


class _GifWriter:
    """GIF frames with Pillow, kept as palette images until the file is written at close."""

    def __init__(self, path: pathlib.Path, fps: int):
        self._path, self._fps, self._frames = path, fps, []

    def append(self, frame: np.ndarray) -> None:
        self._frames.append(Image.fromarray(frame).quantize(colors=256))

    def close(self) -> None:
        if self._frames:
            # disposal=1 and optimize=False keep every frame whole, so a reader sees each one.
            self._frames[0].save(self._path, save_all=True, append_images=self._frames[1:],
                                 duration=1000.0 / self._fps, loop=0, disposal=1, optimize=False)


def _writer(path: pathlib.Path, fps: int):
    path.parent.mkdir(parents=True, exist_ok=True)
    return _Mp4Writer(path, fps) if path.suffix.lower() == ".mp4" else _GifWriter(path, fps)


def _camera(ix) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = ix.torso_body  # the floating base; its subtree is the whole robot
    cam.distance, cam.azimuth, cam.elevation = CAMERA_DISTANCE, CAMERA_AZIMUTH, CAMERA_ELEVATION
    return cam


def render_episode(args) -> dict:
    """Runs the episode, writes `args.out` (a frame every 1/fps s of simulated time) and/or
    `args.snapshot` (the last state); returns the control steps done and the frames written."""
    ix = indices()
    # the episode evaluate's native backend plays (a bad .npz or spec fails here, before any rendering);
    # its heightfield is set before the renderer exists, whose GL context uploads it once
    ep = evaluation.native_setup(args.policy, evaluate.scenario(args), args.seconds, args.seed, args.noise,
                                 ground_name=args.ground)
    m, cfg = ep.m, ep.env.ctrl
    n_control = ep.env.n_control
    renderer = _gl_renderer(m, args.width, args.height)
    try:
        cam = _camera(ix)

        def frame(d) -> np.ndarray:
            renderer.update_scene(d, cam)
            # The model's lights are fixed in the world and their shadow map covers only a few metres
            # around them: move them along with the robot so it keeps its shadow (the headlight is the camera's).
            for light in renderer.scene.lights[:renderer.scene.nlight]:
                if not light.headlight:
                    light.pos[:2] += d.subtree_com[ix.torso_body, :2]
            return renderer.render()

        writer = _writer(args.out, args.fps) if args.out is not None else None
        done = {"steps": 0, "frames": 0}
        last = []  # the MjData, kept for the snapshot

        def on_step(d) -> None:
            done["steps"] += 1
            # Frame k shows the state at the end of the first control step at or past (k + 1) / fps s.
            if writer is not None and done["steps"] * cfg.control_dt * args.fps >= done["frames"] + 1 - 1e-9:
                writer.append(frame(d))
                done["frames"] += 1
            last[:1] = [d]

        try:
            acc, _ = rollout.native_episode(m, ep.env, ep.walker, ep.qpos0, ep.terrain, ep.command, ep.command_rate,
                                            ep.pushes, stop_on_fall=False, on_step=on_step, dyn=ep.dyn,
                                            command_goal=ep.command_goal)
        finally:
            if writer is not None:
                writer.close()
        if args.snapshot is not None:
            args.snapshot.parent.mkdir(parents=True, exist_ok=True)
            Image.fromarray(frame(last[0])).save(args.snapshot)
    finally:
        renderer.close()
    return done | {"of_steps": n_control, "distance_m": float(last[0].qpos[0] - ep.qpos0[0]) if last else 0.0}


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    _check(parser, args)
    try:
        done = render_episode(args)
    except (export.PolicyFileError, evaluation.EvaluationError, disturbance.PushSpecError) as error:
        parser.error(str(error))
    except RendererUnavailable as error:
        print(f"{parser.prog}: error: {error}", file=sys.stderr)
        return EXIT_NO_RENDERER
    seconds = done["steps"] * ControlConfig().control_dt
    if done["steps"] < done["of_steps"]:
        print(f"the simulation became non-finite after {seconds:.2f} s of {args.seconds:g} s", file=sys.stderr)
    if args.out is not None:
        print(f"wrote {args.out}: {done['frames']} frames at {args.fps} fps, {args.width}x{args.height}, "
              f"{seconds:.2f} s simulated, robot moved {done['distance_m']:+.2f} m along x")
    if args.snapshot is not None:
        print(f"wrote {args.snapshot}: the state at {seconds:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
