"""Result objects and their views: static results (JSON, text), sweep datasets (xarray, NetCDF), CF metadata, maps."""
