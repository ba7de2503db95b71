"""The baselines (issue 17): the joint-space controller, the MLP policy file, our env as a brax Env, brax's
PPO and ARS behind `train --algo`, their exports, resume, and evaluation in both backends."""

import csv
import hashlib
import json
import os
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_digit import baselines, brax_env, deploy, evaluation, export, joint_space, mlp, state, train
from mjx_digit.config import JointSpaceConfig, StandConfig
from mjx_digit.deploy_joint import JointController
from mjx_digit.model import indices, model_sha256

POLICIES = pathlib.Path(__file__).resolve().parents[1] / "experiments" / "policies"
Q0 = joint_space.nominal_q(indices().stand_qpos, indices().act_qpos)


def _random_layers(seed=0, sizes=(49, 64, 64, 24), scale=0.3):
    rng = np.random.default_rng(seed)
    return [(rng.normal(0, scale / np.sqrt(a), (a, b)).astype(np.float32), rng.normal(0, 0.05, b).astype(np.float32))
            for a, b in zip(sizes[:-1], sizes[1:])]


def _write_mlp(path, layers=None, **over):
    kp, kd = joint_space.gains()
    kwargs = dict(weights=layers or _random_layers(), activation="swish", obs_mean=np.zeros(49), obs_std=np.ones(49),
                  obs_names=joint_space.OBS_NAMES, q_nominal=Q0, action_scale=JointSpaceConfig().action_scale,
                  pd_kp=kp, pd_kd=kd, clock_frequency=1.0, task="slope", model_hash=model_sha256(), config_json="{}")
    kwargs.update(over)
    mlp.write(str(path), **kwargs)
    return str(path)


# -- the joint-space controller ----------------------------------------------------------------------

def test_zero_action_is_the_stand_hold_and_actions_invert():
    jc = joint_space.command(np.zeros(12), Q0, JointSpaceConfig(), np)
    hold = joint_space.gains(StandConfig())
    np.testing.assert_allclose(jc.q_target, Q0)
    np.testing.assert_allclose(jc.kp, hold[0])
    np.testing.assert_allclose(jc.kd, hold[1])
    assert not jc.stance.any()  # no torso regulation
    a = np.linspace(-1.5, 1.5, 12)
    jc = joint_space.command(a, Q0, JointSpaceConfig(), np)
    np.testing.assert_allclose(joint_space.previous_action(jc, Q0, JointSpaceConfig(), np), np.clip(a, -1, 1), atol=1e-6)
    scale = np.tile(JointSpaceConfig().action_scale, 2)
    np.testing.assert_allclose(jc.q_target.ravel() - Q0.ravel(), scale * np.clip(a, -1, 1), atol=1e-6)


def test_joint_observation_at_the_stand_pose():
    ix = indices()
    d = np.zeros(ix.nv)
    meas = state.measurement_from_data(ix, ix.stand_qpos, d)
    robot = state.from_measurement(meas, np)
    obs = joint_space.observe(robot, np.array([0.2, -0.1, 0.0]), 0.25, np.zeros(12), Q0, JointSpaceConfig(), np)
    names = joint_space.OBS_NAMES
    assert obs.shape == (len(names),) == (49,) and len(set(names)) == 49
    part = lambda prefix: obs[[i for i, n in enumerate(names) if n.startswith(prefix)]]  # noqa: E731
    np.testing.assert_allclose(part("q_"), 0.0, atol=1e-6)  # the stand pose is the actions' zero
    np.testing.assert_allclose(part("qd_"), 0.0)
    np.testing.assert_allclose(obs[names.index("v_x_d")], 0.2)
    np.testing.assert_allclose(obs[names.index("v_y_d")], -0.1)
    # a quarter stride at 1 Hz: the clock at 90 degrees
    np.testing.assert_allclose([obs[names.index("clock_sin")], obs[names.index("clock_cos")]], [1.0, 0.0], atol=1e-6)
    jobs = joint_space.observe(jax.tree_util.tree_map(jnp.asarray, robot), jnp.array([0.2, -0.1, 0.0]), 0.25, jnp.zeros(12),
                               Q0, JointSpaceConfig(), jnp)
    np.testing.assert_allclose(np.asarray(jobs), obs, atol=1e-5)


# -- the MLP policy file -----------------------------------------------------------------------------

def test_mlp_file_round_trip_and_forward(tmp_path):
    layers = _random_layers()
    pol = mlp.load(_write_mlp(tmp_path / "p.npz", layers), expected_model_sha256=model_sha256(),
                   expected_obs_names=joint_space.OBS_NAMES)
    assert len(pol.weights) == 3 and pol.task == "slope" and pol.activation == "swish"
    for (w, b), (w2, b2) in zip(layers, pol.weights):
        np.testing.assert_array_equal(w, w2)
        np.testing.assert_array_equal(b, b2)
    obs = np.random.default_rng(1).normal(size=(5, 49))
    h = obs
    for i, (w, b) in enumerate(layers):  # by hand: swish hidden layers, tanh of the first 12 outputs
        h = h @ w + b
        h = h / (1 + np.exp(-h)) if i < 2 else h
    np.testing.assert_allclose(pol.act(obs), np.tanh(h[:, :12]), atol=1e-6)
    assert mlp.is_mlp_file(str(tmp_path / "p.npz"))
    assert not mlp.is_mlp_file(str(POLICIES / "slope.npz"))  # a linear policy


@pytest.mark.parametrize("change, field", [
    (lambda a: a.pop("w1"), "w1"),
    (lambda a: a.update(kind=np.asarray("linear")), "kind"),
    (lambda a: a.update(w0=np.full_like(a["w0"], np.nan)), "w0"),
    (lambda a: a.update(b1=np.zeros(3, np.float32)), "layer 1"),
    (lambda a: a.update(obs_std=np.zeros(49, np.float32)), "obs_std"),
    (lambda a: a.update(activation=np.asarray("gelu")), "activation"),
    (lambda a: a.update(model_sha256=np.asarray("0" * 64)), "model_sha256"),
    (lambda a: a.update(obs_names=np.asarray(",".join(("x",) * 49))), "obs_names"),
])
def test_bad_mlp_file_names_the_problem(tmp_path, change, field):
    arrays = export.read_npz(_write_mlp(tmp_path / "good.npz"))
    change(arrays)
    np.savez(tmp_path / "bad.npz", **arrays)
    with pytest.raises(export.PolicyFileError, match=field):
        mlp.load(str(tmp_path / "bad.npz"), expected_model_sha256=model_sha256(), expected_obs_names=joint_space.OBS_NAMES)
    with pytest.raises(export.PolicyFileError, match="bad.npz"):
        evaluation.load_policy(str(tmp_path / "bad.npz"))


@pytest.mark.parametrize("field", ["pd_kp", "pd_kd", "q_nominal"])
def test_an_mlp_file_of_other_controller_constants_is_refused_by_both_controllers(tmp_path, field):
    kp, kd = joint_space.gains()
    other = {"pd_kp": kp * 2, "pd_kd": kd + 1, "q_nominal": Q0 + 0.1}[field]
    path = _write_mlp(tmp_path / "other.npz", **{field: other})
    with pytest.raises(export.PolicyFileError, match=f"other.npz: {field} = .* differs from this controller's"):
        evaluation.load_policy(path)
    if field != "q_nominal":  # the robot side runs the file's stand pose (the model's keyframe: the hash covers it)
        with pytest.raises(export.PolicyFileError, match=f"{field} = .* differs"):
            JointController.from_npz(path)
    else:
        assert np.allclose(JointController.from_npz(path).q_nominal, other)
    JointController.from_npz(_write_mlp(tmp_path / "good.npz"))  # the package's own constants load


# -- our env as a brax Env, and the robot-side joint controller --------------------------------------

def test_brax_env_refuses_a_heightfield_and_a_plane_for_terrain_tasks():
    with pytest.raises(ValueError, match="hfield"):
        brax_env.DigitEnv("slope", ground="hfield")
    with pytest.raises(ValueError, match="box ground"):
        brax_env.DigitEnv("stair", ground="flat")
    with pytest.raises(ValueError, match="controller"):
        brax_env.DigitEnv("slope", controller="stand")


def test_zero_action_stands_and_the_joint_controller_observes_as_the_env(tmp_path):
    benv = brax_env.DigitEnv("slope", controller="joint", episode_seconds=1.0)
    assert (benv.observation_size, benv.action_size, benv.episode_length) == (49, 12, 125)
    s0 = jax.jit(benv.reset)(jax.random.PRNGKey(3))

    def body(s, _):
        s = benv.step(s, jnp.zeros(12))
        return s, (s.pipeline_state.data.qpos[2], s.done, s.reward)

    _, (z, done, reward) = jax.jit(lambda s: jax.lax.scan(body, s, None, length=benv.episode_length))(s0)
    z, done = np.asarray(z), np.asarray(done)
    assert np.all(z > 0.9), z.min()  # the stand PD holds the robot up for the whole second
    assert not done[:-1].any() and done[-1]  # the episode ends at its length, not by a fall
    assert np.all(np.isfinite(np.asarray(reward)))

    # the robot-side controller computes the env's observation and the MLP's action from the same measurement
    path = _write_mlp(tmp_path / "p.npz")
    ctl = JointController.from_npz(path)
    ps = s0.pipeline_state
    meas = state.Measurement(*(np.asarray(x, np.float64) for x in ps.meas))
    assert ctl.observe(meas, np.asarray(ps.command, np.float64)) == ""
    np.testing.assert_allclose(ctl.obs, np.asarray(s0.obs), atol=2e-5)
    cmd = ctl.motor_command()
    pol = mlp.load(path)
    want = joint_space.command(pol.act(np.asarray(s0.obs)), Q0, JointSpaceConfig(), np)
    np.testing.assert_allclose(cmd.q_target, want.q_target, atol=1e-5)
    assert cmd.reason == "" and not cmd.tau_ff.any()
    # a fall latches the damping command, as deploy.Controller does
    bad = meas._replace(quat=np.array([np.cos(0.5), np.sin(0.5), 0.0, 0.0]))
    ctl.observe(bad, np.zeros(3))
    assert "fall" in ctl.motor_command().reason


# -- brax's trainers behind train --algo --------------------------------------------------------------

@pytest.fixture(scope="module")
def ppo_run(tmp_path_factory):
    run_dir = str(tmp_path_factory.mktemp("ppo"))
    path = baselines.run("ppo", "slope", run_dir, "smoke", timesteps=800)
    return run_dir, path


def _rows(run_dir):
    with open(os.path.join(run_dir, "metrics.csv")) as f:
        return list(csv.DictReader(f))


def test_ppo_trains_exports_an_mlp_that_both_backends_run(ppo_run):
    run_dir, path = ppo_run
    assert os.path.basename(path) == "policy.npz"
    cfg = json.load(open(os.path.join(run_dir, "config.json")))
    assert cfg["algo"] == "ppo" and cfg["controller"] == "joint" and cfg["policy_hidden"] == [64, 64]
    rows = _rows(run_dir)
    assert [int(r["env_steps"]) for r in rows][-1] >= 800
    assert all(0.0 <= float(r["survival_rate"]) <= 1.0 and np.isfinite(float(r["return_mean"])) for r in rows)
    pol = mlp.load(path, expected_model_sha256=model_sha256())
    assert [w.shape for w, _ in pol.weights][:2] == [(49, 64), (64, 64)] and pol.weights[-1][0].shape[0] == 64
    sc = [evaluation.Scenario(terrain="slope:5")]
    for backend in ("mjx", "mujoco"):
        res = evaluation.run(path, sc, episodes=1, seconds=0.5, backend=backend)
        assert res.ground == "boxes"
        s = res.summaries[0]
        assert np.isfinite(s["distance_m_mean"]) and 0.0 <= s["success_rate"] <= 1.0, (backend, s)
    with pytest.raises(evaluation.EvaluationError, match="obs_noise"):
        evaluation.run(path, [evaluation.Scenario(dynamics="obs_noise=0.1")], episodes=1, seconds=0.1)


def test_ppo_resume_continues_from_the_checkpoint(ppo_run, capsys):
    run_dir, path = ppo_run
    before = _rows(run_dir)
    baselines.run("ppo", "slope", run_dir, "smoke", timesteps=1600, resume=True)
    after = _rows(run_dir)
    assert len(after) > len(before) and int(after[-1]["env_steps"]) >= 1600
    assert after[:len(before)] == before  # the earlier rows kept
    status = json.load(open(os.path.join(run_dir, "status.json")))
    assert status["finished"] and status["env_steps"] >= 1600
    capsys.readouterr()
    baselines.run("ppo", "slope", run_dir, "smoke", timesteps=1600, resume=True)
    assert "finished already" in capsys.readouterr().out
    with pytest.raises(baselines.BaselineError, match="already holds a run"):
        baselines.run("ppo", "slope", run_dir, "smoke", timesteps=1600)
    with pytest.raises(baselines.BaselineError, match="differs"):
        baselines.run("ppo", "slope", run_dir, "smoke", timesteps=1600, episode_seconds=0.5, resume=True)


def test_brax_ars_exports_one_of_our_linear_policies(tmp_path):
    run_dir = tmp_path / "ars"
    # a time cap brax's ARS does not have: stopped after its first evaluation, whose policy is exported
    path = baselines.run("brax-ars", "slope", str(run_dir), "smoke", timesteps=4000, max_seconds=1e-3)
    rows = list(csv.DictReader(open(run_dir / "metrics.csv")))
    status = json.load(open(run_dir / "status.json"))
    assert len(rows) == 1 and not status["finished"] and status["env_steps"] == int(rows[0]["env_steps"]) < 4000
    capped = export.load_policy(path, expected_model_sha256=model_sha256())
    assert capped.mask.all() and np.isfinite(capped.M).all() and np.abs(capped.M).max() > 0  # one update made
    # (the export at the natural end, of the parameters brax returns, is export_linear as below; a second
    # brax-ARS run here would compile its epoch again, minutes of the CI's time)
    pol = export.load_policy(path, expected_model_sha256=model_sha256())
    assert pol.mask.all() and pol.M.shape == (5, 12)  # dense, from zero
    assert np.isfinite(pol.M).all()
    ctl = deploy.Controller.from_npz(path)  # the robot's controller runs it
    assert ctl.task == "slope"
    assert evaluation.load_policy(path).controller == "walk"


def test_train_cli_refuses_what_a_baseline_cannot_do(tmp_path, capsys):
    main = lambda *args: train.main([*args, "--compile-cache", ""])  # noqa: E731  (keep the suite's cache)
    assert pytest.raises(SystemExit, main, "--algo", "ppo", "--iterations", "3").value.code == 2
    assert "--iterations" in capsys.readouterr().err
    assert pytest.raises(SystemExit, main, "--algo", "ppo", "--dense", "--randomize").value.code == 2
    assert "--randomize --dense: ARS options" in capsys.readouterr().err
    assert main("--algo", "ppo", "--resume", "--run-dir", str(tmp_path / "missing")) == 2
    assert "holds no run" in capsys.readouterr().err
    assert pytest.raises(SystemExit, main, "--timesteps", "10").value.code == 2


# -- experiments/baselines.py: the comparison's bookkeeping --------------------------------------------

def _experiment():
    import sys
    sys.path.insert(0, str(POLICIES.parent))
    import baselines as experiment
    return experiment


def test_time_to_survival_from_each_trainers_metrics(tmp_path):
    exp = _experiment()
    ars_dir = tmp_path / "ars"
    ars_dir.mkdir()
    json.dump({"ars": {"directions": 4, "episodes_per_direction": 2, "episode_seconds": 1.0, "step_seconds": 0.008}},
              open(ars_dir / "config.json", "w"))
    with open(ars_dir / "metrics.csv", "w") as f:
        f.write("iteration,survival_rate,iteration_s\n1,0.5,30.0\n2,0.92,2.0\n3,0.95,2.0\n")
    got = exp.to_survival(str(ars_dir), "ars")
    assert got["reached"] and got["wall_s"] == 32.0 and got["env_steps"] == 2 * 16 * 125 and got["final_survival"] == 0.95
    ppo_dir = tmp_path / "ppo"
    ppo_dir.mkdir()
    with open(ppo_dir / "metrics.csv", "w") as f:
        f.write(",".join(baselines.COLUMNS) + "\n0,60,1,0.2,0,10\n1000,90,2,0.85,0.1,20\n")
    got = exp.to_survival(str(ppo_dir), "ppo")
    assert not got["reached"] and got["wall_s"] is None and got["final_survival"] == 0.85
    assert exp.to_survival(str(tmp_path / "none"), "ppo")["rows"] == 0


def test_parameters_counts_what_each_trainer_learns(tmp_path):
    exp = _experiment()
    assert exp.parameters(str(POLICIES / "slope.npz")) == int(export.load_policy(str(POLICIES / "slope.npz")).mask.sum())
    assert exp.parameters(_write_mlp(tmp_path / "p.npz")) == 49 * 64 + 64 + 64 * 64 + 64 + 64 * 24 + 24


def test_baselines_report_and_bad_trainer(tmp_path):
    exp = _experiment()
    d = tmp_path / "baselines"
    d.mkdir()
    json.dump({"minutes": 7.5, "trainers": {"ppo": {"parameters": 8000, "launch_to_end_s": 480.0, "to_survival": {
        "reached": True, "wall_s": 300.0, "env_steps": 123, "final_survival": 0.97}},
        "ars": {"parameters": 13, "launch_to_end_s": 10.0, "exit_code": 1, "to_survival": {"reached": False}}}},
        open(d / "training.json", "w"))
    sweep = [{"angle_deg": a, "success_rate": s, "distance_m_mean": 1.0} for a, s in ((-10, 0.5), (10, 1.0))]
    json.dump({"angles_deg": [-10, 10], "episodes": 2, "seconds": 4.0, "paper_cot": {"slope": [[0.17, 0.03], [0.26, 0.02]]},
               "policies": {"ppo": {"sweep": {"mjx": sweep}, "cot": {"mjx": {"slope": {"cot_mean": 0.3, "cot_std": 0.01}}}}}},
              open(d / "results.json", "w"))
    text = exp.report(tmp_path)
    assert "PPO, MLP 2x64" in text and "| 8000 | 300 | 123 | 0.97 |" in text
    assert "| 13 | not reached (the run failed: exit 1, `ars.log`) |" in text
    assert "| 0.50 | 1.00 |" in text and "0.300 ± 0.010" in text and "0.170 / 0.260" in text
    # "committed" measured on the file committed now is named so; on another file (a later commit replaced
    # pi_slope) it is named by that file's hash, not as the committed policy
    now = hashlib.sha256((POLICIES / "slope.npz").read_bytes()).hexdigest()
    assert exp._sha256(POLICIES / "slope.npz") == now
    assert exp._label("committed", {"sha256": now}, now) == "committed pi_slope (ARS)"
    assert exp._label("committed", {"sha256": "ab" * 32}, now) == "the previous committed pi_slope (ARS, sha256 abababab)"
    assert exp._label("ppo", {"sha256": "ab" * 32}, now) == exp.LABEL["ppo"]
    assert exp._label("committed", {"sha256": "ab" * 32}, now, short=True) == "previous pi_slope (abababab)"
    assert exp._label("committed", {"sha256": now}, now, short=True) == "committed"
    with pytest.raises(SystemExit) as e:
        exp.parse_args(["train", "--trainers", "ars,sac"])
    assert e.value.code == 2


@pytest.mark.parametrize("normalized", [True, False])
def test_brax_ars_export_uses_the_normaliser_only_where_brax_did(tmp_path, normalized):
    """brax's ARS updates its normaliser's statistics even with normalize_observations off, but does not use
    them then: the export must follow what the policy computed (checked against brax's own policy)."""
    from brax.training.acme import running_statistics
    from brax.training.agents.ars import networks as ars_networks

    benv = brax_env.DigitEnv("slope", controller="walk", episode_seconds=0.1)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(16, 12)).astype(np.float32)
    stats = running_statistics.update(running_statistics.init_state(jax.ShapeDtypeStruct((12,), jnp.float32)),
                                      jnp.asarray(obs * 3.0 + 1.0))
    net = ars_networks.make_policy_network(12, 5, running_statistics.normalize if normalized else (lambda x, y: x))
    make_policy = ars_networks.make_inference_fn(net)
    W = jnp.asarray(rng.normal(0, 0.1, (12, 5)).astype(np.float32))
    path = str(tmp_path / "p.npz")
    baselines.export_linear(path, make_policy, (stats, W), normalized, benv.env, benv.offset, "slope", "{}", check_obs=obs)
    pol = export.load_policy(path)
    want = np.asarray(make_policy((stats, W))(jnp.asarray(obs), None)[0])
    np.testing.assert_allclose(pol.act(obs), want, rtol=1e-4, atol=1e-5)
    assert np.allclose(pol.obs_mean, 0.0) != normalized


def test_baselines_evaluate_one_policy_keeps_the_others(tmp_path):
    """`evaluate --policies NAME` plays only NAME and keeps every other policy's (and backend's) results."""
    exp = _experiment()
    out = tmp_path / "baselines"
    (out / "policies").mkdir(parents=True)
    import shutil
    shutil.copy(POLICIES / "slope.npz", out / "policies" / "mine.npz")
    args = ["evaluate", "--quick", "--episodes", "1", "--seconds", "0.2", "--workers", "1", "--out", str(out)]
    assert exp.main(args + ["--policies", "mine"]) == 0
    res = json.load(open(out / "results.json"))
    assert list(res["policies"]) == ["mine"] and res["backends"] == ["mujoco"]
    first = res["policies"]["mine"]["sweep"]["mujoco"]
    assert len(first) == len(res["angles_deg"]) and all(r["success_rate"] == 1.0 for r in first)  # 0.2 s: no fall
    # another backend's results, as a GPU call would have left them, stay beside the new ones
    res["policies"]["mine"]["sweep"]["mjx"] = [dict(r, success_rate=0.5) for r in first]
    res["policies"]["mine"]["cot"]["mjx"] = res["policies"]["mine"]["cot"]["mujoco"]
    json.dump(res, open(out / "results.json", "w"))
    assert exp.main(args + ["--policies", "committed"]) == 0
    res = json.load(open(out / "results.json"))
    assert set(res["policies"]) == {"mine", "committed"} and res["backends"] == ["mjx", "mujoco"]
    assert res["policies"]["mine"]["sweep"]["mjx"][0]["success_rate"] == 0.5
    rows = list(csv.DictReader(open(out / "slope_sweep.csv")))
    assert {(r["policy"], r["backend"]) for r in rows} == {("mine", "mujoco"), ("mine", "mjx"), ("committed", "mujoco")}
    # a policy file retrained since loses its results: the next evaluation of another keeps nothing of it
    shutil.copy(POLICIES / "stair.npz", out / "policies" / "mine.npz")
    assert exp.main(args + ["--policies", "committed"]) == 0
    assert set(json.load(open(out / "results.json"))["policies"]) == {"committed"}
    with pytest.raises(SystemExit) as e:
        exp.main(args + ["--policies", "nobody"])
    assert e.value.code == 2
