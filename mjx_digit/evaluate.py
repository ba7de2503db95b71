"""`python -m mjx_digit.evaluate`: roll a policy out in MJX (batched) or native MuJoCo and summarise.

    python -m mjx_digit.evaluate --policy stand --seconds 10 --backend mjx --episodes 8 --json

Policies: `stand` (joint PD hold), `hand-tuned-slope|stair|command` (the gait controller with the
task's hand-tuned linear policy) or the path of an exported `.npz` policy. Terrains: `flat`,
`slope:DEG`, `varying:DEG,DEG,...`, `sine:AMP_M,WAVELENGTH_M`, `stairs:LENGTH_M,HEIGHT_M` (negative
height descends) or `train:slope|stair|command` (each episode a draw from a training distribution).
Every episode starts from the stand pose with uniform joint noise of +-`--noise` rad on the actuated
joints. An episode fails when the pelvis drops below `--fall-height` above the ground under it, the
torso tilts beyond EnvConfig.max_tilt, or the simulator state is not finite. `--push` (repeatable) pushes
the torso: N,SECONDS,DIRECTION_DEG[,AT_S] (0 deg forward, 90 left; default start 2 s). The metrics are
those of mjx_digit/metrics.py; `--json` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import jax

from mjx_digit import cli_args, disturbance, evaluation, export, randomize, terrain
from mjx_digit.evaluation import BACKENDS, POLICIES, checked_policy, load_policy  # noqa: F401 (the CLI's API)
from mjx_digit.model import GROUNDS


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m mjx_digit.evaluate", description=__doc__.split("\n\n")[0])
    add_episode_options(p)
    p.add_argument("--robot-limits", action="store_true",
                   help="native only: the controller clips the command to the trained range and limits how fast "
                        "the command policy's speeds change, as deploy.Controller does on the robot")
    p.add_argument("--episodes", type=cli_args.positive_int, default=8)
    p.add_argument("--backend", default="mjx", choices=BACKENDS)
    p.add_argument("--fall-height", type=cli_args.positive, default=0.6, help="pelvis height (m) below which it fell")
    p.add_argument("--workers", type=cli_args.positive_int, default=1, help="native backend: episodes on this many processes")
    p.add_argument("--json", action="store_true", help="print one JSON object (and nothing else) on stdout")
    return p


def add_episode_options(p: argparse.ArgumentParser) -> None:
    """The options that define an episode (policy, terrain, length, seed, noise, command), shared with
    `python -m mjx_digit.render`."""
    p.add_argument("--policy", default="stand", type=_policy, help=f"{', '.join(POLICIES)} or PATH.npz")
    p.add_argument("--terrain", default="flat", type=_terrain, help="terrain spec (see above)")
    p.add_argument("--seconds", type=cli_args.positive, default=10.0)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--noise", type=cli_args.non_negative, default=0.02, help="initial joint noise (rad, uniform +-)")
    p.add_argument("--speed", type=cli_args.finite, default=None,
                   help=f"commanded forward speed v_x^d (m/s); default {evaluation.COMMAND_SPEED} for command policies, "
                        "the training target 0.2 for terrain policies")
    p.add_argument("--lateral", type=cli_args.finite, default=0.0, help="commanded lateral speed v_y^d (m/s)")
    p.add_argument("--heading-deg", type=cli_args.finite, default=0.0, help="commanded heading phi^d (deg)")
    p.add_argument("--yaw-rate-deg", type=cli_args.finite, default=0.0, help="the commanded heading turns at this rate (deg/s)")
    p.add_argument("--accel", type=cli_args.non_negative, default=0.0, metavar="M_PER_S2",
                   help="ramp: v_x^d and v_y^d start at 0 and move to --speed / --lateral at this rate, then hold "
                        "(default 0: commanded from the first step)")
    p.add_argument("--ground", choices=GROUNDS, default=None,
                   help="what the terrain is made of (default: the ground the policy was trained on where it "
                        "carries the terrain, else the heightfield; flat ground: the plane)")
    p.add_argument("--dynamics", default="", type=cli_args.dynamics_spec, metavar="KEY=VALUE,...",
                   help="a fixed shift of the dynamics, keys " + ", ".join(randomize.SPEC_KEYS)
                        + " (e.g. mass=1.15,friction=0.5,delay_ms=5); default: the model's")
    p.add_argument("--push", action="append", default=[], type=_push, metavar="N,SECONDS,DIRECTION_DEG[,AT_S]",
                   help="a push on the torso (repeatable), e.g. 120,0.1,90,4: 120 N for 0.1 s to the left at 4 s")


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


def _push(s: str) -> str:
    try:
        disturbance.parse_push(s)
    except disturbance.PushSpecError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
    return s


def scenario(args) -> evaluation.Scenario:
    """The one scenario the command line describes."""
    return evaluation.Scenario(terrain=args.terrain, speed=args.speed, lateral=args.lateral, heading_deg=args.heading_deg,
                               yaw_rate_deg_s=args.yaw_rate_deg, pushes=tuple(args.push), dynamics=args.dynamics,
                               accel_mps2=getattr(args, "accel", 0.0))


def run_episodes(args, log: bool = False) -> evaluation.Result:
    """The command line's evaluation (evaluation.run of its one scenario)."""
    return evaluation.run(args.policy, [scenario(args)], args.episodes, args.seconds, args.backend, seed=args.seed,
                          noise=args.noise, fall_height=args.fall_height, log=log,
                          workers=getattr(args, "workers", 1), ground_name=getattr(args, "ground", None),
                          robot_limits=getattr(args, "robot_limits", False))


def main(argv=None) -> int:
    parser = _parser()
    args = parser.parse_args(argv)
    t0 = time.time()
    try:
        result = run_episodes(args)
    except (export.PolicyFileError, evaluation.EvaluationError) as error:
        parser.error(str(error))
    out = {"policy": args.policy, "terrain": args.terrain, "backend": args.backend, "episodes": args.episodes,
           "seconds": args.seconds, "seed": args.seed, "speed": args.speed, "lateral": args.lateral,
           "heading_deg": args.heading_deg, "yaw_rate_deg": args.yaw_rate_deg, "accel": args.accel,
           "robot_limits": args.robot_limits, "push": args.push,
           "dynamics": args.dynamics,
           "ground": result.ground, "wall_s": round(time.time() - t0, 2), "summary": result.summaries[0]}
    if args.json:
        print(json.dumps(out, allow_nan=False))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
