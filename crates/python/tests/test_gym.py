"""dualctl.gym (issue 29): the environments pass Gymnasium's checker; a
rollout with a controller as the policy equals simulate (and a Monte Carlo
trial) bit for bit; every kind is a policy by name; bad kwargs are
ValueErrors naming the value and what is allowed."""

from __future__ import annotations

import math

import numpy as np
import pytest

import dualctl

gym = pytest.importorskip("gymnasium")
import dualctl.gym as dgym  # noqa: E402  (after the skip)
from gymnasium.utils.env_checker import check_env  # noqa: E402

SHORT = {"trajectory.duration": 3.0}


@pytest.fixture(scope="module")
def short3(short) -> dualctl.Scenario:
    """The shared short scenario, 3 s (60 steps)."""
    return short.with_values(SHORT)


def rollout(env, kind: str, seed=None, **reset):
    """One episode with controller `kind` as the policy: (rewards, infos)."""
    pi = dgym.policy(kind, env)
    obs, info = env.reset(seed=seed, **reset)
    rewards, infos = [], [info]
    done = False
    while not done:
        obs, r, term, trunc, info = env.step(pi(obs, info))
        assert env.observation_space.contains(obs)
        rewards.append(r)
        infos.append(info)
        done = term or trunc
    return rewards, infos


def minus_sum(rewards) -> float:
    """-sum of the rewards in order, plainly (no compensated sum)."""
    total = 0.0
    for r in rewards:
        total += r
    return -total


def test_registered_ids_and_spaces():
    for env_id in dgym.ENV_IDS:
        assert env_id in gym.registry
    env = gym.make("dualctl/DiffDrive-v0")
    assert env.observation_space.shape == (len(dgym.OBSERVATION),)
    assert env.observation_space.dtype == np.float64
    assert env.action_space.shape == (2,) and env.action_space.dtype == np.float64
    obs, info = env.reset(seed=0)
    assert obs.dtype == np.float64
    assert set(info) == set(dgym.INFO_KEYS)


#: The checker's advice these environments take on purpose: unbounded boxes
#: (the pose and the torque without a scenario limit are unbounded), torques
#: in N m rather than [-1, 1], and no spec for an env made directly.
_ADVICE = ("infinity", "symmetric and normalized", "alternative render modes")


def checked(env) -> None:
    """check_env passes, and warns of nothing but _ADVICE."""
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    other = [str(w.message) for w in caught if not any(a in str(w.message) for a in _ADVICE)]
    assert not other, other


def test_check_env_ideal(short3):
    checked(gym.make("dualctl/DiffDrive-v0", scenario=short3).unwrapped)
    checked(dgym.DiffDriveEnv(short3, robot="scenario"))
    checked(dgym.DiffDriveEnv(short3.with_values({"controller.torque_limit": 2.0})))


def test_check_env_mujoco(short3):
    pytest.importorskip("mujoco")
    env = gym.make("dualctl/DiffDriveMujoco-v0", scenario=short3.with_values({"trajectory.duration": 1.0}))
    checked(env.unwrapped)
    checked(dgym.DiffDriveMujocoEnv(dualctl.Scenario.default().with_values(
        {"trajectory.duration": 1.0}), robot="scenario"))


def test_torque_limit_is_the_action_box(short3):
    env = dgym.DiffDriveEnv(short3.with_values({"controller.torque_limit": 1.5}))
    assert env.action_space.low.tolist() == [-1.5, -1.5]
    assert env.action_space.high.tolist() == [1.5, 1.5]
    env.reset(seed=1)
    env.step([10.0, -10.0])  # clipped to the box
    _, _, _, _, info = env.step([0.0, 0.0])
    assert info["applied_torque"].tolist() == [0.0, 0.0]
    assert dgym.DiffDriveEnv(short3).torque_limit is None  # torque_limit = 0: none


@pytest.mark.parametrize("kind", dualctl.KINDS + dualctl.BASELINES)
def test_rollout_equals_simulate_bit_for_bit(kind, short3):
    """robot="scenario": reset(seed=s) is simulate(kind, scenario, seed=s)'s
    run; -sum(rewards) and info's cost are its cost, exactly."""
    env = gym.make("dualctl/DiffDrive-v0", scenario=short3, robot="scenario")
    for seed in (3, 11):
        rewards, infos = rollout(env, kind, seed=seed)
        run = dualctl.simulate(kind, short3, seed=seed)
        assert not run.diverged
        assert len(rewards) == run.k_end
        assert minus_sum(rewards) == run.cost
        assert infos[-1]["cost"] == run.cost and infos[-1]["k"] == run.k_end
        ts = run.timeseries
        # The measurement the policy saw is simulate's noise draw by draw.
        nu_meas = np.array([i["nu_measured"] for i in infos])
        np.testing.assert_array_equal(nu_meas[:, 0], ts["nu_r_meas"][: len(infos)])
        np.testing.assert_array_equal(nu_meas[:, 1], ts["nu_l_meas"][: len(infos)])
        errs = np.array([i["pose_error"] for i in infos])
        np.testing.assert_array_equal(errs, ts["pose_error"][: len(infos)])
        np.testing.assert_array_equal(-np.array(rewards), errs[1:] * errs[1:])


def test_ut_dua_rollout_equals_simulate_on_the_default_scenario():
    """The paper's horizon (801 instants) and the default seed."""
    sc = dualctl.Scenario.default()
    env = gym.make("dualctl/DiffDrive-v0", scenario=sc, robot="scenario")
    rewards, infos = rollout(env, "ut-dua")  # reset(): simulation.seed
    run = dualctl.simulate("ut-dua", sc, keep="summary")
    assert minus_sum(rewards) == run.cost == infos[-1]["cost"]
    assert infos[0]["seed"] == sc.seed


TRIALS = 3


@pytest.fixture(scope="module")
def mc3(short3) -> dualctl.MonteCarloResult:
    return dualctl.montecarlo(short3, trials=TRIALS, threads=1)


@pytest.mark.parametrize("kind", dualctl.KINDS)
def test_trial_rollout_equals_the_montecarlo_row(kind, short3, mc3):
    """robot="trial" (the default): reset(seed=i) is Monte Carlo trial i
    (its robot, noise and z0; PTNA knows the trial's robot): -sum(rewards)
    is costs.csv's cost exactly."""
    trials, mc = TRIALS, mc3
    env = gym.make("dualctl/DiffDrive-v0", scenario=short3)
    label = dualctl.Controller(kind).label
    for i in range(trials):
        rewards, infos = rollout(env, kind, seed=i)
        row = [j for j in range(len(mc.costs["trial"]))
               if mc.costs["trial"][j] == i and mc.costs["controller"][j] == label]
        assert len(row) == 1
        j = row[0]
        assert minus_sum(rewards) == mc.costs["cost"][j]
        tp = infos[0]["trial_params"]
        for key in ("load_mass", "load_offset", "friction_r", "friction_l"):
            assert tp[key] == mc.costs[key][j]
        tr = short3.trial(i)
        assert infos[0]["seed"] == tr["seed"] and infos[0]["trial"] == i


def test_trial_robot_and_reset_without_seed(short3):
    env = dgym.DiffDriveEnv(short3)
    _, i0 = env.reset()
    _, i1 = env.reset()
    assert (i0["trial"], i1["trial"]) == (0, 1)
    _, i7 = env.reset(seed=7)
    _, i8 = env.reset()
    assert (i7["trial"], i8["trial"]) == (7, 8)
    tr = short3.trial(7)
    s = short3.with_values({"robot.load_mass": tr["load_mass"], "robot.load_offset": tr["load_offset"],
                            "robot.friction": [tr["friction_r"], tr["friction_l"]]})
    env.reset(seed=7)
    assert env.unwrapped._loop.robot == s.robot()
    sc, seed, z0 = env.controller_setup()
    np.testing.assert_array_equal(z0, tr["z0"])
    # robot="scenario": reset() is simulation.seed, then the next seed.
    env = dgym.DiffDriveEnv(short3.with_values({"simulation.seed": 5}), robot="scenario")
    assert env.reset()[1]["seed"] == 5 and env.reset()[1]["seed"] == 6


def test_every_kind_is_a_policy_by_name(short3):
    """The kinds are dualctl.KINDS and dualctl.BASELINES (no list of its own): each one runs."""
    env = dgym.DiffDriveEnv(short3)
    for kind in dualctl.KINDS + dualctl.BASELINES:
        pi = dgym.policy(kind, env)
        assert pi.label == dualctl.Controller(kind).label
        obs, info = env.reset(seed=2)
        a = pi(obs, info)
        assert a.shape == (2,) and np.all(np.isfinite(a))
        assert isinstance(pi.controller, dualctl.Controller) and pi.controller.kind == kind


def test_policy_resets_with_the_env(short3):
    """A new episode rebuilds the controller (the same run twice is the same)."""
    env = gym.make("dualctl/DiffDrive-v0", scenario=short3)
    pi = dgym.policy("ut-dua", env)
    costs, controllers = [], []
    for _ in range(2):
        obs, info = env.reset(seed=4)
        done = False
        while not done:
            obs, r, term, trunc, info = env.step(pi(obs, info))
            done = term or trunc
        costs.append(info["cost"])
        controllers.append(pi.controller)
    assert costs[0] == costs[1]
    assert controllers[0] is not controllers[1]


def test_divergence_terminates(short3):
    """The simulator's divergence rule ends the episode: terminated, the
    penalty as the step's reward, cost inf, the partial cost kept."""
    env = dgym.DiffDriveEnv(short3.with_values({"simulation.divergence_speed": 5.0}),
                            robot="scenario", divergence_penalty=100.0)
    obs, info = env.reset(seed=0)
    rewards = []
    for _ in range(info["k_end"]):
        obs, r, term, trunc, info = env.step([3.0, -3.0])
        rewards.append(r)
        if term or trunc:
            break
    assert term and not trunc
    assert rewards[-1] == -100.0
    assert info["diverged"] and info["cost"] == math.inf
    assert info["diverged_at"] == info["t"]
    assert minus_sum(rewards[:-1]) == info["partial_cost"]
    assert np.all(np.isfinite(obs))
    with pytest.raises(RuntimeError, match="reset"):
        env.step([0.0, 0.0])


def test_truncated_at_the_trajectory_end(short3):
    env = dgym.DiffDriveEnv(short3)
    obs, info = env.reset(seed=0)
    n = 0
    while True:
        obs, r, term, trunc, info = env.step([0.0, 0.0])
        n += 1
        if term or trunc:
            break
    assert trunc and not term and n == short3.k_end == info["k"]


@pytest.mark.parametrize("initial_error", [False, True])
def test_mujoco_rollout_equals_run_loop(initial_error, short3):
    """DiffDriveMujoco-v0's trial i is dualctl.mujoco.montecarlo_trial's: the
    pose errors of the rewards are run_loop's, step by step, exactly, and so
    is a divergence (the short scenario's initial error tips UT-DUA's robot
    in MuJoCo within 1 s)."""
    pytest.importorskip("mujoco")
    from dualctl.mujoco import MujocoPlant, run_loop

    sc = (short3 if initial_error else dualctl.Scenario.default()).with_values(
        {"trajectory.duration": 1.0})
    env = gym.make("dualctl/DiffDriveMujoco-v0", scenario=sc)
    rewards, infos = rollout(env, "ut-dua", seed=1)
    tr = sc.trial(1)
    s = sc.with_values({"robot.load_mass": tr["load_mass"], "robot.load_offset": tr["load_offset"],
                        "robot.friction": [tr["friction_r"], tr["friction_l"]]})
    base = sc.with_values({"robot.load_mass": 0.0, "robot.load_offset": 0.0,
                           "robot.friction": [tr["friction_r"], tr["friction_l"]]}).robot()
    pose0, nu0 = dualctl.Plant.for_scenario(s).state
    sim = s.to_dict()["simulation"]
    plant = MujocoPlant(base, s.mujoco, period=s.period, pose=pose0, nu=nu0,
                        payload=(tr["load_mass"], tr["load_offset"]),
                        speed_noise_std=sim["noise_std"], seed=tr["seed"] % 2**63)
    r = run_loop("ut-dua", s, plant, seed=0, duration=s.duration, record=True,
                 divergence_speed=sim["divergence_speed"], z0=tr["z0"])
    err = r.columns["pose_error"]
    assert r.diverged == initial_error == infos[-1]["diverged"]
    assert infos[-1]["diverged_at"] == (math.inf if r.diverged_at is None else r.diverged_at)
    judged = rewards[:-1] if r.diverged else rewards
    assert len(judged) == len(err) - 1
    np.testing.assert_array_equal(-np.array(judged), err[1:] * err[1:])
    np.testing.assert_array_equal(np.array([i["nu_measured"][0] for i in infos[:len(err)]]),
                                  r.columns["nu_r_meas"])
    # The paper's C sums k = 1..k_end (run_loop's partial cost adds k = 0 too).
    total = 0.0
    for e in err[1:]:
        total += e * e
    assert infos[-1]["partial_cost"] == total == minus_sum(judged)


@pytest.mark.parametrize("kwargs,match", [
    ({"robot": "random"}, r"robot = 'random': must be one of 'trial', 'scenario'"),
    ({"divergence_penalty": -1.0}, r"divergence_penalty = -1.0: must be a finite number >= 0"),
    ({"divergence_penalty": float("nan")}, r"divergence_penalty = nan"),
    ({"render_mode": "human"}, r"render_mode = 'human': must be None"),
    ({"scenario": 3}, r"scenario = 3: must be a dualctl.Scenario, the path of a scenario file"),
])
def test_bad_kwargs_name_the_value_and_what_is_allowed(kwargs, match):
    with pytest.raises(ValueError, match=match):
        gym.make("dualctl/DiffDrive-v0", **kwargs)


def test_bad_scenario_settings(short3, tmp_path):
    with pytest.raises(ValueError, match="faults"):
        dgym.DiffDriveEnv(short3.with_values({"faults": ["spike@1,magnitude=40"]}))
    f = tmp_path / "s.toml"
    f.write_text("[controller]\nk_d = 3\n")
    with pytest.raises(dualctl.ConfigError, match="controller.k_d"):
        dgym.DiffDriveEnv(str(f))
    env = dgym.DiffDriveEnv(short3)
    for bad in (-1, 2**64, 1.5, True):
        with pytest.raises(ValueError, match=r"seed = .*: must be an integer in \[0, 2\^64 - 1\] or None"):
            env.reset(seed=bad)
    senv = dgym.DiffDriveEnv(short3, robot="scenario")
    senv.reset(seed=1)
    with pytest.raises(ValueError, match="simulation.seed"):  # the scenario's seed range
        senv.reset(seed=2**63)
    with pytest.raises(RuntimeError, match="call reset"):  # no episode is left half begun
        senv.step([0.0, 0.0])
    assert env.reset(seed=2**64 - 1)[1]["trial"] == 2**64 - 1
    assert env.reset()[1]["trial"] == 0  # the next trial wraps
    with pytest.raises(ValueError, match=r"options = \{'x': 1\}: must be None or empty"):
        env.reset(options={"x": 1})
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action: expected shape \(2,\)"):
        env.step([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="must be finite"):
        env.step([math.nan, 0.0])
    with pytest.raises(ValueError, match=r"kind = 'pid': must be one of ekf-hce"):
        dgym.policy("pid", env)
    with pytest.raises(ValueError, match="must be a dualctl.gym environment"):
        dgym.policy("ut-dua", object())
    with pytest.raises(TypeError, match="info must be the dict"):
        dgym.policy("ut-dua", env)(np.zeros(10))


def test_float32_actions_are_accepted(short3):
    env = dgym.DiffDriveEnv(short3)
    env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.array([0.1, 0.2], dtype=np.float32))
    assert obs.dtype == np.float64 and info["applied_torque"].tolist() == [
        float(np.float32(0.1)), float(np.float32(0.2))]


def test_kinds_are_dualctl_kinds(monkeypatch, short3):
    """policy() takes its names from dualctl.KINDS at call time: a kind added
    to the core's list (e.g. "pi") passes its check and reaches Controller."""
    env = dgym.DiffDriveEnv(short3)
    monkeypatch.setattr(dualctl, "KINDS", tuple(dualctl.KINDS) + ("not-a-kind",))
    with pytest.raises(ValueError) as e:
        dgym.policy("not-a-kind", env)
    assert "(dualctl.KINDS)" not in str(e.value)  # the core's message, not the list's


def test_without_gymnasium_the_import_error_names_the_extra():
    import subprocess
    import sys

    code = (
        "import sys\n"
        "sys.modules['gymnasium'] = None\n"
        "import dualctl\n"
        "try:\n"
        "    import dualctl.gym\n"
        "except ImportError as e:\n"
        "    print(type(e).__name__, e)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("ImportError dualctl.gym needs Gymnasium"), r.stdout
    assert "pip install 'dualctl[gym]'" in r.stdout


def test_the_gym_extra_is_declared():
    import importlib.metadata

    meta = importlib.metadata.metadata("dualctl")
    assert "gym" in set(meta.get_all("Provides-Extra") or [])
    assert any(r.startswith("gymnasium") and "extra == 'gym'" in r.replace('"', "'")
               for r in meta.get_all("Requires-Dist") or [])
    # `import dualctl` alone does not import gymnasium.
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", "import sys, dualctl; print('gymnasium' in sys.modules)"],
                       capture_output=True, text=True, timeout=120)
    assert r.stdout.strip() == "False", r.stderr


def test_the_docs_snippet_runs(capsys):
    """docs/python.md's Gymnasium snippet (between its gym:python markers), as pasted."""
    import pathlib
    import re

    doc = (pathlib.Path(__file__).resolve().parents[3] / "docs" / "python.md").read_text()
    block = re.search(r"<!-- gym:python -->\s*```python\n(.*?)```\s*<!-- /gym:python -->", doc, re.S)
    assert block, "docs/python.md: no Python snippet between the gym:python markers"
    exec(compile(block.group(1), "docs/python.md", "exec"), {})
    out = capsys.readouterr().out
    assert "UT-DUA cost" in out and "EKF-DUA cost" in out


def test_output_noise_mode_rollout_equals_simulate(short3):
    """noise_mode = "output": info["y"] is the simulator's y_k (none at k = 0)."""
    sc = short3.with_values({"simulation.noise_mode": "output"})
    env = dgym.DiffDriveEnv(sc, robot="scenario")
    rewards, infos = rollout(env, "ekf-dua", seed=2)
    assert "y" in infos[1] and "y" not in dgym.DiffDriveEnv(short3).reset(seed=0)[1]
    assert minus_sum(rewards) == dualctl.simulate("ekf-dua", sc, seed=2).cost


def test_vector_env_batches_info(short3):
    """Every info value keeps its type over an episode (no None then an
    array), so a vector env batches it, across an autoreset too."""
    venv = gym.make_vec("dualctl/DiffDrive-v0", num_envs=2, vectorization_mode="sync",
                        scenario=short3.with_values({"trajectory.duration": 0.2}))
    obs, info = venv.reset(seed=0)
    assert obs.shape == (2, 10) and info["trial"].tolist() == [0, 1]
    for _ in range(6):  # 4 steps an episode: past an autoreset
        obs, r, term, trunc, info = venv.step(np.zeros((2, 2)))
    assert info["seed"].dtype == np.uint64
    venv.close()
