"""experiments/at_target.py: a limit's success rule at one value over several seeds."""

import json

import pytest


def test_counts_per_seed_pool_and_merge(experiment_script, tmp_path):
    at = experiment_script("at_target")
    out = tmp_path / "at"
    base = ["--quick", "--workers", "1", "--out", str(out)]
    # flat ground (a 0 m step): every episode walks its 0.1 m; 1 m/s from rest within 2 s: none tracks it
    assert at.main(["--policy", "stair", "--kind", "stair_down", "--value", "0", "--seeds", "0,1", *base]) == 0
    assert at.main(["--policy", "command", "--kind", "forward", "--value", "1.0", "--seeds", "3", *base]) == 0
    doc = json.load(open(out / "results.json"))
    flat, fast = doc["entries"]
    assert [r["seed"] for r in flat["per_seed"]] == [0, 1] and flat["ok"] == 4 and flat["episodes"] == 4
    assert flat["rate"] == 1.0 and flat["stderr"] == 0.0 and flat["meets"]
    assert all(r["distance_m_mean"] >= 0.1 for r in flat["per_seed"])
    assert fast["ok"] == 0 and fast["rate"] == 0.0 and not fast["meets"] and fast["per_seed"][0]["vx_mean_mps_mean"] < 0.7
    assert [e["sha256"] for e in (flat, fast)] == [at.common.file_sha256(at.common.POLICY[t]) for t in ("stair", "command")]
    # the same point again replaces its entry; the other stays
    assert at.main(["--policy", "stair", "--kind", "stair_down", "--value", "0", "--seeds", "2", *base]) == 0
    doc = json.load(open(out / "results.json"))
    assert [(e["kind"], [r["seed"] for r in e["per_seed"]]) for e in doc["entries"]] == [("forward", [3]), ("stair_down", [2])]
    # under a dynamics shift the same point is an entry of its own, which the targets table does not read
    assert at.main(["--policy", "stair", "--kind", "stair_down", "--value", "0", "--seeds", "2", "--dynamics", "timestep_ms=1",
                    *base]) == 0
    doc = json.load(open(out / "results.json"))
    assert [(e["kind"], e.get("dynamics", "")) for e in doc["entries"]] == [("forward", ""), ("stair_down", ""),
                                                                            ("stair_down", "timestep_ms=1")]
    shifted = doc["entries"][-1]
    assert shifted["ok"] == 2 and shifted["per_seed"][0]["distance_m_mean"] != doc["entries"][1]["per_seed"][0]["distance_m_mean"]
    targets = experiment_script("targets")
    assert targets._at_target(doc, "stair", "stair_down", 0.0) is doc["entries"][1]


@pytest.mark.parametrize("argv", [
    ["--policy", "walker", "--kind", "forward", "--value", "0.5"],
    ["--policy", "command", "--kind", "hop", "--value", "0.5"],
    ["--policy", "command", "--kind", "forward", "--value", "3"],  # outside the kind's bracket
    ["--policy", "command", "--kind", "forward", "--value", "inf"],
    ["--policy", "command", "--kind", "forward", "--value", "0.5", "--seeds", "1,1"],
    ["--policy", "command", "--kind", "forward", "--value", "0.5", "--backend", "mjx"],
    ["--policy", "command", "--kind", "forward", "--value", "0.5", "--seed", "3"],  # --seeds, not the common --seed
    ["--policy", "command", "--kind", "forward", "--value", "0.5", "--dynamics", "contact_s=0.005"],  # simulated as 0.008 s
])
def test_bad_input_exits_2_and_writes_nothing(experiment_script, tmp_path, argv):
    at = experiment_script("at_target")
    with pytest.raises(SystemExit) as e:
        at.main([*argv, "--quick", "--out", str(tmp_path / "at")])
    assert e.value.code == 2
    assert not (tmp_path / "at" / "results.json").exists()


def test_a_results_file_it_cannot_merge_into_is_refused_before_any_episode(experiment_script, tmp_path, capsys):
    at = experiment_script("at_target")
    out = tmp_path / "at"
    out.mkdir()
    for text in ('{"entries": [', '[1, 2]', '{"entries": 3}'):
        (out / "results.json").write_text(text)
        with pytest.raises(SystemExit) as e:
            at.main(["--policy", "stair", "--kind", "stair_down", "--value", "0", "--quick", "--out", str(out)])
        err = capsys.readouterr()
        assert e.value.code == 2 and "is not an at_target results file" in err.err and "seed 0" not in err.out
        assert (out / "results.json").read_text() == text  # left as it was
