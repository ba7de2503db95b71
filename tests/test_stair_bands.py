"""experiments/stair_bands.py: the pi_stair height band binned by where the pelvis is on the tread."""

import json

import numpy as np
import pytest


def test_tread_profile_bins_steps_by_the_place_on_the_tread(experiment_script):
    sb = experiment_script("stair_bands")
    start, length, band = 0.5, 0.4, 0.02
    x = np.linspace(0.0, 2.5, 2001)  # 0.5 m of flat ground, then five treads
    where = np.mod(x - start, length) / length
    err = np.where((x >= start) & (where < 0.2), -0.05, 0.0)  # below the band for the first fifth of a tread
    live = np.ones_like(x, bool)
    live[-100:] = False  # steps after a fall do not count
    err[-100:] = np.nan
    prof = sb.tread_profile(x, err, live, start, length, band, bins=10)
    assert prof["live_steps"] == 1901
    assert prof["before_stairs_frac"] == pytest.approx(0.5 / 2.375, abs=0.01)
    assert prof["in_height_before_stairs"] == 1.0
    shares = [r["in_height_frac"] for r in prof["bins"]]
    assert shares[:2] == [0.0, 0.0] and all(s == 1.0 for s in shares[2:])
    assert prof["bins"][0]["height_err_mean_m"] == pytest.approx(-0.05)
    assert prof["in_height_on_stairs"] == pytest.approx(0.8, abs=0.02)
    assert sum(r["steps"] for r in prof["bins"]) == pytest.approx(1901 * (1 - prof["before_stairs_frac"]), abs=1)
    with pytest.raises(ValueError, match="differ in size"):
        sb.tread_profile(x, err[:-1], live, start, length, band)
    with pytest.raises(ValueError, match="positive"):
        sb.tread_profile(x, err, live, start, 0.0, band)


def test_the_riser_bound_follows_the_gap_the_pelvis_must_climb_outside_the_band(experiment_script):
    sb = experiment_script("stair_bands")
    assert sb.riser_gap(0.085, 0.02) == pytest.approx(0.045)
    assert sb.riser_gap(-0.10, 0.02) == pytest.approx(0.06)  # a descent's gap is the same
    assert sb.riser_gap(0.03, 0.02) == 0.0  # a riser of 4 cm or less can be walked inside the band
    b = sb.riser_bound(0.085, 0.4, 0.02, speed=0.2, climb_seconds=0.2)
    # 2 s per tread, at least 0.2 s of it through the gap: at most 0.9 of the steps in the band
    assert b["least_out_share"] == pytest.approx(0.1)
    assert b["climb_seconds_allowed"] == pytest.approx(0.1)  # 0.95 allows 5 % of 2 s
    assert sb.riser_bound(0.03, 0.4, 0.02, 0.2, 0.5)["least_out_share"] == 0.0
    assert sb.riser_bound(0.15, 0.3, 0.02, 0.5, 10.0)["least_out_share"] == 1.0
    with pytest.raises(ValueError, match="positive"):
        sb.riser_bound(0.085, 0.4, 0.02, speed=0.0, climb_seconds=0.2)


def test_climb_timing_finds_the_fastest_rise_through_the_gap(experiment_script):
    sb = experiment_script("stair_bands")
    dt = 0.01
    t = np.arange(400) * dt
    x = 0.2 * t  # 0.2 m/s; the first riser at x = 0.2 (t = 1 s)
    z = np.where(t < 2.0, 1.0, 1.0 + np.minimum(t - 2.0, 0.3) * 0.2)  # rises 6 cm over 0.3 s from t = 2 s
    z[50:60] += 0.5  # a jump before the stairs does not count
    pos = np.stack([x, np.zeros_like(x), z], -1)[None]
    live = np.ones((1, 400), bool)
    out = sb.climb_timing(pos, live, start=0.2, dt=dt, gap=0.045)
    assert out["speed_mps"] == pytest.approx(0.2)
    assert out["fastest_gap_climb_s"] == pytest.approx(0.23, abs=0.011)  # 4.5 cm at 0.2 m/s
    down = pos * np.array([1.0, 1.0, -1.0])  # the same going down a staircase
    assert sb.climb_timing(down, live, 0.2, dt, 0.045, down=True)["fastest_gap_climb_s"] == out["fastest_gap_climb_s"]
    assert sb.climb_timing(down, live, 0.2, dt, 0.045)["fastest_gap_climb_s"] is None  # it never rises
    live[0, 200:] = False  # the rise happens after a fall: not counted
    assert sb.climb_timing(pos, live, 0.2, dt, 0.045)["fastest_gap_climb_s"] is None
    with pytest.raises(ValueError, match="shape"):
        sb.climb_timing(pos[..., :2], live, 0.2, dt, 0.045)


def test_quick_run_writes_the_table_and_the_report_section(experiment_script, tmp_path):
    sb = experiment_script("stair_bands")
    assert sb.main(["--quick", "--workers", "1", "--out", str(tmp_path / "stair_bands")]) == 0
    doc = json.load(open(tmp_path / "stair_bands" / "results.json"))
    assert [v["terrain"] for v in doc["variants"]] == ["stairs:0.3,0.05", "stairs:0.4,0.085", "stairs:0.5,0.1"]
    for v in doc["variants"]:
        assert v["live_steps"] > 0 and 0.0 <= v["in_height_frac"] <= 1.0 and len(v["bins"]) == sb.BINS
        assert v["in_height_before_stairs"] is not None  # the robot starts on the flat landing
    assert (tmp_path / "stair_bands" / "stair_bands.png").stat().st_size > 0
    text = sb.report(tmp_path)
    assert "pi_stair's height band" in text and "| flat ground before the stairs |" in text
    table = (tmp_path / "stair_bands" / "table.md").read_text()
    assert "stairs:0.4,0.085" in table
    for v in doc["variants"]:  # the bound: never more in the band on the stairs than it allows
        assert v["speed_mps"] > 0 and v["fastest_gap_climb_s"] > 0
        assert v["in_height_on_stairs"] <= 1 - v["bound"]["least_out_share"] + 0.05
    assert "| bound: the most in the band on the stairs" in table


def test_a_bad_policy_or_backend_is_refused_with_exit_2(experiment_script, tmp_path):
    sb = experiment_script("stair_bands")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz")
    for argv in (["--policy", str(bad)], ["--backend", "mjx"], ["--episodes", "0"]):
        with pytest.raises(SystemExit) as e:
            sb.main([*argv, "--quick", "--out", str(tmp_path / "out")])
        assert e.value.code == 2, argv
    assert not (tmp_path / "out" / "results.json").exists()
