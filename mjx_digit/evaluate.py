"""`python -m mjx_digit.evaluate`: roll a policy out in MJX (batched) or native MuJoCo and summarise.

    python -m mjx_digit.evaluate --policy stand --seconds 10 --backend mjx --episodes 8 --json

Policies: `stand` (joint PD hold), `hand-tuned-slope|stair|command` (the gait controller with the
task's hand-tuned linear policy) or the path of an exported `.npz` policy. Terrains: `flat`,
`slope:DEG`, `varying:DEG,DEG,...`, `sine:AMP_M,WAVELENGTH_M`, `stairs:LENGTH_M,HEIGHT_M` (negative
height descends) or `train:slope|stair|command` (each episode a draw from a training distribution).
Every episode starts from the stand pose with uniform joint noise of +-`--noise` rad on the actuated
joints. An episode fails when the pelvis drops below `--fall-height` above the ground under it, the
torso tilts beyond 45 deg, or the simulator state is not finite.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import jax

from mjx_digit import env, export, policy, rollout, terrain
from mjx_digit.config import ControlConfig, EnvConfig, StandConfig, TerrainConfig, control_config
from mjx_digit.model import indices, load_mj_model, model_sha256, put_mjx

POLICIES = ("stand",) + tuple(f"hand-tuned-{t}" for t in policy.TASKS)
BACKENDS = ("mjx", "mujoco")
MAX_TILT = np.deg2rad(45.0)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m mjx_digit.evaluate", description=__doc__.split("\n\n")[0])
    add_episode_options(p)
    p.add_argument("--episodes", type=_positive_int, default=8)
    p.add_argument("--backend", default="mjx", choices=BACKENDS)
    p.add_argument("--fall-height", type=float, default=0.6, help="pelvis height (m) below which it fell")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    return p


def add_episode_options(p: argparse.ArgumentParser) -> None:
    """The options that define an episode (policy, terrain, length, seed, noise, command), shared with
    `python -m mjx_digit.render`."""
    p.add_argument("--policy", default="stand", type=_policy, help=f"{', '.join(POLICIES)} or PATH.npz")
    p.add_argument("--terrain", default="flat", type=_terrain, help="terrain spec (see above)")
    p.add_argument("--seconds", type=_positive, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--noise", type=float, default=0.02, help="initial joint noise (rad, uniform +-)")
    p.add_argument("--speed", type=float, default=0.3, help="commanded forward speed v_x^d (m/s)")
    p.add_argument("--lateral", type=float, default=0.0, help="commanded lateral speed v_y^d (m/s)")
    p.add_argument("--heading-deg", type=float, default=0.0, help="commanded heading phi^d (deg)")


def _policy(s: str) -> str:
    if s in POLICIES or s.endswith(".npz"):
        return s
    raise argparse.ArgumentTypeError(f"unknown policy {s!r}: expected one of {', '.join(POLICIES)} or a .npz file")


def _terrain(s: str) -> str:
    try:
        terrain.from_spec(s, jax.random.PRNGKey(0), 1)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return s


def _positive(s: str) -> float:
    v = float(s)
    if not v > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {s}")
    return v


def _positive_int(s: str) -> int:
    v = int(s)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {s}")
    return v


def _command(args, task: str) -> np.ndarray:
    if task == "command":
        return np.array([args.speed, args.lateral, np.deg2rad(args.heading_deg)], np.float32)
    return np.array([EnvConfig().terrain_speed, 0.0, 0.0], np.float32)


def checked_policy(path: str) -> tuple[export.Policy, ControlConfig]:
    """An exported policy and its task's controller constants; refuses a policy trained on another model
    or whose constants differ from this controller's (it would not behave as trained)."""
    pol = export.load_policy(path, expected_model_sha256=model_sha256())
    task_env = env.Env(pol.task)
    for key, value in env.export_fields(task_env, pol.action_offset).items():
        if not np.allclose(getattr(pol, key), value):
            raise export.PolicyFileError(f"{path}: {key} = {getattr(pol, key)} differs from this controller's {value}")
    return pol, task_env.ctrl


def load_walker(path: str, args) -> tuple[rollout.Walker, ControlConfig]:
    """An exported policy (checked_policy) as the controller's Walker, with its controller constants."""
    pol, cfg = checked_policy(path)
    walker = rollout.Walker(M=pol.M, mean=pol.obs_mean, std=pol.obs_std, offset=pol.action_offset, command=_command(args, pol.task))
    return walker, cfg


def setup(args, ix):
    """(controller, walker or None, nominal pelvis height, the controller's constants) for the chosen
    policy; the constants are the policy's task's (config.control_config)."""
    if args.policy == "stand":
        return rollout.standing(ix, StandConfig()), None, float(ix.stand_qpos[2]), ControlConfig()
    if args.policy.endswith(".npz"):
        walker, cfg = load_walker(args.policy, args)
        return rollout.walking(cfg), walker, cfg.nominal_height, cfg
    task = args.policy.removeprefix("hand-tuned-")
    cfg = control_config(task)
    walker = rollout.Walker(
        M=policy.hand_tuned(task, cfg),
        mean=np.zeros(policy.OBS_DIM, np.float32),
        std=np.ones(policy.OBS_DIM, np.float32),
        offset=policy.action_offset(task, cfg, EnvConfig().terrain_speed),
        command=_command(args, task),
    )
    return rollout.walking(cfg), walker, cfg.nominal_height, cfg


def run_episodes(args):
    """The episodes' logs, (episodes, T, ...) numpy arrays with the pelvis height taken above the
    ground under it, the nominal pelvis height and the controller's constants."""
    ix = indices()
    tcfg = TerrainConfig()
    ters = jax.device_get(terrain.from_spec(args.terrain, jax.random.PRNGKey(args.seed), args.episodes, tcfg))
    flat = args.terrain == "flat"
    m = load_mj_model("flat" if flat else "hfield", tcfg)
    controller, walker, nominal, cfg = setup(args, ix)
    n_control = int(round(args.seconds / cfg.control_dt))
    rng = np.random.default_rng(args.seed)
    noise = rng.uniform(-args.noise, args.noise, size=(args.episodes, 2, 6)).astype(np.float32)
    qpos0 = np.stack([rollout.perturbed_stand(ix, n, np) for n in noise])
    if args.backend == "mjx":
        fn = rollout.mjx_episode_fn(ix, cfg, controller, n_control, m.opt.timestep)
        mx = put_mjx(m)
        mx, axes = (mx, None) if flat else terrain.batch_model(mx, ters, tcfg)
        batched = jax.jit(jax.vmap(fn, in_axes=(axes, 0, None)))
        logs = rollout.StepLog(*(np.asarray(x) for x in jax.device_get(batched(mx, qpos0, walker))))
    else:
        eps = []
        for e, q in enumerate(qpos0):
            if not flat:
                terrain.set_native_hfield(m, terrain.Terrain(ters.family[e], ters.params[e]), tcfg)
            eps.append(rollout.mujoco_episode(m, ix, cfg, controller, n_control, q, walker))
        logs = rollout.StepLog(*(np.stack([_pad(getattr(e, f), n_control) for e in eps]) for f in rollout.StepLog._fields))
    ground = terrain.height(terrain.Terrain(ters.family[:, None], ters.params[:, None, :]), logs.pos[..., 0], logs.pos[..., 1], np)
    return logs._replace(pos=np.concatenate([logs.pos[..., :2], (logs.pos[..., 2] - ground)[..., None]], axis=-1)), nominal, cfg


def _pad(x, n):
    """Repeat the last row of an episode that ended early (NaN) up to n rows."""
    return np.concatenate([x, np.repeat(x[-1:], n - len(x), axis=0)]) if len(x) < n else x


def summarise(logs: rollout.StepLog, nominal_height: float, fall_height: float, control_dt: float) -> dict:
    """Per-batch summary: success rate, steps survived, worst attitude and height error, distance."""
    fell = (logs.pos[..., 2] < fall_height) | (np.abs(logs.rpy[..., 0]) > MAX_TILT) | (np.abs(logs.rpy[..., 1]) > MAX_TILT) | logs.nan
    T = fell.shape[1]
    first = np.where(fell.any(axis=1), fell.argmax(axis=1), T)
    alive = np.arange(T)[None, :] < first[:, None]
    with np.errstate(invalid="ignore"):
        roll = np.where(alive, np.abs(logs.rpy[..., 0]), 0.0).max(axis=1)
        pitch = np.where(alive, np.abs(logs.rpy[..., 1]), 0.0).max(axis=1)
        herr = np.where(alive, np.abs(logs.pos[..., 2] - nominal_height), 0.0).max(axis=1)
    last = np.clip(first - 1, 0, T - 1)
    dist = logs.pos[np.arange(len(first)), last, 0] - logs.pos[:, 0, 0]
    dur = np.maximum(first, 1) * control_dt
    return {
        "success_rate": float(np.mean(first == T)),
        "steps_mean": float(np.mean(first)),
        "roll_deg_max": float(np.rad2deg(roll.max())),
        "pitch_deg_max": float(np.rad2deg(pitch.max())),
        "height_err_m_max": float(herr.max()),
        "distance_m_mean": float(np.mean(dist)),
        "distance_m_min": float(np.min(dist)),
        "speed_mps_mean": float(np.mean(dist / dur)),
    }


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    t0 = time.time()
    try:
        logs, nominal, cfg = run_episodes(args)
    except export.PolicyFileError as error:
        parser.error(str(error))
    summary = summarise(logs, nominal, args.fall_height, cfg.control_dt)
    out = {"policy": args.policy, "terrain": args.terrain, "backend": args.backend, "episodes": args.episodes,
           "seconds": args.seconds, "seed": args.seed, "wall_s": round(time.time() - t0, 2), "summary": summary}
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
