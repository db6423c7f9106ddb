"""Maps of sweep results (matplotlib, Agg backend): polar maps over (tilt, azimuth).

:func:`plot_polar_map` draws one variable of a sweep Dataset (:mod:`pkm_ked.results.dataset`)
with ``pcolormesh`` on a ``projection="polar"`` axis directly — the azimuth coordinate
(e.g. psi) as the polar angle and the tilt (e.g. theta) as the radius, in degrees — since
xarray's own plotting on a polar axis draws a thin wedge. Poses whose status is not ``ok``
are left blank.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_polar_map", "polar_axes", "default_selection", "describe_selection"]

_MAGNITUDE_UNITS = {"force": "N", "moment": "N*m", "translation": "m", "rotation": "rad"}


def _mpl():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def polar_axes(figsize=(6.4, 5.6)):
    """A new (figure, polar axis)."""
    plt = _mpl()
    fig = plt.figure(figsize=figsize)
    return fig, fig.add_subplot(projection="polar")


def default_selection(ds, var: str) -> dict:
    """The first entry of every non-grid dimension of ``var`` (the mode 1 frequency, dx, ...)
    — except for reactions, the largest force component's joint: its |F| magnitude is shown
    when no component is chosen (see :func:`plot_polar_map`)."""
    da = ds[var]
    sel = {}
    for d in da.dims:
        if d in ("joint", "axis", "axis2", "mode"):
            sel[d] = da[d].values[0].item() if hasattr(da[d].values[0], "item") else da[d].values[0]
    return sel


def describe_selection(sel: dict) -> str:
    return ", ".join(f"{k}={v}" for k, v in sel.items())


def _edges(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def plot_polar_map(ds, var: str, *, radius: str = "theta", angle: str = "psi", select: dict | None = None,
                   magnitude: str | None = None, path=None, ax=None, cmap: str = "viridis",
                   title: str | None = None, scale: float = 1.0, unit_label: str | None = None):
    """Draw ``ds[var]`` over the grid (``radius``, ``angle``) on a polar axis.

    ``select``: values of the other dimensions (e.g. ``{"joint": "limb1.S", "axis": "x"}``,
    ``{"mode": 1}``); missing ones take their first value. ``magnitude``: the length of the
    vector over ``axis`` instead of one component, named ``"force"`` / ``"moment"`` for
    ``reaction_force_*`` / ``reaction_moment_*``, ``"translation"`` / ``"rotation"`` for
    ``displacement_translation`` / ``displacement_rotation``. ``scale`` multiplies the values (e.g. 1e6 for µm) and ``unit_label`` names the
    result. Writes a PNG to ``path`` when given; returns the figure."""
    plt = _mpl()
    da = ds[var]
    for d in (radius, angle):
        if d not in da.dims:
            raise ValueError(f"{var} has no dimension {d!r} (its dims: {da.dims}); the sweep grid must "
                             f"contain {radius} and {angle}")
    sel = dict(select or {})
    if magnitude is not None:
        if magnitude not in _MAGNITUDE_UNITS or "axis" not in da.dims or magnitude not in var:
            raise ValueError(f"magnitude={magnitude!r} does not fit {var!r}: use force / moment with "
                             "reaction_force_* / reaction_moment_*, translation / rotation with "
                             "displacement_translation / displacement_rotation")
        da = np.sqrt((da ** 2).sum("axis", skipna=False))
        sel.pop("axis", None)
    for d in da.dims:
        if d not in (radius, angle) and d not in sel:
            sel[d] = da[d].values[0]
    if sel:
        da = da.sel({k: v for k, v in sel.items() if k in da.dims})
    extra = [d for d in da.dims if d not in (radius, angle)]
    if extra:
        raise ValueError(f"select a value of {extra} (e.g. select={{'{extra[0]}': ...}})")
    if "status" in ds:
        st = ds["status"]
        da = da.where(st == 0)
    da = da.transpose(radius, angle)
    r = np.degrees(da[radius].values) if ds[radius].attrs.get("units") == "rad" else da[radius].values
    a = da[angle].values
    if ds[angle].attrs.get("units") != "rad":
        a = np.radians(a)
    Z = np.ma.masked_invalid(da.values * scale)
    own = ax is None
    if own:
        fig, ax = polar_axes()
    else:
        fig = ax.figure
    mesh = ax.pcolormesh(_edges(a), _edges(r), Z, cmap=cmap, shading="flat")
    ax.set_rlim(min(0.0, float(_edges(r)[0])), float(_edges(r)[-1]))
    units = unit_label or (_MAGNITUDE_UNITS[magnitude] if magnitude else ds[var].attrs.get("units", ""))
    cb = fig.colorbar(mesh, ax=ax, pad=0.1, shrink=0.85)
    cb.set_label(units)
    ax.set_xlabel(f"{angle} (polar angle)")
    r_units = "deg" if ds[radius].attrs.get("units") == "rad" else ds[radius].attrs.get("units", "")
    ax.set_ylabel(f"{radius} / {r_units}", labelpad=28)
    label = var + (f" |{magnitude}|" if magnitude else "") + (f" ({describe_selection(sel)})" if sel else "")
    ax.set_title(title or label, pad=16, fontsize=10)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        from ..outputs import save_figure

        save_figure(fig, path, dpi=110, bbox_inches="tight")
    if own and path is not None:
        plt.close(fig)
    return fig
