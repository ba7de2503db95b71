"""`python -m mjx_digit.render`: a small GIF and a 3-frame MP4 of the walking policy, read back and
checked frame by frame; bad options exit with code 2 and a missing GL backend with code 3.

The renders run the CLI in a subprocess, so MUJOCO_GL is chosen as a user's run chooses it (OSMesa
unless set). They are skipped, with the reason, only when no OpenGL context can be created here
(on a machine without a screen: apt-get install -y libosmesa6)."""

import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

SMALL = ["--policy", "hand-tuned-slope", "--terrain", "flat", "--width", "160", "--height", "120", "--fps", "10"]
MIN_PIXEL_STD = 10.0  # a frame with the robot on the checker floor is far from one colour (about 40 here)
MIN_FRAME_CHANGE = 1.0  # mean |difference| between the first and the last frame, grey levels


def _render(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mjx_digit.render", *args], capture_output=True, text=True,
                          env=env, timeout=300)


@pytest.fixture(scope="module")
def gl():
    """Skips unless an OpenGL context can be created the way the CLI creates one."""
    probe = "import mjx_digit.render, mujoco; mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 16, 16).close()"
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    if done.returncode != 0:
        backend = os.environ.get("MUJOCO_GL", "osmesa (the default)")
        last_line = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
        pytest.skip(f"no OpenGL context with MUJOCO_GL={backend} (without a screen: apt-get install -y "
                    f"libosmesa6): {last_line}")


def _check_frames(frames: list[np.ndarray], n: int) -> None:
    assert len(frames) == n
    assert all(f.shape == (120, 160, 3) for f in frames)
    assert min(float(f.std()) for f in frames) > MIN_PIXEL_STD, "a frame is (nearly) one colour"
    change = np.abs(frames[0].astype(np.float32) - frames[-1].astype(np.float32)).mean()
    assert change > MIN_FRAME_CHANGE, f"the first and last frames differ by only {change:.2f} grey levels"


def test_gif_and_snapshot(gl, tmp_path):
    gif, png = tmp_path / "walk.gif", tmp_path / "walk.png"
    done = _render(*SMALL, "--seconds", "1", "--out", str(gif), "--snapshot", str(png))
    assert done.returncode == 0, done.stderr
    with Image.open(gif) as im:
        frames = []
        for i in range(im.n_frames):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB")))
    _check_frames(frames, 10)  # 1 s at 10 fps
    snapshot = np.asarray(Image.open(png).convert("RGB"))
    assert snapshot.shape == (120, 160, 3) and snapshot.std() > MIN_PIXEL_STD


# Reading the MP4 back starts ffmpeg from this (JAX-initialised) process by fork + exec in one call, to
# which JAX's os.fork warning (Python code run in a forked child) does not apply.
@pytest.mark.filterwarnings(r"ignore:os\.fork\(\) was called:RuntimeWarning")
def test_mp4(gl, tmp_path):
    import imageio.v2 as imageio

    mp4 = tmp_path / "walk.mp4"
    done = _render(*SMALL, "--seconds", "0.3", "--out", str(mp4))  # 0.304 s simulated (38 control steps)
    assert done.returncode == 0, done.stderr
    assert "3 frames" in done.stdout
    _check_frames(imageio.mimread(mp4), 3)


@pytest.mark.parametrize("bad", [
    [],  # nothing to write
    ["--out", "walk.avi"],
    ["--snapshot", "walk.jpg"],
    ["--out", "walk.mp4", "--width", "161"],
    ["--out", "walk.gif", "--fps", "0"],
    ["--out", "walk.gif", "--policy", "run-fast"],
])
def test_bad_options_exit_2(bad, capsys):
    from mjx_digit import render

    with pytest.raises(SystemExit) as exit_:
        render.main(bad)
    assert exit_.value.code == 2
    assert "error:" in capsys.readouterr().err


def test_no_gl_backend_exit_3(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")} | {"MUJOCO_GL": "glfw"}
    done = _render("--seconds", "0.1", "--snapshot", str(tmp_path / "x.png"), env=env)
    assert done.returncode == 3, done.stderr
    assert "no OpenGL context with MUJOCO_GL='glfw'" in done.stderr
    assert not (tmp_path / "x.png").exists()
