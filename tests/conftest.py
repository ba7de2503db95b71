"""Test-session setup: runs before any test module is imported, so before anything compiles.

- JAX's persistent compilation cache in <repo>/.jax_cache (or $JAX_COMPILATION_CACHE_DIR), every entry
  kept, so a second run of the suite skips XLA compilation (tracing is never cached).
- Tests run on the CPU unless JAX_PLATFORMS says otherwise, so results do not depend on which
  accelerator a machine happens to have.
"""

import importlib.util
import os
import pathlib
import sys

import pytest

os.environ.setdefault("JAX_PLATFORMS", "cpu")

import jax  # noqa: E402  (the environment above must be set before JAX initialises)

REPO = pathlib.Path(__file__).resolve().parents[1]
CACHE_DIR = os.environ.get("JAX_COMPILATION_CACHE_DIR") or str(REPO / ".jax_cache")

jax.config.update("jax_compilation_cache_dir", CACHE_DIR)
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", -1)


@pytest.fixture
def experiment_script():
    """Load a script of experiments/ as a module: `experiment_script("targets")` is experiments/targets.py
    (the scripts import their siblings, so experiments/ goes on sys.path first)."""

    def load(name):
        path = REPO / "experiments" / f"{name}.py"
        if not path.is_file():
            raise FileNotFoundError(f"no experiments script {path}")
        if str(path.parent) not in sys.path:
            sys.path.insert(0, str(path.parent))
        spec = importlib.util.spec_from_file_location(f"{name}_exp", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod

    return load


@pytest.fixture
def carried_over(tmp_path, monkeypatch):
    """`carried_over(POLICY, **changes)`: the policy file carried over (export.recontrol) to its task's
    controller with `changes` (ControlConfig fields), written under tmp_path, and the evaluation's
    env.control_config patched to that controller so the file loads under it; returns the file's path."""
    import dataclasses

    from mjx_digit import config, export
    from mjx_digit import env as envlib

    def carry(policy, **changes):
        ctrl = dataclasses.replace(config.control_config(export.load_policy(policy).task), **changes)
        path = tmp_path / ("carried_" + "_".join(f"{k}{v}" for k, v in changes.items()) + ".npz")
        export.recontrol(policy, str(path), ctrl, "a test")
        monkeypatch.setattr(envlib, "control_config", lambda task: ctrl)
        return str(path)

    return carry
