"""The command line (geardyn.cli): outputs, one-line errors, help of every command."""

import json
import shutil
import subprocess
import sys
from pathlib import Path

import click
import numpy as np
import pytest
from click.testing import CliRunner

import geardyn
from geardyn.cli import main

runner = CliRunner()


def _run(*args):
    return runner.invoke(main, list(args), prog_name="geardyn")


def _all_commands(group: click.Group, prefix=()):
    for name, cmd in group.commands.items():
        yield prefix + (name,)
        if isinstance(cmd, click.Group):
            yield from _all_commands(cmd, prefix + (name,))


def _assert_one_line_error(result, *fragments):
    assert result.exit_code == 2, result.output
    err = result.stderr.strip()
    assert err.startswith("error: ") and "\n" not in err, err
    assert "Traceback" not in result.output
    assert result.stdout == ""
    for f in fragments:
        assert f in err, err


def test_modes_fig17_json_returns_the_three_frequencies():
    r = _run("modes", "fig17", "--json")
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    np.testing.assert_array_equal(np.round(data["frequencies"], 3), (0.758, 1.118, 1.475))
    assert data["dofs"] == ["y_g1", "y_g2", "p"]
    w_n = (2e8 / 0.25) ** 0.5
    np.testing.assert_allclose(data["frequencies_hz"], np.array(data["frequencies"]) * w_n
                               / (2 * np.pi), rtol=1e-12)  # fmt: skip
    assert [m["character"] for m in data["modes"]] == [
        "transverse-torsional coupled", "purely transverse", "transverse-torsional coupled"]
    shape2 = data["modes"][1]["shape"]
    assert shape2["y_g1"] == pytest.approx(shape2["y_g2"]) and abs(shape2["p"]) < 1e-12


def test_modes_table_output_and_set_option():
    r = _run("modes", "table1-k1")
    assert r.exit_code == 0, r.output
    for text in ("0.3961", "0.5000", "1.2622", "Hz", "purely transverse", "y_g1", "p"):
        assert text in r.stdout
    r = _run("modes", "fig6a", "--json")  # 2-DOF, no physical scale: no Hz
    data = json.loads(r.stdout)
    assert data["frequencies_hz"] is None and data["dofs"] == ["y_g2", "p"]
    r = _run("modes", "fig17", "--set", "kappa11=2.5", "-s", "kappa22=2.5", "--json")
    data = json.loads(r.stdout)
    assert r.exit_code == 0 and data["parameters"]["kappa11"] == 2.5
    r = _run("modes", "table1-k5", "--set", "clamp=y_g1", "--json")
    assert json.loads(r.stdout)["dofs"] == ["y_g2", "p"]


def test_presets_command():
    r = _run("presets")
    assert r.exit_code == 0, r.output
    for name in ("table1-k5", "fig17", "fig28c", "munro-0.25"):
        assert name in r.stdout
    r = _run("presets", "--json")
    data = json.loads(r.stdout)
    assert [d["name"] for d in data] == list(geardyn.presets())
    fig12 = next(d for d in data if d["name"] == "fig12")
    assert fig12["omegas"] == [0.85] and fig12["statement"] and fig12["description"]


def test_unknown_preset_is_a_one_line_error():
    _assert_one_line_error(_run("modes", "fig99"), "unknown preset 'fig99'")


@pytest.mark.parametrize("args, fragment", [
    (("modes", "fig17", "--set", "kappa11=-1"), "`kappa11` must be > 0 (got -1.0)"),
    (("modes", "fig17", "--set", "kappa11=abc"), "`kappa11` must be a number"),
    (("modes", "fig17", "--set", "kappa11"), "`--set` expects NAME=VALUE"),
    (("modes", "fig17", "--set", "spin=1"), "unknown parameter `spin`"),
    (("modes", "fig17", "--set", "bearing=needle"), "`bearing` must be one of"),
    (("modes", "fig6a", "--set", "Fb1=0.1"), "`Fb1` must be 0 when y_g1 is clamped"),
    (("modes",), "Missing argument 'PRESET'"),
    (("modes", "fig17", "--colour"), "--colour"),
    (("nosuchcommand",), "No such command 'nosuchcommand'"),
    (("bearing-curves", "--law", "needle"), "Invalid value for '--law'"),
    (("bearing-curves", "--y-max", "0.5"), "`y_max` must be > 1 clearance"),
    (("bearing-curves", "-n", "0.5"), "`exponent` must be >= 1"),
    (("bearing-curves", "--out", "x/y/z/fig.png"), "does not exist"),
    (("bearing-curves", "--out", "fig.nosuchformat"), "not supported"),
    (("modes", "fig17", "--set", "mesh_stiffness=rect:1"), "`mesh_stiffness` must be rectangul"),
    (("modes", "fig17", "--set", "contact_ratio=1.5"), "the system has no `mesh_stiffness`"),
    (("modes", "mesh-3dof-rectangular", "--set", "contact_ratio=2.5"), "must be in [1.001, 1.999]"),
    # refused before the simulation (a --plot of an unknown format failed after it)
    (("simulate", "fig17", "--omega", "1.4", "--plot", "f.txt"), "must end in .png, .pdf"),
    (("simulate", "fig17", "--omega", "1.4", "--out", "f.png"), "--out: must end in .nc"),
])  # fmt: skip
def test_user_mistakes_are_one_line_errors(args, fragment, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _assert_one_line_error(_run(*args), fragment)


def test_set_takes_derived_names_and_a_mesh_stiffness():
    from geardyn.cli._common import system_from

    s = system_from("fig17", ["mesh_stiffness=rectangular:1.6:0.2:0.25", "k_hat=5"])
    assert s.mesh_stiffness == geardyn.MeshStiffness.rectangular(1.6, 0.2, 0.25)
    assert s.kappa11 == 5 * s.kappa13 and s.kappa22 == 5 * s.kappa23
    s = system_from("mesh-3dof-rectangular", ["stiffness_amplitude=0.3", "contact_ratio=1.4"])
    assert (s.mesh_stiffness.amplitude, s.mesh_stiffness.contact_ratio) == (0.3, 1.4)
    assert system_from("mesh-3dof-rectangular", ["mesh_stiffness=none"]).mesh_stiffness is None
    f = system_from("fig17", ["mesh_stiffness=fourier:0.1,0.02", "Fah2=0.01"])
    assert list(f.mesh_stiffness.amplitudes) == [0.1, 0.02] and f.multi_harmonic
    r = _run("simulate", "fig17", "--omega", "1.3", "--periods", "16", "--transient", "40",
             "--set", "mesh_stiffness=rectangular:1.6:0.2")  # fmt: skip
    assert r.exit_code == 0 and "exact solver" in r.stdout, r.output


def test_help_of_every_command():
    r = _run("--help")
    assert r.exit_code == 0 and "Usage: geardyn" in r.stdout
    commands = list(_all_commands(main))
    assert {("presets",), ("modes",), ("bearing-curves",)} <= set(commands)
    for path in commands:
        r = _run(*path, "--help")
        assert r.exit_code == 0, (path, r.output)
        assert "Usage:" in r.stdout and "Options:" in r.stdout
        cmd = main
        for p in path:
            cmd = cmd.commands[p]
        for param in cmd.params:  # every option explains itself
            if isinstance(param, click.Option) and param.name != "help":
                assert param.help, (path, param.name)


def test_version():
    r = _run("--version")
    assert r.exit_code == 0 and geardyn.__version__ in r.stdout


def test_bearing_curves_writes_a_png(tmp_path):
    out = tmp_path / "fig3.png"
    r = _run("bearing-curves", "--out", str(out), "--dpi", "50")
    assert r.exit_code == 0, r.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 1000
    assert "1.347 b_b" in r.stdout and "1.63 b_b" in r.stdout


def test_bearing_curves_data():
    from geardyn.plot import bearing_curves

    c = bearing_curves(y_max=5.0, n_points=501)
    y = c["y"]
    assert y[0] == 0 and y[-1] == 5.0
    inside = y <= 1.0
    assert np.all(c["exact"][inside] == 0) and np.all(c["A"][inside] == 0)
    np.testing.assert_allclose(c["A"][~inside], y[~inside] - 1.0)
    np.testing.assert_allclose(c["B"][y > 1.63], y[y > 1.63] - 1.63)
    i3 = np.argmin(np.abs(y - 3.0))
    assert c["tangent"][i3] == pytest.approx(c["exact"][i3], rel=1e-9)  # tangent touches at 3b


def _console_script():
    exe = Path(sys.executable).parent / "geardyn"
    return str(exe) if exe.exists() else shutil.which("geardyn")


def test_console_script_subprocess():
    """The installed entry point `geardyn = geardyn.cli:main` in a real process."""
    exe = _console_script()
    if exe is None:
        pytest.skip("the geardyn console script is not installed (pip install .)")
    ok = subprocess.run([exe, "modes", "fig17", "--json"], capture_output=True, text=True,
                        timeout=120)  # fmt: skip
    assert ok.returncode == 0, ok.stderr
    freqs = json.loads(ok.stdout)["frequencies"]
    np.testing.assert_array_equal(np.round(freqs, 3), (0.758, 1.118, 1.475))
    bad = subprocess.run([exe, "modes", "nosuchpreset"], capture_output=True, text=True,
                         timeout=120)  # fmt: skip
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr.startswith("error: unknown preset") and bad.stderr.count("\n") == 1
    assert "Traceback" not in bad.stderr


ROOT = Path(__file__).resolve().parents[1]


def _quick_start():
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = section.split("```bash", 1)[1].split("```", 1)[0]
    return [line.strip() for line in block.strip().splitlines() if line.strip()]


@pytest.mark.skipif(not (ROOT / "README.md").exists(), reason="not run from a source checkout")
def test_readme_quick_start_is_two_commands_and_ci_runs_the_second(tmp_path):
    install_and_run, install_and_test = _quick_start()
    assert install_and_run.startswith("pip install . && geardyn ")
    args = install_and_run.split("&& geardyn ", 1)[1].split()
    if args[0] == "paper":  # the main job works; the full run is the slow tier's business
        args += ["--only", "table1,sec4.4,fig3", "--out", str(tmp_path), "--no-progress"]
    assert _run(*args).exit_code == 0  # the main job of the quick start works
    assert install_and_test == 'pip install ".[test]" && python -m pytest'
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert install_and_test in [line.strip() for line in ci]
    assert (ROOT / ".ci" / "run").stat().st_mode & 0o111  # executable
