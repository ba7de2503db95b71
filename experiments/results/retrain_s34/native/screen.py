"""Screen a pi_command export natively: the heavy/weak corner, the CI's shift, robustness's worst, the step
from rest to 0.5 m/s, in-place side pushes at three phases. Prints one JSON line per cell."""
import json
import sys

from mjx_digit import evaluation

S = evaluation.Scenario


def cells():
    for dyn in ("mass=1.1,strength=0.9", "mass=1.1,strength=0.9,delay_ms=6,friction=0.7",
                "mass=1.15,friction=0.5,delay_ms=5", "mass=1.15,strength=0.85", "mass=0.85,strength=1.15"):
        yield f"{dyn}@0.3", S(dynamics=dyn, speed=0.3), 16, 10.0
    yield "nominal@0.3", S(speed=0.3), 16, 10.0
    yield "from_rest@0.5", S(speed=0.5), 32, 10.0
    for d in (90, 270):
        for at in (3.0, 3.2, 3.4):
            yield f"push120@{d}deg,{at}s", S(speed=0.0, pushes=(f"120,0.1,{d},{at}",)), 16, 8.0


def main():
    pol = sys.argv[1]
    only = sys.argv[2].split("|") if len(sys.argv) > 2 else None
    for name, sc, n, secs in cells():
        if only and not any(name.startswith(o) for o in only):
            continue
        r = evaluation.run(pol, [sc], n, secs, backend="mujoco", workers=2)
        s = r.summaries[0]
        print(json.dumps({"policy": pol, "cell": name, "success": s["success_rate"],
                          "distance": round(s["distance_m_mean"], 2), "vx": round(s.get("vx_settled_mps", float("nan")), 3)}), flush=True)


if __name__ == "__main__":
    main()
