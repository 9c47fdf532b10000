"""Issue 16: the MuJoCo plant (dualctl.mujoco)."""

import json
import math
import os

import numpy as np
import pytest

import dualctl

mujoco = pytest.importorskip("mujoco")  # the package depends on it: never skipped in CI

from dualctl.mujoco import MujocoPlant, neurobot_xml  # noqa: E402
from dualctl.mujoco.__main__ import main  # noqa: E402

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "..")
SCEN = os.path.join(ROOT, "examples", "scenarios")

# Tolerances of the model-vs-plant test over 10 s of the demanding
# trajectory (peak 1 m/s, wheel speeds up to 17 rad/s), measured 0.0014 m,
# 0.0006 rad, 0.013 rad/s at the default contact_timeconst = 0.002 s (0.018 m,
# 0.0052 rad, 0.10 rad/s at MuJoCo's own 0.02 s). What limits them is
# MuJoCo's soft contact: the wheel spheres sink under load, so the rolling
# radius is slightly less than r (test_contact_timeconst_sets_the_rolling_radius),
# and the four supports (two wheels, two rigid casters) share the weight
# through soft contacts (the planar model has no normal forces).
POS_TOL, PHI_TOL, NU_TOL = 0.005, 0.002, 0.05


def test_model_against_plant_open_loop():
    s = dualctl.Scenario.default().with_values({"trajectory.duration": 10.0})
    run = dualctl.simulate("ut-dua", s, seed=0)
    tau = np.stack([run.timeseries["tau_r"], run.timeseries["tau_l"]], 1)
    plant = dualctl.Plant.for_scenario(s)
    pose0, nu0 = plant.state
    mj = MujocoPlant(s.robot(), s.mujoco, period=s.period, pose=pose0, nu=nu0)
    worst = np.zeros(3)
    for k in range(len(tau) - 1):
        plant.advance(tau[k], s.period)
        applied = mj.advance(tau[k])
        np.testing.assert_allclose(applied, tau[k])  # no torque limit given: held exactly
        pp, pn = plant.state
        mp, mn = mj.state
        worst = np.maximum(worst, [np.hypot(*(pp[:2] - mp[:2])),
                                   abs(math.remainder(pp[2] - mp[2], 2 * math.pi)),
                                   np.abs(pn - mn).max()])
    assert np.abs(plant.nu).max() > 5.0  # the profile really drove the robot
    assert worst[0] < POS_TOL and worst[1] < PHI_TOL and worst[2] < NU_TOL, worst


def _rolling_radius(timeconst):
    """Distance travelled / mean wheel angle, driving straight at ~7 rad/s."""
    s = dualctl.Scenario.from_toml_str(f"[mujoco]\ncontact_timeconst = {timeconst}\n")
    r = s.robot()
    # The motors' limit: an unlimited 5 ms speed loop of this gain is
    # unstable while a wheel slips (only its own 0.0006 kg m^2 inertia).
    mj = MujocoPlant(r, s.mujoco, period=0.005, torque_limit=6.24)
    th0 = np.array([mj.data.qpos[mj._qr], mj.data.qpos[mj._ql]])
    p0 = mj.true_pose
    for _ in range(1000):
        mj.advance(2.0 * (7.0 - mj.nu))
    th = np.array([mj.data.qpos[mj._qr], mj.data.qpos[mj._ql]]) - th0
    assert th.mean() > 30.0 and abs(mj.true_pose[2] - p0[2]) < 1e-3  # straight, really driven
    return np.hypot(*(mj.true_pose[:2] - p0[:2])) / th.mean() / r.r


def test_contact_timeconst_sets_the_rolling_radius():
    # MuJoCo's own soft contact (0.02 s) sinks the wheels under load: the
    # rolling radius is measurably below r, a kinematic mismatch that leaves
    # the adaptive controllers' steady tracking error 18x larger than at the
    # default 0.002 s (docs/mujoco.md).
    soft, stiff = _rolling_radius(0.02), _rolling_radius(0.002)
    assert 0.9975 < soft < 0.9995, soft
    assert 0.9997 < stiff <= 1.0 + 1e-6, stiff
    robot = dualctl.Scenario.default().robot()
    assert 'solref="0.002 1"' in neurobot_xml(robot)  # the default
    assert 'solref="0.02 1"' in neurobot_xml(
        robot, dualctl.Scenario.from_toml_str("[mujoco]\ncontact_timeconst = 0.02\n").mujoco)
    with pytest.raises(dualctl.ConfigError, match=r"mujoco.contact_timeconst = 0.001: must be in \[2 x timestep"):
        dualctl.Scenario.from_toml_str("[mujoco]\ncontact_timeconst = 0.001\n")


def _over_the_step(stiffness):
    """x reached in 8 s creeping at 0.1 m/s (a speed loop, +-6.24 N m) at a
    1 cm step starting 0.4 m ahead of the axle (the front caster meets it
    at x ~ 0.07 m, the wheels at x ~ 0.34 m)."""
    s = dualctl.Scenario.from_toml_str(
        f"[mujoco]\nbump_x = 0.4\nbump_length = 0.5\nbump_height = 0.01\ncaster_stiffness = {stiffness}\n")
    mj = MujocoPlant(s.robot(), s.mujoco, period=0.005, torque_limit=6.24)
    for _ in range(1600):
        mj.advance(5.0 * (1.6 - mj.nu))
    assert mj.is_sane()
    return mj.true_pose[0]


def test_rigid_casters_stall_at_a_step_sprung_ones_climb():
    # Two rigid casters and two wheels are four fixed supports: lifting the
    # front caster onto the step lifts the wheels off the floor (docs/mujoco.md).
    assert _over_the_step(0.0) < 0.1
    assert _over_the_step(1e4) > 0.6
    xml = neurobot_xml(dualctl.Scenario.default().robot(),
                       dualctl.Scenario.from_toml_str("[mujoco]\ncaster_stiffness = 1e4\n").mujoco)
    assert 'type="slide"' in xml and 'stiffness="10000.0"' in xml
    assert 'type="slide"' not in neurobot_xml(dualctl.Scenario.default().robot())


def test_mjcf_comes_from_the_robot_and_the_trial():
    s = dualctl.Scenario.default()
    tr = s.trial(3)
    base = s.robot()
    xml = neurobot_xml(base, s.mujoco, payload=(tr["load_mass"], tr["load_offset"]), torque_limit=6.24)
    m = mujoco.MjModel.from_xml_string(xml)
    loaded = base.with_point_load(tr["load_mass"], tr["load_offset"])
    total = float(m.body_subtreemass[m.body("chassis").id])
    assert total == pytest.approx(loaded.m_c + 2 * loaded.m_w, rel=1e-9)
    assert 'priority="1"' in xml and m.actuator_ctrlrange[0].tolist() == [-6.24, 6.24]
    assert m.opt.timestep == s.mujoco["timestep"]
    # The experiment's true robot (mismatch) and the motors' limit come from the scenario.
    e = s.experiment_setup("tracking")
    assert e["torque_limit"] == pytest.approx(6.240312)
    m2 = mujoco.MjModel.from_xml_string(neurobot_xml(e["true_robot"], s.mujoco, torque_limit=e["torque_limit"]))
    j = m2.joint("right").id
    axle = m2.body_inertia[m2.body("wheel_r").id][1] + m2.dof_armature[m2.jnt_dofadr[j]]
    assert axle == pytest.approx(e["true_robot"].I_w)
    assert m2.dof_damping[m2.jnt_dofadr[j]] == pytest.approx(e["true_robot"].friction[0])


def _short_scenario(tmp_path, extra=""):
    p = tmp_path / "short.toml"
    p.write_text("[experiment]\nduration = 2.0\nreset_time = 1.0\n" + extra)
    return str(p)


def test_experiment_all_short(tmp_path):
    out = tmp_path / "out"
    assert main(["experiment", "all", "--scenario", _short_scenario(tmp_path), "--out", str(out)]) == 0
    for which, fig, kinds in (("tracking", "fig9ab.png", ["ut-dua", "ekf-dua", "ntna"]),
                              ("line-reset", "fig9cd.png", ["ekf-hce", "ut-dua"])):
        d = out / which
        assert (d / fig).stat().st_size > 1000 and (d / "report.md").exists()
        for k in kinds:
            lines = (d / f"timeseries-{k}.csv").read_text().splitlines()
            assert len(lines) == 1 + 401  # 2 s at 5 ms
        summ = json.loads((d / "summary.json").read_text())
        assert summ["plant"] == "mujoco" and summ["timing"]["mujoco_steps"] == 5 * summ["timing"]["control_steps"]
        assert all(not s["diverged"] and math.isfinite(s["cost"]) for s in summ["summaries"])
    assert not [f for f in os.listdir(out / "tracking") if f.startswith(".tmp")]


def test_experiment_odometry_and_bump(tmp_path):
    extra = '[mujoco]\npose = "odometry"\nbump_x = 0.05\nbump_height = 0.01\n'
    out = tmp_path / "o"
    assert main(["experiment", "line-reset", "--scenario", _short_scenario(tmp_path, extra),
                 "--controllers", "ut-dua", "--out", str(out)]) == 0
    import csv
    rows = list(csv.DictReader(open(out / "timeseries-ut-dua.csv")))
    # Odometry is what the controller saw; ground truth is recorded beside it.
    assert any(r["x"] != r["x_true"] for r in rows[1:])
    assert float(rows[-1]["x_true"]) > 0.15  # it climbed the bump and kept going


def test_montecarlo_short(tmp_path):
    out = tmp_path / "mc"
    assert main(["montecarlo", "--trials", "2", "--duration", "2", "--threads", "1", "--out", str(out)]) == 0
    lines = (out / "costs.csv").read_text().splitlines()
    assert lines[0].startswith(",".join(dualctl.COSTS_COLUMNS)) and len(lines) == 1 + 16
    # The CLI's outputs of those costs, by the CLI's analysis.
    stats = json.loads((out / "stats.json").read_text())
    assert stats == dualctl.analyse(out / "costs.csv").to_dict()
    assert {c["name"] for c in stats["controllers"]} == {dualctl.Controller(k).label for k in dualctl.KINDS}
    for f in ("summary.csv", "report.md", "boxplot.png", "means.png", "normality.png", "timing.json"):
        assert (out / f).exists(), f
    # The CLI's schema: the keys of a `dualctl montecarlo` stats.json, at every level.
    cli = dualctl.montecarlo(dualctl.Scenario.default().with_values({"trajectory.duration": 2.0}), trials=2)

    def keys(v):
        if isinstance(v, dict):
            return {k: keys(x) for k, x in v.items()}
        if isinstance(v, list):
            return [keys(x) for x in v[:1]]
        return None

    assert keys(stats) == keys(cli.stats)


@pytest.mark.parametrize("line, key, allowed", [
    ("floor_friction = -1", "mujoco.floor_friction", "in (0, 10]"),
    ("casters = 3", "mujoco.casters", "1 or 2"),
    ("timestep = 0.0007", "mujoco.timestep", "a whole fraction of the control periods"),
    ("bump_height = 0.05", "mujoco.bump_height", "in [0, 0.03] m"),
    ("slip_patch = [1.0, 0.0, 0.5, 1.0]", "mujoco.slip_patch", "x0 < x1"),
])
def test_bad_mujoco_keys(line, key, allowed):
    with pytest.raises(dualctl.ConfigError) as e:
        dualctl.Scenario.from_toml_str(f"[mujoco]\n{line}\n", name="bad.toml")
    assert e.value.key == key and allowed in str(e.value) and str(e.value).startswith("bad.toml:")


def test_bad_mujoco_names_and_exit_code(tmp_path, capsys):
    for text, word in (('[mujoco]\npose = "gps"\n', "ground-truth"), ("[mujoco]\nfloor = 1\n", "floor")):
        with pytest.raises(dualctl.ConfigError) as e:
            dualctl.Scenario.from_toml_str(text)
        assert word in str(e.value)
    bad = tmp_path / "bad.toml"
    bad.write_text("[mujoco]\nslip_friction = 0\n")
    out = tmp_path / "never"
    assert main(["experiment", "tracking", "--scenario", str(bad), "--out", str(out)]) == 2
    assert "mujoco.slip_friction = 0: must be in (0, 10]" in capsys.readouterr().err
    assert not out.exists()


def test_a_period_mujoco_cannot_hold_refuses_only_the_mujoco_montecarlo(tmp_path, capsys):
    bad = tmp_path / "p.toml"
    bad.write_text("[controller]\nperiod = 0.0036\n")
    s = dualctl.Scenario.from_toml(str(bad))  # the CLI's scenario: valid
    with pytest.raises(dualctl.ConfigError, match=r"mujoco.timestep = 0.001: must be a whole fraction"):
        s.check_mujoco_period()
    out = tmp_path / "never"
    assert main(["montecarlo", "--trials", "2", "--scenario", str(bad), "--out", str(out)]) == 2
    assert "controller.period = 0.0036 s" in capsys.readouterr().err
    assert not out.exists()


def test_scenario_files_parse_and_round_trip():
    for f in ("mujoco-slip.toml", "mujoco-bump.toml"):
        s = dualctl.Scenario.from_toml(os.path.join(SCEN, f))
        assert s.mujoco != dualctl.Scenario.default().mujoco
        assert dualctl.Scenario.from_toml_str(s.to_toml()) == s
    # A scenario without [mujoco] does not write one (CLI outputs unchanged).
    assert "[mujoco]" not in dualctl.Scenario.default().to_toml()


def test_plant_refuses_a_period_of_no_whole_steps():
    # The study layer's rule and message (Scenario.check_mujoco_period).
    s = dualctl.Scenario.default()
    with pytest.raises(dualctl.ConfigError, match=r"^mujoco.timestep = 0.001: must be a whole fraction"):
        MujocoPlant(s.robot(), s.mujoco, period=0.0036)
    assert MujocoPlant(s.robot(), s.mujoco, period=0.005).nstep == 5


def test_montecarlo_runs_the_scenarios_baselines(tmp_path):
    """A scenario's montecarlo.baselines run on MuJoCo beside the eight, as
    `dualctl montecarlo` runs them: extra rows of costs.csv and of the CLI's
    analysis, the eight's rows those of a run without them."""
    base = tmp_path / "b.toml"
    base.write_text('[montecarlo]\nbaselines = ["pi", "ce-rls"]\n')
    out, out0 = tmp_path / "mc", tmp_path / "mc0"
    args = ["montecarlo", "--trials", "2", "--duration", "1", "--threads", "1"]
    assert main(args + ["--scenario", str(base), "--out", str(out)]) == 0
    assert main(args + ["--out", str(out0)]) == 0
    import csv
    rows = list(csv.DictReader(open(out / "costs.csv")))
    rows0 = list(csv.DictReader(open(out0 / "costs.csv")))
    assert len(rows) == 2 * 10 and {r["controller"] for r in rows} >= {"PI", "CE-RLS"}
    keep = ("trial", "controller", "cost", "diverged")
    assert [tuple(r[k] for k in keep) for r in rows if r["controller"] not in ("PI", "CE-RLS")] == [
        tuple(r[k] for k in keep) for r in rows0
    ]
    stats = json.loads((out / "stats.json").read_text())
    assert [c["name"] for c in stats["controllers"]][-2:] == ["PI", "CE-RLS"]
    assert all(math.isfinite(float(r["cost"])) for r in rows if r["controller"] in ("PI", "CE-RLS"))
