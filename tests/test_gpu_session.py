"""experiments/gpu_session.sh's run specs (TASK[+MODIFIER...][@SEED]) turn into the trainer's arguments and
run names: checked with PYTHON=echo, so that each "training" prints the command line it was given."""

import os
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _train_lines(tmp_path, *specs, **env):
    runs, out = tmp_path / "runs", tmp_path / "out"
    full_env = dict(os.environ, PYTHON="echo", OUT=str(out), RUNS=str(runs),
                    MJX_DIGIT_COMPILE_CACHE=str(tmp_path / "cache"), **env)
    subprocess.run(["bash", "experiments/gpu_session.sh", "train", *specs], cwd=ROOT, env=full_env, check=True,
                   capture_output=True, text=True, timeout=120)
    return {p.stem: p.read_text().split() for p in runs.glob("*.log")}


def test_run_specs_map_to_trainer_arguments(tmp_path):
    lines = _train_lines(tmp_path, "stair+wide+init+long", "command+bigstep+init@3", LONG_SECONDS="10")
    assert set(lines) == {"stair_wide_init_long", "command_bigstep_init_seed3"}
    stair, command = lines["stair_wide_init_long"], lines["command_bigstep_init_seed3"]

    def value(args, flag):
        return args[args.index(flag) + 1]

    assert value(stair, "--task") == "stair" and value(stair, "--terrain-set") == "wide"
    assert value(stair, "--episode-seconds") == "10"  # +long, LONG_SECONDS
    assert value(stair, "--init") == "experiments/policies/stair.npz"
    assert value(stair, "--run-dir").endswith("stair_wide_init_long")
    assert "--keep-exports" in stair and "--keep-exports" in command  # every checkpoint's export comes back
    assert value(command, "--task") == "command" and value(command, "--seed") == "3"
    assert value(command, "--command-step") == "0.5"
    assert "--episode-seconds" not in command  # without +long the preset's episode length stands
    assert "--terrain-set" not in command


def test_long_defaults_to_twelve_seconds(tmp_path):
    lines = _train_lines(tmp_path, "stair+long")
    args = lines["stair_long"]
    assert args[args.index("--episode-seconds") + 1] == "12"


def test_pushy_inplace_and_the_push_window(tmp_path):
    lines = _train_lines(tmp_path, "command+init+pushy+inplace", "command+pushy", IN_PLACE="0.3", PUSH_WINDOW="1,5.5")
    assert set(lines) == {"command_init_pushy_inplace", "command_pushy"}
    both, pushy = lines["command_init_pushy_inplace"], lines["command_pushy"]
    assert both[both.index("--in-place-share") + 1] == "0.3"
    assert "--in-place-share" not in pushy
    for args in (both, pushy):
        overrides = [args[i + 1] for i, a in enumerate(args) if a == "--randomization"]
        assert overrides == ["push_probability=1.0", "push_force=50,150", "push_window=1,5.5"]
    plain = _train_lines(tmp_path / "b", "command+pushy")["command_pushy"]
    assert [plain[i + 1] for i, a in enumerate(plain) if a == "--randomization"] == ["push_probability=1.0", "push_force=50,150"]


def test_capped_pays_progress_up_to_cap_speed(tmp_path):
    lines = _train_lines(tmp_path, "slope+init+long+anchor+capped", "stair+capped", CAP_SPEED="0.22")
    assert set(lines) == {"slope_init_long_anchor_capped", "stair_capped"}
    for args in lines.values():
        assert args[args.index("--progress-cap-speed") + 1] == "0.22"
    plain = _train_lines(tmp_path / "b", "slope+capped", "slope@1")
    assert plain["slope_capped"][plain["slope_capped"].index("--progress-cap-speed") + 1] == "0.25"  # the default
    assert "--progress-cap-speed" not in plain["slope_seed1"]
