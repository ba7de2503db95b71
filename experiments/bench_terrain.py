"""Cost per MJX step of a foot-sized box resting on the ground: plane vs per-member heightfield at several
resolutions vs plane + stair boxes. CPU, batch B, timestep 0.004, iterations 4 / ls 8, jit(vmap(scan))."""
import argparse, re, time, json, dataclasses
import jax, jax.numpy as jnp, numpy as np, mujoco
from mjx_digit.model import mjx as _mjx_module

mjx = _mjx_module()
from mjx_digit import cli_args
from mjx_digit import terrain as T
from mjx_digit.config import TerrainConfig

VARIANTS = ["plane", "stairboxes10", "h256x32", "h512x32", "h256x3", "h512x3", "h1024x3"]


def _variant(s: str) -> str:
    if s == "plane" or re.fullmatch(r"stairboxes[1-9][0-9]*", s) or re.fullmatch(r"h([2-9]|[1-9][0-9]+)x([2-9]|[1-9][0-9]+)", s):
        return s
    raise argparse.ArgumentTypeError(f"{s!r}: expected plane, stairboxesN or hNCOLxNROW (each >= 2), e.g. {' '.join(VARIANTS)}")


_p = argparse.ArgumentParser(prog="python experiments/bench_terrain.py", description=__doc__.split("\n")[0])
_p.add_argument("batch", nargs="?", type=cli_args.positive_int, default=16, help="batch members (default 16)")
_p.add_argument("variants", nargs="*", type=_variant, help=f"grounds to time (default: {' '.join(VARIANTS)})")
_args = _p.parse_args()
B, N = _args.batch, 100
H = (0.1175, 0.04, 0.0115)
BOX = f'<body pos="0 0 1"><freejoint/><geom type="box" size="{H[0]} {H[1]} {H[2]}" mass="1"/></body>'
OPT = '<option timestep="0.004" iterations="4" ls_iterations="8"/>'

def hfield_xml(cfg):
    size = " ".join(map(str, T.hfield_asset_size(cfg))); pos = " ".join(map(str, T.hfield_geom_pos(cfg)))
    return (f'<mujoco>{OPT}<asset><hfield name="terrain" nrow="{cfg.nrow}" ncol="{cfg.ncol}" size="{size}"/></asset>'
            f'<worldbody><geom name="floor" type="hfield" hfield="terrain" pos="{pos}"/>{BOX}</worldbody></mujoco>')

def plane_xml(nboxes=0):
    boxes = "".join(f'<geom type="box" size="0.2 1 0.05" pos="{0.5 + 0.4 * k} 0 {0.05 * k}"/>' for k in range(nboxes))
    return f'<mujoco>{OPT}<worldbody><geom name="floor" type="plane" size="20 2 0.1"/>{boxes}{BOX}</worldbody></mujoco>'

def bench(name, xml, cfg=None):
    m = mujoco.MjModel.from_xml_string(xml); mx = mjx.put_model(m)
    xs = jnp.linspace(0.7, 2.9, B)  # boxes spread over the first stairs
    if cfg is None:
        terr = None; z0 = jnp.zeros(B) + H[2]; mxb, axes = mx, None
    else:
        terr = T.sample(jax.random.PRNGKey(0), "stair", B, cfg)
        z0 = T.height(terr, xs, jnp.zeros(B)) + H[2]
    q0 = jnp.zeros((B, 7)).at[:, 0].set(xs).at[:, 2].set(z0 + 0.002).at[:, 3].set(1.0)
    def rollout(terr, q0):
        if terr is None:
            m_b, ax = mx, None
        else:
            m_b, ax = T.batch_model(mx, terr, cfg)
        def one(m_, q):
            d = mjx.make_data(m_).replace(qpos=q)
            d, _ = jax.lax.scan(lambda d, _: (mjx.step(m_, d), None), d, None, length=N)
            return d.qpos
        return jax.vmap(one, in_axes=(ax, 0))(m_b, q0)
    f = jax.jit(rollout)
    t0 = time.time(); q = f(terr, q0).block_until_ready(); tc = time.time() - t0
    ts = []
    for _ in range(6):
        t0 = time.time(); q = f(terr, q).block_until_ready(); ts.append(time.time() - t0)
    t = min(ts)
    fin = bool(np.all(np.isfinite(np.asarray(q))))
    r = dict(name=name, batch=B, steps_per_s=round(B * N / t), ms_per_batched_step=round(1000 * t / N, 3),
             compile_s=round(tc, 1), finite=fin)
    print(json.dumps(r), flush=True)

which = _args.variants or VARIANTS
for w in which:
    if w == "plane": bench(w, plane_xml())
    elif w.startswith("stairboxes"): bench(w, plane_xml(int(w[10:])))
    else:
        nc, nr = map(int, w[1:].split("x"))
        cfg = dataclasses.replace(TerrainConfig(), ncol=nc, nrow=nr)
        bench(w + f" dx={cfg.length_x/(nc-1):.4f} dy={cfg.width_y/(nr-1):.3f}", hfield_xml(cfg), cfg)
