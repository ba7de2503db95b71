"""experiments/limits.py: the bisection on a synthetic success function, a tiny native run end to end
(results.json, limits.csv, table.md, limits.png, report) and bad input (exit 2, nothing written)."""

import json
import math
import pathlib
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parents[1]
SCRIPT = REPO / "experiments" / "limits.py"
sys.path.insert(0, str(SCRIPT.parent))

import limits  # noqa: E402


def _synthetic(threshold_x, calls):
    """Success rate 1 below threshold_x (in the bracket's direction, |x| < |threshold_x|), else 0."""
    def evaluate(points):
        calls.append(dict(points))
        return {k: (1.0 if abs(x) < abs(threshold_x) else 0.0) for k, x in points.items()}
    return evaluate


@pytest.mark.parametrize("steps", [1, 3, 6, 10])
def test_bisect_finds_threshold(steps):
    calls = []
    out = limits.bisect({"up": (0.0, 30.0), "down": (0.0, -30.0)}, steps, _synthetic(13.3, calls))
    assert len(calls) == steps + 1  # the end check, then one batch per step for all brackets together
    assert set(calls[0]) == {"up@lo", "up@hi", "down@lo", "down@hi"}
    assert all(set(c) == {"up", "down"} for c in calls[1:])
    for name, sign in (("up", 1), ("down", -1)):
        r = out[name]
        width = 30.0 / 2**steps
        assert r["status"] == "bracketed" and math.isclose(r["width"], width)
        p, f = r["bracket"]
        assert abs(p) < 13.3 <= abs(f) and math.isclose(abs(f - p), width)
        assert r["limit"] == p and abs(sign * 13.3 - r["limit"]) <= width
        assert len(r["history"]) == steps + 2 and r["history"][0]["x"] == 0.0
        assert all(0.0 <= h["success_rate"] <= 1.0 and isinstance(h["passed"], bool) for h in r["history"])


def test_bisect_ends_and_extras():
    calls = []
    out = limits.bisect({"easy": (0.0, 1.0), "hard": (5.0, 10.0)}, 6, _synthetic(3.0, calls))
    assert out["hard"]["status"] == "below lo" and out["hard"]["limit"] is None
    assert out["easy"]["status"] == "at hi" and out["easy"]["limit"] == 1.0
    assert len(calls) == 1  # nothing left open: no further batches
    # threshold on the success rate and extra numbers recorded
    out = limits.bisect({"a": (0.0, 1.0)}, 4, lambda pts: {k: {"success_rate": 0.8 if x <= 0.5 else 0.75, "m": x}
                                                           for k, x in pts.items()})
    assert out["a"]["limit"] == 0.5 and all("m" in h for h in out["a"]["history"])
    for bad in ({"a": (1.0, 1.0)}, {"a": (0.0, math.nan)}):
        with pytest.raises(ValueError):
            limits.bisect(bad, 2, lambda pts: {})
    with pytest.raises(ValueError):
        limits.bisect({"a": (0.0, 1.0)}, 0, lambda pts: {})


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, cwd=REPO, timeout=300)


def test_tiny_run(tmp_path):
    out = tmp_path / "limits"
    p = _run("--policies", "slope", "--kinds", "incline", "--steps", "1", "--episodes", "1", "--seconds", "2",
             "--backend", "mujoco", "--workers", "1", "--out", str(out))
    assert p.returncode == 0, p.stderr
    res = json.loads((out / "results.json").read_text())
    assert res["complete"] and res["episodes"] == 1 and res["seconds"] == 2.0 and res["steps"] == 1
    r = res["policies"]["slope"]["limits"]["incline"]["mujoco"]
    lo, hi = res["brackets"]["incline"]
    assert r["status"] in ("below lo", "at hi", "bracketed") and r["success"]
    if r["limit"] is not None:
        assert min(lo, hi) <= r["limit"] <= max(lo, hi)
    assert 2 <= len(r["history"]) <= 3
    assert all(0.0 <= h["success_rate"] <= 1.0 for h in r["history"])
    assert res["policies"]["slope"]["wall_s"]["mujoco"] > 0 and "limits.py" in res["command"]
    assert (out / "limits.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "limits.csv").read_text().startswith("policy,backend,kind")
    assert "| incline (slope) |" in (out / "table.md").read_text()
    md = limits.report(tmp_path)
    assert "![limits](limits/limits.png)" in md and "Paper figures met" in md and "| incline (slope) |" in md
    assert "No results" in limits.report(tmp_path / "nowhere")

    # the same configuration's run in another backend merges into one document with both columns
    other = json.loads(json.dumps(res).replace('"mujoco"', '"mjx"'))
    other_dir = tmp_path / "other"
    other_dir.mkdir()
    (other_dir / "results.json").write_text(json.dumps(other))
    merged_dir = tmp_path / "merged"
    p = _run("--merge", str(out), str(other_dir), "--out", str(merged_dir))
    assert p.returncode == 0, p.stderr
    merged = json.loads((merged_dir / "results.json").read_text())
    assert merged["backends"] == ["mjx", "mujoco"] and merged["policies"]["slope"]["limits_by_backend"] == ["mjx", "mujoco"]
    assert set(merged["policies"]["slope"]["limits"]["incline"]) == {"mjx", "mujoco"}
    assert "slope (mjx)" in (merged_dir / "table.md").read_text()
    with pytest.raises(ValueError, match="measured the same limits"):
        limits.merge([res, res])
    # one backend's kinds measured in two runs (e.g. the terrain kinds on a GPU, the speed kinds on a CPU)
    third = json.loads(json.dumps(other).replace('"incline"', '"decline"'))
    both = limits.merge([merged, third])
    assert both["backends"] == ["mjx", "mujoco"] and both["kinds"] == ["incline", "decline"]
    assert set(both["policies"]["slope"]["limits"]["decline"]) == {"mjx"}
    assert both["policies"]["slope"]["limits"]["incline"] == merged["policies"]["slope"]["limits"]["incline"]
    assert both["policies"]["slope"]["wall_s"]["mjx"] == pytest.approx(2 * other["policies"]["slope"]["wall_s"]["mjx"], abs=0.1)
    # a merged folder merged again names every run's command once, under one "merged: "
    runs = list(dict.fromkeys([res["command"], other["command"], third["command"]]))
    assert both["command"] == "merged: " + " ; ".join(runs) and both["command"].count("merged: ") == 1
    assert limits.merge([both, both | {"policies": {}}])["command"] == both["command"]
    # the policies in POLICY_NAMES' order, whichever run brought them first
    first = {"policies": {"command": json.loads(json.dumps(other["policies"]["slope"]))}}
    assert list(limits.merge([res | first, third])["policies"]) == ["slope", "command"]
    with pytest.raises(ValueError, match="differ in episodes"):
        limits.merge([res, other | {"episodes": 3}])
    # each policy's entry names its file's hash; the same policy name from two files does not merge
    assert res["policies"]["slope"]["file"] == "experiments/policies/slope.npz"
    assert res["policies"]["slope"]["sha256"] == limits.common.file_sha256(limits.common.POLICY["slope"])
    assert merged["policies"]["slope"]["sha256"] == res["policies"]["slope"]["sha256"]
    replaced = json.loads(json.dumps(other))
    replaced["policies"]["slope"]["sha256"] = "0" * 64
    with pytest.raises(ValueError, match="measured slope from different policy files"):
        limits.merge([res, replaced])
    del replaced["policies"]["slope"]["sha256"]  # a run that recorded none is not taken for the same file either
    with pytest.raises(ValueError, match="measured slope from different policy files"):
        limits.merge([res, replaced])


@pytest.mark.parametrize("args", [
    ["--policies", "slope,walker"],
    ["--kinds", "incline,jump"],
    ["--kinds", "incline", "--bracket", "incline=5,5"],
    ["--kinds", "incline", "--bracket", "incline=0,45"],
    ["--steps", "0"],
    ["--episodes", "0"],
    ["--max-batch", "0"],
    ["--workers", "0"],  # the option every experiment shares (common.parser); it used to be taken as 1
])
def test_bad_input(tmp_path, args):
    out = tmp_path / "out"
    p = _run(*args, "--out", str(out))
    assert p.returncode == 2 and "error:" in p.stderr
    assert not out.exists()


def test_forward_ramp_judges_the_held_part():
    """forward_ramp: the mean velocity after the ramp reached x (vx_settled_mps) must reach x, within the
    speed kinds' tolerance; NaN (the ramp never ended) fails, and so does a fall."""
    import numpy as np

    sc = limits.scenario("forward_ramp", 0.5)
    assert sc.speed == 0.5 and sc.accel_mps2 == limits.RAMP_ACCEL
    ep = {"success": np.array([1.0, 1.0, 1.0, 0.0]), "vx_settled_mps": np.array([0.45, 0.30, np.nan, 0.5]),
          "vx_mean_mps": np.array([0.40, 0.40, 0.40, 0.40])}
    ok, metric, _ = limits.episode_success("forward_ramp", 0.5, ep, 0.3, 20.0)
    assert metric == "vx_settled_mps" and ok.tolist() == [True, False, False, False]
