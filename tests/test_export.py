"""Policy files: export, validated load, NumPy policy equal to the JAX one, every malformed case."""

from __future__ import annotations

import json
import subprocess
import sys

import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import __version__, export
from mjx_digit.export import EXTRA_FIELDS, FIELDS, PolicyFileError, export_policy, load_policy

SHA = "ab" * 32
RNG = np.random.default_rng(0)
MASK = RNG.random((5, 12)) < 0.4
M = np.where(MASK, RNG.normal(size=(5, 12)), 0.0).astype(np.float32)
OBS_MEAN = RNG.normal(size=12).astype(np.float32)
OBS_STD = RNG.uniform(0.1, 2.0, 12).astype(np.float32)
EXTRAS = {
    "action_scale": np.full(5, 0.1), "action_offset": np.zeros(5), "action_low": np.full(5, -0.3),
    "action_high": np.full(5, 0.3), "gait_frequency": 2.0,
    "swing_height": 0.1, "nominal_ellipse": np.array([0.2, 0.0, 0.0, 0.0, -0.9]),
    "pd_kp": np.full(12, 300), "pd_kd": np.full(12, 8.0), "ankle_offsets": np.array([0.366, 0.065]),
    "torso_gains": np.array([100.0, 10.0, 100.0, 10.0]),
}


def _export(path, **overrides):
    kwargs = dict(M=M, mask=MASK, obs_mean=OBS_MEAN, obs_std=OBS_STD, task="slope",
                  config_json=json.dumps({"ars": {"seed": 0}}), model_hash=SHA, extras=EXTRAS)
    kwargs.update(overrides)
    export_policy(str(path), **kwargs)


def _good_arrays(tmp_path):
    _export(tmp_path / "good.npz")
    with np.load(tmp_path / "good.npz") as data:
        return {key: data[key] for key in data.files}


def test_round_trip_gives_the_jax_policy_actions(tmp_path):
    path = tmp_path / "policy.npz"
    _export(path)
    policy = load_policy(str(path), expected_model_sha256=SHA)
    assert (policy.task, policy.model_sha256, policy.version) == ("slope", SHA, __version__)
    assert json.loads(policy.config) == {"ars": {"seed": 0}}
    np.testing.assert_array_equal(policy.M, M)
    assert policy.mask.dtype == np.bool_ and policy.pd_kp.dtype.kind == "f"
    obs = RNG.normal(size=(64, 12)).astype(np.float32)
    jax_actions = np.asarray(jnp.einsum("ij,nj->ni", jnp.asarray(M),
                                        (jnp.asarray(obs) - OBS_MEAN) / OBS_STD))
    np.testing.assert_allclose(policy.act(obs), jax_actions, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(policy.act(obs[0]), jax_actions[0], rtol=1e-6, atol=1e-6)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.npz"]  # no temporary left


def test_loading_needs_no_jax(tmp_path):
    path = tmp_path / "policy.npz"
    _export(path)
    code = ("import sys; from mjx_digit.export import load_policy; "
            f"load_policy({str(path)!r}).act([0.0] * 12); print('jax' in sys.modules)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.stdout.strip() == "False", done.stderr


def test_field_table_covers_policy_and_extras():
    assert set(FIELDS) | set(export.OPTIONAL_FIELDS) == {f.name for f in export.dataclasses.fields(export.Policy)}
    assert set(EXTRA_FIELDS) == set(EXTRAS)
    from mjx_digit.config import control_config

    assert set(export.controller_fields(control_config("slope"), np.zeros(5))) == set(EXTRA_FIELDS) | set(export.OPTIONAL_FIELDS)


def test_a_file_is_held_to_the_later_controller_constants_it_carries_and_an_older_one_loads(tmp_path):
    """swing_lead, landing_on_plane and the two feed-forwards (OPTIONAL_FIELDS): an export carries them and
    check_controller refuses the file under another value of any (a matrix trained with the swing lead at 0.8,
    run at 1.0, loaded without complaint before); a file written before them loads, its Policy has None
    there, and it is not checked on them; a malformed one is named."""
    import dataclasses

    from mjx_digit.config import control_config

    ctrl = control_config("slope")  # landing on the plane, the step feed-forward at 0.2 m/s, no lateral one
    path = tmp_path / "new.npz"
    _export(path, extras={**export.controller_fields(ctrl, np.zeros(5)), "action_offset": EXTRAS["action_offset"]})
    pol = load_policy(str(path))
    assert float(pol.swing_lead) == ctrl.swing_lead and bool(pol.landing_on_plane) is True
    assert pol.step_feedforward_speed.tolist() == [pytest.approx(ctrl.step_feedforward_speed)]
    assert float(pol.step_feedforward_gain) == pytest.approx(ctrl.step_feedforward_gain) == 1.25
    assert pol.lateral_feedforward.shape == (0,)  # off
    export.check_controller(str(path), pol, ctrl)
    for change, field in ((dict(swing_lead=0.8), "swing_lead"), (dict(landing_on_plane=False), "landing_on_plane"),
                          (dict(step_feedforward_speed=None), "step_feedforward_speed"),
                          (dict(step_feedforward_gain=1.0), "step_feedforward_gain"),
                          (dict(lateral_feedforward=0.25), "lateral_feedforward"),
                          (dict(startup_seconds=0.5), "startup_seconds"), (dict(startup_toe_z=-0.92), "startup_toe_z"),
                          (dict(first_step_rate=2.0), "first_step_rate"),
                          (dict(swing_touchdown_sweep=0.5), "swing_touchdown_sweep"), (dict(soft_landing=not ctrl.soft_landing), "soft_landing"),
                          (dict(climb_lead=0.9), "climb_lead"), (dict(climb_rise=(0.04, 0.10)), "climb_rise"),
                          (dict(climb_decay=0.5), "climb_decay"), (dict(climb_frequency=3.0), "climb_frequency")):
        with pytest.raises(PolicyFileError, match=f"{field} = .* differs from this controller's"):
            export.check_controller(str(path), pol, dataclasses.replace(ctrl, **change))
    old = tmp_path / "old.npz"
    _export(old, extras={**{k: v for k, v in export.controller_fields(ctrl, np.zeros(5)).items()
                            if k not in export.OPTIONAL_FIELDS}, "action_offset": EXTRAS["action_offset"]})
    pol_old = load_policy(str(old))
    assert all(getattr(pol_old, k) is None for k in export.OPTIONAL_FIELDS)
    export.check_controller(str(old), pol_old, dataclasses.replace(ctrl, swing_lead=0.8))  # predates it: not checked
    # recontrol writes what the file predates, as a change from None
    changed = export.recontrol(str(old), str(tmp_path / "re.npz"), ctrl, "a test")
    assert set(changed) == set(export.OPTIONAL_FIELDS) and all(v[0] is None for v in changed.values())
    assert float(load_policy(str(tmp_path / "re.npz")).swing_lead) == 1.0
    arrays = _good_arrays(tmp_path)
    for bad, message in ((dict(swing_lead=np.float32(np.nan)), "field 'swing_lead': non-finite"),
                         (dict(lateral_feedforward=np.zeros(2, np.float32)), r"field 'lateral_feedforward': shape \(2,\)"),
                         (dict(landing_on_plane=np.float32(1.0)), "field 'landing_on_plane': dtype float32 is not bool")):
        np.savez(tmp_path / "bad.npz", **{**arrays, **bad})
        with pytest.raises(PolicyFileError, match=message):
            load_policy(str(tmp_path / "bad.npz"))


@pytest.mark.parametrize("change, message", [
    (lambda a: a.pop("pd_kp"), r"missing fields \['pd_kp'\]"),
    (lambda a: a.update(M=a["M"][:, :11]), r"field 'M': shape \(5, 11\), expected \(5, 12\)"),
    (lambda a: a.update(obs_std=a["obs_std"][None]), r"field 'obs_std': shape \(1, 12\)"),
    (lambda a: a.update(nominal_ellipse=np.zeros(0)), "field 'nominal_ellipse': shape"),
    (lambda a: a.update(mask=a["mask"].astype(np.float32)), "field 'mask': dtype float32 is not bool"),
    (lambda a: a.update(M=a["M"].astype(np.int64)), "field 'M': dtype int64 is not floating"),
    (lambda a: a.update(task=np.asarray(3)), "field 'task': dtype int64 is not a string"),
    (lambda a: a.update(obs_mean=np.where(np.arange(12) == 4, np.nan, a["obs_mean"])),
     r"field 'obs_mean': non-finite values at \[\[4\]\]"),
    (lambda a: a.update(gait_frequency=np.asarray(np.inf)), "field 'gait_frequency': non-finite"),
    (lambda a: a.update(obs_std=np.zeros(12)), "field 'obs_std': entries must be positive"),
    (lambda a: a.update(action_low=np.where(np.arange(5) == 3, 0.5, a["action_low"])),
     r"'action_low' / 'action_high': low above high at actions \[3\]"),
    (lambda a: a.update(mask=np.zeros((5, 12), bool)), "field 'M': non-zero entries outside 'mask'"),
    (lambda a: a.update(model_sha256=np.asarray("xyz")), "field 'model_sha256': 'xyz' is not"),
    (lambda a: a.update(model_sha256=np.asarray("cd" * 32)), "trained on model cdcd"),
    (lambda a: a.update(config=np.asarray("{not json")), "field 'config': not valid JSON"),
    (lambda a: a.update(version=np.asarray("")), "field 'version': empty string"),
])
def test_malformed_fields_are_named(tmp_path, change, message):
    arrays = _good_arrays(tmp_path)
    change(arrays)
    path = tmp_path / "bad.npz"
    np.savez(path, **arrays)
    with pytest.raises(PolicyFileError, match=message):
        load_policy(str(path), expected_model_sha256=SHA)


@pytest.mark.parametrize("write, message", [
    (lambda p: p.write_text("M = [[1, 2]]\n"), r"not a readable .npz policy file \(not a zip archive.*b'M = \[\['"),
    (lambda p: p.write_bytes(b""), r"not a readable .npz policy file \(not a zip archive.*b''"),
    (lambda p: p.write_bytes(open(p.with_name("good.npz"), "rb").read()[:300]),
     "not a readable .npz policy file"),
    (lambda p: np.save(open(p, "wb"), np.zeros(3)), "a single .npy array"),
    (lambda p: np.savez(p, M=np.array([object()], dtype=object)), "not a readable .npz"),
    (lambda p: None, "not a readable .npz policy file"),  # no file at all
])
def test_malformed_files_raise_policy_file_error(tmp_path, write, message):
    _good_arrays(tmp_path)
    path = tmp_path / "broken.npz"
    write(path)
    with pytest.raises(PolicyFileError, match=message):
        load_policy(str(path))


def test_export_validates_and_never_leaves_a_partial_file(tmp_path, monkeypatch):
    path = tmp_path / "policy.npz"
    _export(path)
    before = path.read_bytes()
    with pytest.raises(PolicyFileError, match=r"unknown fields \['swing_hight'\]"):
        _export(path, extras={**EXTRAS, "swing_hight": 0.1})
    with pytest.raises(PolicyFileError, match=r"missing fields \['torso_gains'\]"):
        _export(path, extras={k: v for k, v in EXTRAS.items() if k != "torso_gains"})
    with pytest.raises(PolicyFileError, match="outside 'mask'"):
        _export(path, M=np.ones((5, 12)))

    def crash(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(export.np, "savez", crash)
    with pytest.raises(OSError, match="disk full"):
        _export(path, task="stair")
    assert path.read_bytes() == before  # the old policy is intact
    assert sorted(p.name for p in tmp_path.iterdir()) == ["policy.npz"]


def test_recontrol_keeps_the_policy_changes_the_controller_fields_and_says_so(tmp_path):
    import dataclasses

    from mjx_digit.config import control_config

    src, dst = tmp_path / "src.npz", tmp_path / "dst.npz"
    ctrl = control_config("slope")
    _export(src, extras={**export.controller_fields(ctrl, np.zeros(5)), "action_offset": EXTRAS["action_offset"]})
    new = dataclasses.replace(ctrl, swing_height=0.2)
    changed = export.recontrol(str(src), str(dst), new, "a test")
    assert list(changed) == ["swing_height"] and changed["swing_height"][1] == pytest.approx(0.2)
    a, b = load_policy(str(src)), load_policy(str(dst))
    for key in ("M", "mask", "obs_mean", "obs_std", "action_offset", "pd_kp", "torso_gains"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    assert float(b.swing_height) == pytest.approx(0.2) and b.task == a.task and b.model_sha256 == a.model_sha256
    record = json.loads(b.config)["controller_changes"][-1]
    assert record["reason"] == "a test" and record["changes"]["swing_height"][0] == pytest.approx(ctrl.swing_height)
    with pytest.raises(PolicyFileError, match="already carries"):
        export.recontrol(str(dst), str(dst), new, "again")
    with pytest.raises(PolicyFileError, match="reason"):
        export.recontrol(str(src), str(dst), new, "  ")
    assert float(load_policy(str(dst)).swing_height) == pytest.approx(0.2)  # a refused call wrote nothing
