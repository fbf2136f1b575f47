"""``geardyn sweep``: a frequency response with its jumps from the shell."""

from __future__ import annotations

import xarray as xr
from click.testing import CliRunner

from geardyn.cli import main


def _run(*args):
    return CliRunner().invoke(main, ["sweep", *args])


def test_sweep_finds_the_jumps_of_fig6a_and_writes_its_files(tmp_path):
    nc, png = tmp_path / "f.nc", tmp_path / "f.png"
    r = _run("fig6a", "--omega", "0.3:0.6:16", "--direction", "both", "--transient", "150",
             "--periods", "32", "--out", str(nc), "--plot", str(png), "--no-progress")
    assert r.exit_code == 0, r.output
    # the softening jump of the backlash system (Fig. 6(a)): up near 0.4, down near 0.37
    ups = [ln for ln in r.output.splitlines() if ln.strip().startswith("up jump")]
    downs = [ln for ln in r.output.splitlines() if ln.strip().startswith("down jump")]
    assert len(ups) == 1 and len(downs) == 1, r.output
    with xr.open_dataset(nc) as ds:
        assert ds.sizes["omega"] == 16 and list(ds["direction"].values) == ["up", "down"]
        assert float(ds["p_a"].sel(direction="down").max()) > \
            1.5 * float(ds["p_a"].sel(direction="up").sel(omega=0.38, method="nearest"))
    assert png.stat().st_size > 10_000


def test_sweep_refuses_bad_input_in_one_line(tmp_path):
    for args, text in (
        (["--omega", "0.3:x"], "is not START:STOP:N"),
        (["--omega", "0.3:0.6:0"], "N must be between 1 and"),
        (["--omega", "-1,2"], "finite and > 0"),
        (["--omega", "0.3:0.6:4", "--out", str(tmp_path / "f.txt")], "must end in .nc"),
    ):
        r = _run("fig6a", *args, "--no-progress")
        assert r.exit_code == 2, (args, r.output)
        assert text in r.output and "Traceback" not in r.output
    existing = tmp_path / "x.nc"
    existing.write_text("not geardyn's")
    r = _run("fig6a", "--omega", "0.3:0.6:4", "--out", str(existing), "--no-progress")
    assert r.exit_code == 2 and "exists" in r.output
    assert existing.read_text() == "not geardyn's"
