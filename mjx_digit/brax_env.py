"""Our training environment as a brax `Env`, so that brax's own trainers (PPO, ARS) train on exactly the
model, terrains, rewards, terminations and control rate our ARS trains on: `reset` and `step` are
env.reset and env.step, nothing else.

- Each `reset(rng)` draws the episode's terrain from the task's training distribution (terrain.sample),
  inside the compiled function. brax's VmapWrapper batches the state, not the model, so the ground must be
  one whose per-member part is a function of the state: the box ground (ground.py: the boxes under the feet
  are placed from the state at every step) or the plane. The heightfield's per-member data cannot be
  batched this way and is refused.
- controller "joint" (the baseline, joint_space.py): action (12,) in [-1, 1], observation (49,).
  controller "walk" (the paper's task space): action (5,) = the raw policy output, mapped as the linear
  policy's is (offset + action_scale * action, clipped; policy.act with M = identity), observation the
  12 of Section III-B; a linear brax policy on it is then a linear policy of ours (baselines.py exports it
  as one).
- `metrics` carry the step's progress along the heading and whether it fell; `info` nothing of ours, so
  brax's wrappers (episode length, auto-reset) work unchanged. The episode length is the env's
  (EnvConfig.episode_seconds): the env's own `done` at its end agrees with brax's EpisodeWrapper.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
from brax.envs import base

from mjx_digit import env as envlib, gait, policy, terrain
from mjx_digit.config import EnvConfig
from mjx_digit.model import put_mjx

BRAX_GROUNDS = ("boxes", "flat")


class DigitEnv(base.Env):
    """A brax Env over mjx_digit.env (see the module docstring)."""

    def __init__(self, task: str, controller: str = "joint", ground: str = "", episode_seconds: float | None = None,
                 env_cfg: EnvConfig | None = None):
        cfg = env_cfg or EnvConfig()
        if episode_seconds is not None:
            cfg = dataclasses.replace(cfg, episode_seconds=episode_seconds)
        if controller not in ("joint", "walk"):
            raise ValueError(f"controller {controller!r}: brax's trainers train 'joint' or 'walk'")
        self.env = envlib.Env(task, env=cfg, controller=controller, ground=ground)
        if self.env.ground not in BRAX_GROUNDS:
            raise ValueError(f"ground {self.env.ground!r}: brax batches the state, not the model, so its trainers need a "
                             f"ground placed from the state ({' or '.join(BRAX_GROUNDS)}; ground.py)")
        if self.env.ground == "flat" and task != "command":
            raise ValueError(f"the {task} task's terrains need the box ground, not a plane")
        self._mx = put_mjx(self.env.mj_model())
        self.offset = policy.action_offset(task, self.env.ctrl, cfg.terrain_speed)
        # policy.act maps the raw action with M = identity, so its observation argument is the action: the
        # terrain tasks' step feed-forward (on v_x^d of the observation) must be off here. It is zero at their
        # training speed, the only one training commands, so the policy trained is the same; evaluating the
        # export (our controller) applies it as for every linear policy.
        self._act_ctrl = dataclasses.replace(self.env.ctrl, step_feedforward_speed=None)

    @property
    def episode_length(self) -> int:
        return self.env.n_control

    @property
    def observation_size(self) -> int:
        return self.env.obs_dim

    @property
    def action_size(self) -> int:
        return self.env.action_dim

    @property
    def backend(self) -> str:
        return "mjx"

    def _action(self, raw, s: envlib.EnvState):
        if self.env.controller == "joint":
            return jnp.clip(raw, -1.0, 1.0)
        eye = jnp.eye(policy.ACTION_DIM)
        # the lateral feed-forward reads the command, not the observation: it stays on, as in env.act
        return policy.act(eye, raw, 0.0, 1.0, jnp.asarray(self.offset), self._act_ctrl, jnp,
                          gait.lateral_command(s.gait, s.command, jnp))

    def reset(self, rng: jax.Array) -> base.State:
        k_ter, k_ep = jax.random.split(rng)
        ter = terrain.sample(k_ter, terrain.training_distribution(self.env.task, self.env.terrain_set), 1, self.env.terrain_cfg)
        ter = jax.tree_util.tree_map(lambda x: x[0], ter)
        s = envlib.reset(self.env, self._mx, k_ep, ter)
        zero = jnp.asarray(0.0)
        return base.State(pipeline_state=s, obs=s.obs, reward=zero, done=zero,
                          metrics={"progress": zero, "fell": zero}, info={})

    def step(self, state: base.State, action: jax.Array) -> base.State:
        s0 = state.pipeline_state
        s = envlib.step(self.env, self._mx, s0, self._action(action, s0))
        heading = jnp.array([jnp.cos(s.command[2]), jnp.sin(s.command[2])])
        progress = jnp.dot(s.data.qpos[0:2] - s0.data.qpos[0:2], heading)
        return state.replace(pipeline_state=s, obs=s.obs, reward=s.reward, done=s.done.astype(jnp.float32),
                             metrics={**state.metrics, "progress": jnp.where(s0.done, 0.0, progress),
                                      "fell": s.fell.astype(jnp.float32)})

