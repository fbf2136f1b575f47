"""Writing results: one place that decides how a Dataset becomes a NetCDF file."""

from __future__ import annotations

import numpy as np

#: NetCDF-4 (HDF5) through the reference netCDF-C library. h5netcdf writes the same format
#: but pays ~3.6 ms per variable (a 55-variable sweep: 0.20 s against 0.04 s here), which
#: dominated `geardyn paper --quick`; files from either engine read back identically.
NETCDF_ENGINE = "netcdf4"


def write_netcdf(ds, path) -> None:
    """Write ``ds`` (an :class:`xarray.Dataset`) to ``path`` as NetCDF-4."""
    ds.to_netcdf(path, engine=NETCDF_ENGINE)


def label_cf(ds, long_names: dict | None = None, units: dict | None = None):
    """Give every variable and coordinate of ``ds`` a CF ``long_name`` (from
    ``long_names``, else its name in words) and every numeric one ``units`` (from
    ``units``, else "1": geardyn's quantities are dimensionless, lengths in units of b_c);
    attributes already set are kept. Returns ``ds``."""
    long_names, units = long_names or {}, units or {}
    for name in ds.variables:
        a = ds[name].attrs
        a.setdefault("long_name", long_names.get(name, str(name).replace("_", " ")))
        if ds[name].dtype.kind not in "USO":
            a.setdefault("units", units.get(name, "1"))
    return ds


def clean_attr(v):
    """A NetCDF-safe attribute value (bool -> int, None -> "", numbers and text as they are,
    anything else as text)."""
    if isinstance(v, bool | np.bool_):
        return int(v)
    if v is None:
        return ""
    if isinstance(v, int | float | str | np.integer | np.floating):
        return v
    return str(v)
