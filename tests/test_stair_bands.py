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
    assert "stairs:0.4,0.085" in (tmp_path / "stair_bands" / "table.md").read_text()


def test_a_bad_policy_or_backend_is_refused_with_exit_2(experiment_script, tmp_path):
    sb = experiment_script("stair_bands")
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not an npz")
    for argv in (["--policy", str(bad)], ["--backend", "mjx"], ["--episodes", "0"]):
        with pytest.raises(SystemExit) as e:
            sb.main([*argv, "--quick", "--out", str(tmp_path / "out")])
        assert e.value.code == 2, argv
    assert not (tmp_path / "out" / "results.json").exists()
