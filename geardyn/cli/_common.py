"""Helpers shared by the command modules: choosing a system, printing JSON, checking and
writing a single output file."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import click

from .._validate import ParameterError

__all__ = ["SET_HELP", "check_output_file", "dump_json", "parse_assignment",
           "set_option", "system_from", "write_dataset", "write_figure"]  # fmt: skip

SET_HELP = (
    "Change one parameter of the preset, NAME=VALUE (repeatable), e.g. "
    "--set Fm=0.2 --set bearing=roller --set clamp=y_g1. Names are those of a study file's "
    "set (geardyn.system_from_spec): the fields of GearRotorSystem (kappa11 ... zeta33, Fm, "
    "Fah, FaT, Fb1, Fb2, bh, bb1, bb2, bearing, clamp, phi_h, phi_T) and the derived names "
    "(k_hat, bb, Fah_ratio, Fah2, Fah3, stiffness_amplitude, contact_ratio, stiffness_phase: "
    "applied after the others, in order); a time-varying mesh stiffness is --set "
    "mesh_stiffness=rectangular:CR:A[:PHASE], fourier:A1[,A2...] or none."
)


def set_option(f):
    """The ``--set NAME=VALUE`` option (repeatable) of every command that takes a system."""
    return click.option(
        "--set", "-s", "assignments", multiple=True, metavar="NAME=VALUE", help=SET_HELP
    )(f)


def workers_option(f):
    """``--workers / -j``: worker threads of a study command (default: all cores where it
    pays, :func:`geardyn.study.executors.worth_threads`)."""
    return click.option("--workers", "-j", type=click.IntRange(min=1), default=None,
                        help="Worker threads (default: all cores where it pays).")(f)  # fmt: skip


def output_options(what: str, figure: str):
    """``--out`` (NetCDF of ``what``), ``--plot`` (the ``figure``), ``--overwrite`` and
    ``--progress/--no-progress`` of a study command; :func:`check_outputs` checks them."""
    options = (
        click.option("--out", "out_path", type=click.Path(dir_okay=False), default=None,
                     help=f"Write {what} as NetCDF-4 (.nc)."),
        click.option("--plot", "plot_path", type=click.Path(dir_okay=False), default=None,
                     help=f"Write {figure} (PNG, PDF, SVG by extension)."),
        click.option("--overwrite", is_flag=True, help="Replace existing --out / --plot files."),
        click.option("--progress/--no-progress", default=True, show_default=True,
                     help="Progress bar with ETA on stderr."),
    )  # fmt: skip

    def decorate(f):
        for option in reversed(options):
            f = option(f)
        return f

    return decorate


def check_outputs(out_path, plot_path, overwrite: bool) -> None:
    """Refuse, before any work, ``--out`` / ``--plot`` of :func:`output_options` that have
    the wrong suffix, cannot or must not be written (:func:`check_output_file`), or name the
    same file."""
    if out_path is not None and not out_path.endswith(".nc"):
        raise click.BadParameter(f"must end in .nc (got {out_path!r}).", param_hint="--out")
    if plot_path is not None and Path(plot_path).suffix.lower() not in (".png", ".pdf", ".svg"):
        raise click.BadParameter(f"must end in .png, .pdf or .svg (got {plot_path!r}).",
                                 param_hint="--plot")  # fmt: skip
    for path, field in ((out_path, "--out"), (plot_path, "--plot")):
        if path is not None:
            check_output_file(path, field, overwrite)
    if out_path and plot_path and Path(out_path).resolve() == Path(plot_path).resolve():
        raise click.UsageError("--out and --plot name the same file.")


def parse_assignment(text: str) -> tuple[str, object]:
    """``"Fm=0.2"`` -> ``("Fm", 0.2)``: the text of a number for a numeric name of the
    parameter registry, the text itself otherwise (``clamp=y_g1,y_g2``,
    ``mesh_stiffness=rectangular:1.6:0.2``, ``bearing=roller``: read by
    :func:`geardyn.system_from_spec`)."""
    from ..model.parameters import PARAMETERS

    name, sep, raw = text.partition("=")
    name, raw = name.strip(), raw.strip()
    if not sep or not name or not raw:
        raise ParameterError(f"`--set` expects NAME=VALUE (got {text!r}).")
    p = PARAMETERS.get(name)
    if p is None or not p.numeric:  # (an unknown name: the reader's message, with a hint)
        return name, raw
    try:
        return name, float(raw)
    except ValueError:
        raise ParameterError(f"`{name}` must be a number (got {raw!r} in --set).") from None


def system_from(name: str, assignments=()):
    """The preset ``name`` with the ``--set`` changes: the command-line syntax of
    :func:`geardyn.system_from_spec` (``{"preset": name, "set": [(NAME, VALUE), ...]}``;
    the fields at once, then the derived names such as ``k_hat`` in order)."""
    from ..model.spec import system_from_spec

    changes = [parse_assignment(a) for a in assignments]
    return system_from_spec({"preset": name, "set": changes} if changes else {"preset": name})


def _clean(obj):
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    return obj


def dump_json(obj) -> None:
    """Print ``obj`` as JSON on stdout (non-finite numbers become null)."""
    click.echo(json.dumps(_clean(obj), indent=2))


def check_output_file(path, field: str, overwrite: bool = False) -> Path:
    """Refuse, before any work, an output file that cannot or must not be written.

    No control characters; the folder exists and is writable; no folder in the way; an
    existing file only with ``overwrite`` (a lone file has no marker to tell geardyn's own).

    Raises
    ------
    geardyn.study.safety.OutputLocationError
    """
    from ..study.safety import OutputLocationError, check_location

    text = os.fspath(path)
    if not text.strip() or any(ord(c) < 32 or ord(c) == 127 for c in text):
        raise OutputLocationError(f"`{field}` must be a file name without control characters "
                                  f"(got {text!r}).")  # fmt: skip
    p = Path(text)
    if p.is_dir():
        raise OutputLocationError(f"`{field}` = {text!r} is a directory; give a file name.")
    parent = p.parent
    if not parent.is_dir():
        raise OutputLocationError(f"`{field}` = {text!r}: the folder {str(parent)!r} does "
                                  "not exist (or is not a folder); create it first.")  # fmt: skip
    check_location(parent, field)
    if (p.exists() or p.is_symlink()) and not overwrite:
        raise OutputLocationError(f"`{field}` = {text!r} exists; pass --overwrite to replace "
                                  "it, or choose another name.")  # fmt: skip
    return p


def write_dataset(path, make, label: str = "netcdf") -> None:
    """Write the dataset ``make()`` to ``path`` (checked by :func:`check_outputs`) as NetCDF-4,
    replacing it whole (never a partial file), and say so on stderr as ``label: path``."""
    from .._io import write_netcdf
    from ..study.safety import replace_file

    ds = make()
    replace_file(path, lambda tmp: write_netcdf(ds, tmp))
    click.echo(f"{label}: {path}", err=True)


def write_figure(path, make) -> None:
    """Save the figure ``make()`` to ``path`` (format by extension, 120 dpi), whole."""
    from ..study.safety import replace_file

    fig = make()
    replace_file(path, lambda tmp: fig.savefig(tmp, dpi=120))
    click.echo(f"figure: {path}", err=True)
