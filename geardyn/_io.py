"""Writing results: one place that decides how a Dataset becomes a NetCDF file."""

from __future__ import annotations

#: NetCDF-4 (HDF5) through the reference netCDF-C library. h5netcdf writes the same format
#: but pays ~3.6 ms per variable (a 55-variable sweep: 0.20 s against 0.04 s here), which
#: dominated `geardyn paper --quick`; files from either engine read back identically.
NETCDF_ENGINE = "netcdf4"


def write_netcdf(ds, path) -> None:
    """Write ``ds`` (an :class:`xarray.Dataset`) to ``path`` as NetCDF-4."""
    ds.to_netcdf(path, engine=NETCDF_ENGINE)
