"""Every kind of failure becomes its exception, with the CLI's one-line message."""

from __future__ import annotations

import pytest

import dzctl

CASE2 = "scenarios/paper-case2.toml"


def test_the_classes_form_one_hierarchy():
    for cls in (dzctl.ScenarioError, dzctl.SweepError, dzctl.ParamError, dzctl.RunError,
                dzctl.OutputError):
        assert issubclass(cls, dzctl.DzctlError) and issubclass(cls, Exception)


def test_a_bad_scenario_file_gives_the_cli_message(root, cli, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text((root / CASE2).read_text().replace("eps = 0.003", "eps = -0.5"))
    with pytest.raises(dzctl.ScenarioError) as e:
        dzctl.run(str(bad))
    p = cli("check", str(bad), check=False)
    assert p.returncode == 2
    assert p.stderr.strip() == f"dzctl: error: {e.value}"
    assert e.value.file == str(bad)
    assert e.value.field == "observer.eps"
    assert "-0.5" in str(e.value) and "\n" not in str(e.value)


def test_a_missing_file_is_named(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(dzctl.ScenarioError) as e:
        dzctl.run(missing)
    assert str(missing) in str(e.value) and "cannot read" in str(e.value)


def test_a_dict_error_names_the_dotted_field(root):
    d = dzctl.load_scenario(root / CASE2)
    d["observer"]["theta_hat0"] = [0.0, "zero"]
    with pytest.raises(dzctl.ScenarioError) as e:
        dzctl.run(d)
    assert e.value.field == "observer.theta_hat0[1]"
    assert str(e.value).startswith("observer.theta_hat0[1]: invalid type")
    d = dzctl.load_scenario(root / CASE2)
    d["controller"]["k_f"] = -1.0
    with pytest.raises(dzctl.ScenarioError, match=r"controller\.k_f.*-1"):
        dzctl.run(d)
    d = dzctl.load_scenario(root / CASE2)
    d["plant"]["tau_vv"] = 1.0
    with pytest.raises(dzctl.ScenarioError) as e:
        dzctl.check(d)
    assert e.value.field == "plant.tau_vv" and "unknown field" in str(e.value)


def test_a_toml_syntax_error_names_the_line():
    with pytest.raises(dzctl.ScenarioError, match="line 2"):
        dzctl.run("name = 'x'\n[plant\n")


def test_a_bad_sample_time_is_a_scenario_error(root):
    with pytest.raises(dzctl.ScenarioError, match="simulation.sample_time"):
        dzctl.run(root / CASE2, sample_time=-1.0)


def test_not_a_scenario_at_all():
    with pytest.raises(dzctl.ScenarioError, match="type `int`"):
        dzctl.run(42)


def test_sweep_errors(root, cli, tmp_path):
    from conftest import quick_sweep, quick_sweep_file

    bad = dict(quick_sweep(), runs=0)
    with pytest.raises(dzctl.SweepError) as e:
        dzctl.sweep(bad)
    assert e.value.field == "runs" and "at least 1 run" in str(e.value)
    bad = quick_sweep()
    bad["vary"][0]["dist"] = "triangle"
    with pytest.raises(dzctl.SweepError, match=r"vary #1 \(plant.a_cbi\).*triangle"):
        dzctl.sweep(bad)
    f = quick_sweep_file(tmp_path)
    f.write_text(f.read_text().replace("runs = 6", "runs = -3"))
    with pytest.raises(dzctl.SweepError) as e:
        dzctl.sweep(str(f))
    p = cli("sweep", str(f), "--out", str(tmp_path / "o"), check=False)
    assert p.returncode == 2 and p.stderr.strip() == f"dzctl: error: {e.value}"
    with pytest.raises(dzctl.SweepError) as e:
        dzctl.sweep(quick_sweep(), shard="3/2")
    assert e.value.field == "shard"
    with pytest.raises(dzctl.SweepError, match="shard"):
        dzctl.sweep(quick_sweep(), shard=(0, 2))


def test_merge_errors_name_the_missing_shard():
    from conftest import quick_sweep

    a = dzctl.sweep(quick_sweep(), shard=(1, 3))
    b = dzctl.sweep(quick_sweep(), shard=(3, 3))
    with pytest.raises(dzctl.SweepError, match="missing shard 2/3"):
        dzctl.merge([a, b])
    other = dict(quick_sweep(), seed=12)
    c = dzctl.sweep(other, shard=(2, 3))
    with pytest.raises(dzctl.SweepError, match="not a shard of the same sweep"):
        dzctl.merge([a, b, c])


PARAMS = dict(eps=0.003, k_o=0.2, a_2=10.0, gamma_a=1.0, gamma_b=1.0, k_c1=5e-5, k_c2=0.4,
              tau_t1=0.001, k_f=0.0031, a_m=2.0, b_m=10.0, u_min=0.0, u_max=0.2)


def test_controller_param_errors():
    with pytest.raises(dzctl.ParamError) as e:
        dzctl.Controller(dict(PARAMS, eps=-1.0))
    assert e.value.field == "eps" and e.value.value == -1.0 and "eps" in str(e.value)
    p = dict(PARAMS)
    del p["k_o"]
    with pytest.raises(dzctl.ParamError, match="missing `k_o`"):
        dzctl.Controller(p)
    with pytest.raises(dzctl.ParamError, match="unknown key `kc1`"):
        dzctl.Controller(dict(PARAMS, kc1=1.0))
    with pytest.raises(dzctl.ParamError, match="params.a_m: expected a number"):
        dzctl.Controller(dict(PARAMS, a_m="fast"))
    with pytest.raises(dzctl.ParamError, match="manual_u"):
        dzctl.Controller(PARAMS, manual_u=0.5)
    with pytest.raises(dzctl.ParamError, match="mode"):
        dzctl.Controller(PARAMS, mode="cruise")
    with pytest.raises(dzctl.ParamError, match="max_substeps"):
        dzctl.Controller(PARAMS, options={"max_substeps": 0})
    with pytest.raises(dzctl.ParamError, match="x1_hat"):
        dzctl.Controller(PARAMS, initial={"x1_hat": float("nan")})
    c = dzctl.Controller(PARAMS)
    with pytest.raises(dzctl.ParamError, match="manual_u"):
        c.set_mode("manual", u=-0.1)
    assert c.mode == "manual" and c.manual_u == 0.0


def test_a_failed_integration_is_a_run_error(root):
    d = dzctl.load_scenario(root / CASE2)
    # a gain inside the parameter range that the integrator cannot follow
    d["simulation"].update(horizon=3.0)
    d["controller"]["k_c1"] = 1e25
    with pytest.raises(dzctl.RunError, match="paper-case2: integration failed"):
        dzctl.run(d)


def test_an_unwritable_output_is_an_output_error(root, tmp_path):
    r = dzctl.run(dict(dzctl.load_scenario(root / CASE2), simulation=dict(
        dzctl.load_scenario(root / CASE2)["simulation"], horizon=2.5, output_dt=0.01)))
    blocker = tmp_path / "file"
    blocker.write_text("")
    with pytest.raises(dzctl.OutputError, match=str(blocker)):
        r.figures(blocker / "sub")


def test_tiny_values_are_named_compactly(root):
    d = dzctl.load_scenario(root / CASE2)
    d["simulation"].update(rtol=1e-300)
    with pytest.raises(dzctl.ScenarioError, match=r"simulation.rtol: rtol = 1e-300 must lie in \[1e-14, 1\)"):
        dzctl.run(d)
