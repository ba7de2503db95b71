"""The cost of Digit's motor limits (mjx_digit/actuator.py) beside the simulation step they run in:

    python experiments/bench_actuator.py [BATCH]

jit(vmap(actuator.apply)) (torque-speed envelope and toe diamond, flags on) against jit(vmap(mjx.step)) of
the box-ground model, BATCH members (default 32), each timed over repeated calls after its compilation.
"""

import argparse
import sys
import time

import jax
import jax.numpy as jnp

from mjx_digit import actuator, cli_args, model


def _time(fn, args, n):
    jax.block_until_ready(fn(*args))
    t = time.perf_counter()
    for _ in range(n):
        out = fn(*args)
    jax.block_until_ready(out)
    return (time.perf_counter() - t) / n


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python experiments/bench_actuator.py", description=__doc__.split("\n\n")[0])
    p.add_argument("batch", nargs="?", type=cli_args.positive_int, default=32, help="batch members (default 32)")
    batch = p.parse_args(argv).batch
    u, qd = jnp.full((batch, 2, 6), 50.0), jnp.full((batch, 2, 6), 5.0)
    motors = jax.jit(jax.vmap(lambda u, qd: actuator.apply(u, qd, 1.0, 1.0, jnp)))
    mx = model.put_mjx(model.load_mj_model("boxes"))
    mj = model.mjx()
    d = jax.vmap(lambda _: mj.make_data(mx))(jnp.arange(batch))
    step = jax.jit(jax.vmap(lambda d: mj.step(mx, d)))
    ta, ts = _time(motors, (u, qd), 2000), _time(lambda d: step(d).qpos, (d,), 50)
    print(f"{jax.devices()[0].device_kind}, batch {batch}: actuator.apply {ta * 1e6:.1f} us per call, "
          f"mjx.step (box ground) {ts * 1e3:.2f} ms per call, ratio {ta / ts:.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
