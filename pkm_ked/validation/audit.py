"""Audit of published joint-reaction tables against equilibrium.

A table of joint reactions of a PKM at one pose under one load can be checked without any
stiffness: the platform must be in equilibrium under the reactions of the joints that hold
it and the applied load (6 equations), and each massless limb body must be in equilibrium
under the reactions of the joints at its two ends (the forces sum to zero, the moments about
the base-side joint's centre sum to zero, and no moment acts about a free axis of that
joint). :func:`audit_reactions` evaluates these equations for the geometry of a solved
:class:`~pkm_ked.model.pose.Pose` and returns each equation's residual with its unit.

Reading a table needs three conventions that papers often leave implicit; they are
arguments here and :func:`audit_readings` tries all of them:

* ``frame``: ``"limb"`` — the columns are components along the limb frame (u, v, w) of
  ``LimbState.R_base_limb`` (``signs`` flips u and/or w; v = w x u follows); ``"base"`` —
  components along the base frame (x, y, z).
* ``acting_on``: ``"limb"`` — the reaction the joint exerts on the limb body adjacent to it;
  ``"platform"`` — on the body on the other side of the joint (the platform for the closing
  S joint; for an intermediate joint such as R, the body towards the base, the carriage).
* the load: by default the robot's gravity acting on the platform mass and payloads at
  their centres of mass (:func:`platform_load`); any :class:`Load` may be given.

Conventions inside: a table row is converted to the force and moment exerted *on the limb
body* at the joint centre, base frame. Moments are about the joint centre. Columns that a
table does not have are taken as zero (a published R table has no moment about the free axis
u); the rows must name limbs of the robot (``1`` is read as ``limb1``).

Printed tables are rounded; each residual carries ``rounding_bound``, the largest residual the
rounding of the printed digits alone can produce (half a unit of the last printed digit of
each entry, through the equation's coefficients). An equation is violated when
``|residual| > tol + rounding_bound``.

Assumptions: quasi-static, massless limb bodies between the audited joints (the load is on
the platform), rigid-body geometry of the pose (reactions of a small-deflection linear model
act at the undeformed joint centres).
"""

from __future__ import annotations

import csv
import io
import itertools
import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np

from ..errors import ModelError
from ..tolerances import tolerances

__all__ = [
    "ReactionTable",
    "Load",
    "EquationResidual",
    "AuditResult",
    "Reading",
    "ReadingsResult",
    "read_reaction_table",
    "table_from_reactions",
    "platform_load",
    "audit_reactions",
    "audit_readings",
    "determinate_reactions",
]

FRAMES = ("limb", "base")
ACTING_ON = ("limb", "platform")


# --------------------------------------------------------------------------- tables


@dataclass(frozen=True)
class ReactionTable:
    """Published (or computed) reactions of one joint in each limb.

    ``force`` (n, 3) N and ``moment`` (n, 3) N*m about the joint centre, in the columns'
    ``frame`` (``"limb"``: u, v, w; ``"base"``: x, y, z), exerted on ``acting_on``.
    ``given`` (n, 6) marks the entries the table prints (others are taken as 0);
    ``half_ulp`` (n, 6) is half a unit of the last printed digit of each entry (0 for
    computed tables). ``labels`` are the paper's column labels (6, None where absent).
    """

    joint: str
    limbs: tuple[str, ...]
    force: np.ndarray
    moment: np.ndarray
    frame: str = "limb"
    acting_on: str = "limb"
    given: np.ndarray | None = None
    half_ulp: np.ndarray | None = None
    labels: tuple = ()
    row_labels: tuple = ()
    source: str = ""
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        n = len(self.limbs)
        for name in ("force", "moment"):
            a = np.asarray(getattr(self, name), dtype=float).reshape(n, 3)
            object.__setattr__(self, name, a)
        if self.given is None:
            object.__setattr__(self, "given", np.ones((n, 6), dtype=bool))
        if self.half_ulp is None:
            object.__setattr__(self, "half_ulp", np.zeros((n, 6)))
        if self.frame not in FRAMES:
            raise ModelError(f"unknown reaction frame {self.frame!r}", path="frame",
                             expected=" or ".join(FRAMES), got=repr(self.frame))
        if self.acting_on not in ACTING_ON:
            raise ModelError(f"unknown reading of the reactions {self.acting_on!r}",
                             path="acting_on", expected=" or ".join(ACTING_ON),
                             got=repr(self.acting_on))

    @property
    def values(self) -> np.ndarray:
        """(n, 6): force then moment columns."""
        return np.hstack([self.force, self.moment])

    def with_values(self, values: np.ndarray) -> "ReactionTable":
        values = np.asarray(values, dtype=float).reshape(len(self.limbs), 6)
        return replace(self, force=values[:, :3], moment=values[:, 3:])

    def row(self, limb: str) -> int:
        return self.limbs.index(limb)


def _decimals_half_ulp(text: str) -> float:
    """Half a unit of the last printed digit of a number written as ``text``."""
    t = text.strip().lower()
    exp = 0
    if "e" in t:
        t, e = t.split("e", 1)
        exp = int(e)
    if "." in t:
        dec = len(t.split(".", 1)[1])
    else:
        dec = 0
    return 0.5 * 10.0 ** (exp - dec)


def _component_index(label: str) -> tuple[str, int] | None:
    """('force'|'moment', 0..2) from a column label such as f_Bix, tau_Ciy, fx, m_z."""
    lab = label.strip()
    low = lab.lower()
    kind = None
    if low.startswith(("tau", "m_", "moment", "t_")):
        kind = "moment"
    elif low.startswith(("f", "force")):
        kind = "force"
    if kind is None:
        return None
    last = low[-1]
    axes = {"x": 0, "y": 1, "z": 2, "u": 0, "v": 1, "w": 2}
    if last not in axes:
        return None
    return kind, axes[last]


def read_reaction_table(path: str | Path, *, limb_prefix: str = "limb", joint: str | None = None,
                        frame: str | None = None, acting_on: str | None = None) -> ReactionTable:
    """Read a reaction table CSV.

    Header comments (``# key: value``) give ``joint`` (the joint name in each limb, e.g. S),
    ``frame`` (limb | base) and ``acting_on`` (limb | platform); the keyword arguments
    override them. The first column names the limb (``1`` is read as ``limb1``); force
    columns start with ``f`` and moment columns with ``tau`` or ``m_``, and end with their
    axis letter (x/y/z or u/v/w: the position in the frame). Values are in N and N*m.
    """
    path = Path(path)
    text = path.read_text()
    meta: dict[str, str] = {}
    body_lines = []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("#"):
            content = s.lstrip("#").strip()
            if ":" in content:
                key, value = content.split(":", 1)
                key = key.strip().lower()
                if key in ("joint", "frame", "acting_on", "units") and key not in meta:
                    meta[key] = value.strip().split()[0] if value.strip() else ""
            continue
        if s:
            body_lines.append(line)
    rows = list(csv.reader(io.StringIO("\n".join(body_lines))))
    if not rows:
        raise ModelError("empty reaction table", file=str(path), expected="a header row and one row per limb")
    header = [h.strip() for h in rows[0]]
    cols: dict[int, tuple[str, int]] = {}
    for k, h in enumerate(header[1:], start=1):
        ci = _component_index(h)
        if ci is None:
            raise ModelError(f"cannot read the column {h!r}", file=str(path), path=f"column {k + 1}",
                             expected="f_<..><x|y|z> for forces, tau_<..><x|y|z> for moments",
                             got=repr(h))
        cols[k] = ci
    joint = joint or meta.get("joint")
    if not joint:
        raise ModelError("the reaction table does not say which joint it is", file=str(path),
                         expected="a header comment '# joint: S' (or the joint= argument)")
    frame = frame or meta.get("frame", "limb")
    acting_on = acting_on or meta.get("acting_on", "limb")
    limbs, values, given, half = [], [], [], []
    row_labels = []
    for r, row in enumerate(rows[1:], start=2):
        if not any(c.strip() for c in row):
            continue
        name = row[0].strip()
        row_labels.append(name)
        limbs.append(f"{limb_prefix}{name}" if name.isdigit() else name)
        v = np.zeros(6)
        g = np.zeros(6, dtype=bool)
        h = np.zeros(6)
        for k, cell in enumerate(row[1:], start=1):
            kind, i = cols[k]
            j = i if kind == "force" else 3 + i
            try:
                v[j] = float(cell)
            except ValueError:
                raise ModelError(f"not a number: {cell!r}", file=str(path), line=r,
                                 path=header[k], expected="a number (N or N*m)", got=repr(cell))
            g[j] = True
            h[j] = _decimals_half_ulp(cell)
        values.append(v)
        given.append(g)
        half.append(h)
    values = np.array(values)
    labels = [None] * 6
    for k, (kind, i) in cols.items():
        labels[i if kind == "force" else 3 + i] = header[k]
    # a printed "0" in a column whose other entries carry decimals is read with the
    # column's precision (the paper's zeros are rounded like their neighbours)
    half = np.array(half)
    gv = np.array(given)
    for j in range(6):
        if gv[:, j].any():
            col_min = np.min(np.where(gv[:, j] & (values[:, j] != 0), half[:, j], np.inf))
            if math.isfinite(col_min):
                zero = gv[:, j] & (values[:, j] == 0)
                half[zero, j] = np.minimum(half[zero, j], col_min)
    return ReactionTable(joint=joint, limbs=tuple(limbs), force=values[:, :3], moment=values[:, 3:],
                         frame=frame, acting_on=acting_on, given=gv, half_ulp=half,
                         labels=tuple(labels), row_labels=tuple(row_labels), source=str(path),
                         meta=meta)


def table_from_reactions(reactions: dict, pose, joint: str, *, frame: str = "limb",
                         acting_on: str = "limb", limbs: Sequence[str] | None = None,
                         closing: bool | None = None) -> ReactionTable:
    """A table from a solver's ``reactions`` (``{"limb1.S": Reaction}``: force and moment the
    joint's base-side body exerts on its platform-side body, base frame, at the joint centre).

    ``closing``: whether the joint is the limb's closing joint (then its platform-side body is
    the platform, and "on the limb" is the opposite of the solver's convention); by default
    true for a joint named S.
    """
    limbs = tuple(limbs or sorted({k.split(".", 1)[0] for k in reactions}))
    if closing is None:
        closing = joint.upper().startswith("S")
    vals = np.zeros((len(limbs), 6))
    for r, name in enumerate(limbs):
        rea = reactions[f"{name}.{joint}"]
        F = np.asarray(rea.force, dtype=float)
        M = np.asarray(rea.moment, dtype=float)
        # solver: on the platform-side body. For the closing joint that is the platform.
        on_limb = -1.0 if closing else 1.0
        sgn = on_limb if acting_on == "limb" else -on_limb
        R = pose.limb(name).R_base_limb if frame == "limb" else np.eye(3)
        vals[r, :3] = sgn * (R.T @ F)
        vals[r, 3:] = sgn * (R.T @ M)
    return ReactionTable(joint=joint, limbs=limbs, force=vals[:, :3], moment=vals[:, 3:],
                         frame=frame, acting_on=acting_on, source="solver")


# --------------------------------------------------------------------------- load


@dataclass(frozen=True)
class Load:
    """A load on the platform: ``force`` (N) and ``moment`` (N*m) about ``point``, base frame."""

    force: np.ndarray
    moment: np.ndarray
    point: np.ndarray
    description: str = ""

    def __post_init__(self):
        for name in ("force", "moment", "point"):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float).reshape(3))

    def moment_about(self, p: np.ndarray) -> np.ndarray:
        return self.moment + np.cross(self.point - np.asarray(p, dtype=float), self.force)

    def scaled(self, s: float) -> "Load":
        return replace(self, force=s * self.force, moment=s * self.moment,
                       description=f"{s:g} x ({self.description})")


def platform_load(robot, pose, *, gravity: bool = True, wrench=None, point=None,
                  center_of_mass=None, mass=None, g=None) -> Load:
    """The load on the platform at a pose: gravity on the platform mass and the payloads (at
    their centres of mass) plus an optional external ``wrench`` (Fx, Fy, Fz, Mx, My, Mz, base
    frame, at ``point``, base frame; default the platform reference point).

    ``center_of_mass`` (platform frame, m), ``mass`` (kg) and ``g`` (base frame, m/s^2)
    override the robot's platform values (the payloads are then ignored): the parameters a
    paper may leave out.
    """
    p_ref = np.asarray(pose.p_base_reference, dtype=float)
    R = np.asarray(pose.R_base_platform, dtype=float)
    p0 = np.asarray(pose.p_base_platform, dtype=float)
    F = np.zeros(3)
    M = np.zeros(3)
    parts = []
    if gravity:
        gvec = np.asarray(robot.gravity if g is None else g, dtype=float)
        bodies = []
        if mass is not None or center_of_mass is not None:
            m = robot.platform.mass if mass is None else float(mass)
            c = robot.platform.center_of_mass if center_of_mass is None else center_of_mass
            bodies.append(("platform", m, np.asarray(c, dtype=float)))
        else:
            bodies.append(("platform", robot.platform.mass, robot.platform.center_of_mass))
            for pl in robot.payloads:
                bodies.append((pl.name, pl.mass, pl.center_of_mass))
        for name, m, c in bodies:
            f = m * gvec
            pc = p0 + R @ np.asarray(c, dtype=float)
            F += f
            M += np.cross(pc - p_ref, f)
            parts.append(f"{name} {m:g} kg at {np.round(np.asarray(c, float), 6).tolist()} (platform frame)")
        parts = [f"gravity {gvec.tolist()} m/s^2 on " + ", ".join(parts)]
    if wrench is not None:
        w = np.asarray(wrench, dtype=float).reshape(6)
        pw = p_ref if point is None else np.asarray(point, dtype=float)
        F += w[:3]
        M += w[3:] + np.cross(pw - p_ref, w[:3])
        parts.append(f"wrench {w.tolist()} at {pw.tolist()}")
    return Load(force=F, moment=M, point=p_ref, description="; ".join(parts) or "no load")


# --------------------------------------------------------------------------- geometry


def _limb_geometry(pose, limb: str, joint: str):
    """The joint's centre, the limb frame and the closing joint's centre (base frame)."""
    ls = pose.limb(limb)
    js = pose.joint(f"{limb}.{joint}")
    return {
        "p": np.asarray(js.p_base, dtype=float),
        "R_limb": np.asarray(ls.R_base_limb, dtype=float),
        "p_closing": np.asarray(ls.joints[-1].p_base, dtype=float),
    }


def _reading_basis(R_limb: np.ndarray, frame: str, signs=(1, 1)) -> np.ndarray:
    if frame == "base":
        return np.eye(3)
    su, sw = signs
    u = su * R_limb[:, 0]
    w = sw * R_limb[:, 2]
    v = np.cross(w, u)
    return np.column_stack([u, v, w])


# --------------------------------------------------------------------------- audit


@dataclass(frozen=True)
class EquationResidual:
    """One equilibrium equation: ``residual`` (in ``unit``) of ``body``'s equation ``name``.

    ``rounding_bound``: the largest |residual| the printed rounding of the table can cause.
    ``terms``: the table entries it involves, with their coefficients (for evidence).
    """

    name: str
    body: str
    residual: float
    unit: str
    description: str
    rounding_bound: float = 0.0

    def violated(self, tol: float) -> bool:
        return abs(self.residual) > tol + self.rounding_bound

    def as_dict(self) -> dict:
        return {"equation": self.name, "body": self.body, "residual": self.residual,
                "unit": self.unit, "description": self.description,
                "rounding_bound": self.rounding_bound}


@dataclass(frozen=True)
class AuditResult:
    equations: tuple[EquationResidual, ...]
    tol: float
    reading: dict
    load: Load
    notes: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        return not any(e.violated(self.tol) for e in self.equations)

    @property
    def violated(self) -> tuple[EquationResidual, ...]:
        return tuple(e for e in self.equations if e.violated(self.tol))

    def __getitem__(self, name: str) -> EquationResidual:
        for e in self.equations:
            if e.name == name:
                return e
        raise KeyError(f"no equation {name!r}; equations: {[e.name for e in self.equations]}")

    def max_residual(self, unit: str | None = None) -> float:
        vals = [abs(e.residual) for e in self.equations if unit is None or e.unit == unit]
        return max(vals) if vals else 0.0

    def format(self) -> str:
        lines = ["reading: " + ", ".join(f"{k}={v}" for k, v in self.reading.items()),
                 f"load: {self.load.description}",
                 f"{'equation':<26} {'residual':>14} {'unit':<5} {'rounding':>10}  status"]
        for e in self.equations:
            status = "VIOLATED" if e.violated(self.tol) else "ok"
            lines.append(f"{e.name:<26} {e.residual:>14.6g} {e.unit:<5} {e.rounding_bound:>10.3g}  {status}")
        lines.append(f"tolerance {self.tol:g} (N or N*m) + rounding bound: "
                     + ("all equations hold" if self.passed else f"{len(self.violated)} violated"))
        lines.extend(f"note: {n}" for n in self.notes)
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"reading": self.reading, "load": self.load.description, "tol": self.tol,
                "passed": self.passed, "equations": [e.as_dict() for e in self.equations],
                "notes": list(self.notes)}


def _as_tables(table) -> list[ReactionTable]:
    if isinstance(table, ReactionTable):
        return [table]
    if isinstance(table, (str, Path)):
        return [read_reaction_table(table)]
    out = []
    for t in table:
        out.extend(_as_tables(t))
    return out


def _on_limb_base(table: ReactionTable, values: np.ndarray, r: int, basis: np.ndarray):
    """Row r of ``values`` (n, 6) as force and moment on the limb body, base frame."""
    sgn = 1.0 if table.acting_on == "limb" else -1.0
    return sgn * (basis @ values[r, :3]), sgn * (basis @ values[r, 3:])


def _equations(robot, pose, tables: list[ReactionTable], load: Load, signs, values_list):
    """Residuals (list of (name, body, unit, description, value)) for tables with values."""
    s_tab = next((t for t in tables if _is_closing(robot, pose, t)), None)
    r_tabs = [t for t in tables if t is not s_tab]
    r_tab = r_tabs[0] if r_tabs else None
    vals = {id(t): v for t, v in zip(tables, values_list)}
    limbs = list(s_tab.limbs if s_tab is not None else r_tab.limbs)
    p_ref = np.asarray(pose.p_base_reference, dtype=float)
    geo = {}
    out = []
    F_sum = np.zeros(3)
    M_sum = np.zeros(3)
    for name in limbs:
        if s_tab is not None:
            g = _limb_geometry(pose, name, s_tab.joint)
            basis = _reading_basis(g["R_limb"], s_tab.frame, signs)
            FS_limb, _ = _on_limb_base(s_tab, vals[id(s_tab)], s_tab.row(name), basis)
            pS = g["p"]
        gr = None
        if r_tab is not None:
            gr = _limb_geometry(pose, name, r_tab.joint)
            basis_r = _reading_basis(gr["R_limb"], r_tab.frame, signs)
            FR_limb, MR_limb = _on_limb_base(r_tab, vals[id(r_tab)], r_tab.row(name), basis_r)
            if s_tab is None:
                FS_limb = -FR_limb  # massless limb
                pS = gr["p_closing"]
        geo[name] = (pS, FS_limb, gr)
        F_sum += -FS_limb
        M_sum += np.cross(pS - p_ref, -FS_limb)
    rF = F_sum + load.force
    rM = M_sum + load.moment_about(p_ref)
    src = "S forces" if s_tab is not None else f"forces of {r_tab.joint} (= S forces, massless limbs)"
    for k, ax in enumerate("xyz"):
        out.append((f"platform.F_{ax}", "platform", "N",
                    f"sum of the {src} on the platform + load, along base {ax}", rF[k]))
    for k, ax in enumerate("xyz"):
        out.append((f"platform.M_{ax}", "platform", "N*m",
                    f"moments about the reference point of the {src} on the platform + load, about base {ax}", rM[k]))
    for name in limbs:
        pS, FS_limb, gr = geo[name]
        if gr is None:
            g = _limb_geometry(pose, name, s_tab.joint)
            # only the free axes of the base-side joint of the limb body are known to carry no
            # moment; without an R table, check the S force's moment about them
            R_limb = g["R_limb"]
            r_free = _free_axes_of_base_joint(robot, pose, name, R_limb)
            for label, axis, p_axis in r_free:
                m = float(np.dot(np.cross(pS - p_axis, FS_limb), axis))
                out.append((f"{name}.M_{label}", name, "N*m",
                            f"moment of the S force on the limb about the free axis {label} of the joint at "
                            f"the limb body's base end (must vanish)", m))
            continue
        R_limb = gr["R_limb"]
        pR = gr["p"]
        FR_limb, MR_limb = _on_limb_base(r_tab, vals[id(r_tab)], r_tab.row(name),
                                         _reading_basis(R_limb, r_tab.frame, signs))
        if s_tab is not None:
            rf = R_limb.T @ (FS_limb + FR_limb)
            for k, ax in enumerate("uvw"):
                out.append((f"{name}.F_{ax}", name, "N",
                            f"S force + {r_tab.joint} force on the limb body, along {ax}", rf[k]))
        rm = R_limb.T @ (MR_limb + np.cross(pS - pR, FS_limb))
        for k, ax in enumerate("uvw"):
            out.append((f"{name}.M_{ax}", name, "N*m",
                        f"{r_tab.joint} moment + moment of the S force about the {r_tab.joint} centre, on the "
                        f"limb body, about {ax}", rm[k]))
    return out


def _free_axes_of_base_joint(robot, pose, limb, R_limb):
    """(label, axis, point) of the free rotation axes of the joints at the base end of the
    closing joint's link (an R: its axis u)."""
    out = []
    if robot is not None:
        lm = robot.limb(limb)
        # the joint before the last link
        j = lm.joints[-2]
        js = pose.joint(j.key)
        R_sp = np.asarray(js.R_base_spring_rot, dtype=float)  # the rotations' frame
        for k, status in enumerate(j.springs.status[3:]):
            if status == "free":
                axis = R_sp[:, k]
                comps = R_limb.T @ axis
                label = "uvw"[int(np.argmax(np.abs(comps)))] if np.max(np.abs(comps)) > 1 - 1e-9 else f"axis{k}"
                out.append((label, axis, np.asarray(js.p_base, dtype=float)))
        return out
    ls = pose.limb(limb)
    js = ls.joints[-2]
    return [("u", R_limb[:, 0], np.asarray(js.p_base, dtype=float))]


def _is_closing(robot, pose, table: ReactionTable) -> bool:
    name = table.limbs[0]
    if robot is not None:
        return robot.limb(name).joints[-1].name == table.joint
    return pose.limb(name).joints[-1].key == f"{name}.{table.joint}"


def audit_reactions(robot, pose, table, frame: str | None = None, acting_on: str | None = None,
                    load: Load | None = None, *, signs=(1, 1), tol: float | None = None) -> AuditResult:
    """Check published joint reactions against equilibrium at ``pose``.

    ``table``: a :class:`ReactionTable`, a CSV path, or a list of them (the closing S joint's
    table and/or one intermediate joint's table, e.g. R). ``frame`` and ``acting_on`` override
    every table's reading; ``signs`` = (sign of u, sign of w) of the limb frame reading.
    ``load``: default :func:`platform_load` (the robot's gravity). ``robot`` may be None when
    ``load`` is given (the free axis of the limb's base-side joint is then taken as u).

    Equations: platform force and moment balance (6, base frame, moments about the platform
    reference point) from the S forces (or, with only an intermediate joint's table, from its
    forces: massless limbs); per limb, when an intermediate joint's table is given, the limb
    body's force balance (3, if both tables) and moment balance about that joint's centre (3,
    limb frame u, v, w); with only the S table, the S force's moment about the free axis of the
    limb's base-side joint (1 per limb). Residuals in N and N*m.
    """
    tables = _as_tables(table)
    if frame is not None or acting_on is not None:
        tables = [replace(t, frame=frame or t.frame, acting_on=acting_on or t.acting_on) for t in tables]
    if len(tables) > 2:
        raise ModelError("audit one or two tables at a time (the S joint's and one other joint's)",
                         expected="at most two reaction tables", got=f"{len(tables)}")
    if load is None:
        if robot is None:
            raise ModelError("audit_reactions needs the robot or an explicit load",
                             expected="robot or load=Load(...)")
        load = platform_load(robot, pose)
    tol = tolerances.audit_residual if tol is None else float(tol)
    base_vals = [t.values for t in tables]
    eqs0 = _equations(robot, pose, tables, load, signs, base_vals)
    # rounding bounds: residuals are affine in the entries, so unit perturbations give the
    # coefficients exactly
    bound = np.zeros(len(eqs0))
    for ti, t in enumerate(tables):
        for r in range(len(t.limbs)):
            for j in range(6):
                h = t.half_ulp[r, j]
                if h == 0.0 or not t.given[r, j]:
                    continue
                pert = [v.copy() for v in base_vals]
                pert[ti][r, j] += 1.0
                eqs1 = _equations(robot, pose, tables, load, signs, pert)
                coef = np.array([e1[4] - e0[4] for e0, e1 in zip(eqs0, eqs1)])
                bound += np.abs(coef) * h
    equations = tuple(EquationResidual(name=n, body=b, residual=float(v), unit=u, description=d,
                                       rounding_bound=float(bd))
                      for (n, b, u, d, v), bd in zip(eqs0, bound))
    notes = []
    for t in tables:
        missing = [lab for lab, g in zip(("f_x", "f_y", "f_z", "tau_x", "tau_y", "tau_z"), t.given.all(axis=0)) if not g]
        if missing and t.labels:
            notes.append(f"table {t.joint}: columns not printed, taken as 0: {', '.join(missing)}")
    reading = {"tables": ", ".join(t.joint for t in tables), "frame": tables[0].frame,
               "acting_on": tables[0].acting_on,
               "signs(u,w)": f"{signs[0]:+d},{signs[1]:+d}" if tables[0].frame == "limb" else "n/a"}
    return AuditResult(equations=equations, tol=tol, reading=reading, load=load, notes=tuple(notes))


# --------------------------------------------------------------------------- readings


@dataclass(frozen=True)
class Reading:
    """One reading of a table and its audit with the best centre of mass of the load."""

    frame: str
    acting_on: str
    signs: tuple[int, int]
    gravity_axis: str
    audit: AuditResult
    #: the CoM offset (base frame, from the stated one) minimizing the moment residual
    com_offset: np.ndarray
    max_force_residual: float
    max_moment_residual: float


@dataclass(frozen=True)
class ReadingsResult:
    readings: tuple[Reading, ...]

    @property
    def best(self) -> Reading:
        return min(self.readings, key=lambda r: (r.max_force_residual, r.max_moment_residual))

    @property
    def min_force_residual(self) -> float:
        return min(r.max_force_residual for r in self.readings)

    @property
    def min_moment_residual(self) -> float:
        return min(r.max_moment_residual for r in self.readings)

    def format(self) -> str:
        lines = [f"{'frame':<5} {'on':<8} {'u,w':<5} {'g':<3} {'max|F res| N':>13} {'max|M res| N*m':>15}"]
        for r in sorted(self.readings, key=lambda r: (r.max_force_residual, r.max_moment_residual)):
            sg = f"{r.signs[0]:+d}{r.signs[1]:+d}" if r.frame == "limb" else "n/a"
            lines.append(f"{r.frame:<5} {r.acting_on:<8} {sg:<5} {r.gravity_axis:<3} "
                         f"{r.max_force_residual:>13.4g} {r.max_moment_residual:>15.4g}")
        return "\n".join(lines)


def audit_readings(robot, pose, table, *, load: Load | None = None,
                   gravity_axes: Iterable[str] = ("+x", "-x", "+y", "-y", "+z", "-z"),
                   free_com: bool = True, tol: float | None = None) -> ReadingsResult:
    """Audit ``table`` under every reading: frame limb or base, reactions on the limb or on
    the other body, either sign of u and of w (limb frame), the load's magnitude along each of
    ``gravity_axes``, and (``free_com``) the centre of mass of the load anywhere: its offset
    enters only the platform moment equations, through offset x F, and is chosen to minimise
    them (closed form: only the moment residual's component along the load remains).

    ``load``: default the robot's gravity load; its force magnitude is kept, its direction
    replaced by each axis. Returns every reading with its largest force and moment residual.
    """
    tables = _as_tables(table)
    if load is None:
        load = platform_load(robot, pose)
    mag = float(np.linalg.norm(load.force))
    readings = []
    for frame in FRAMES:
        sign_sets = [(1, 1), (1, -1), (-1, 1), (-1, -1)] if frame == "limb" else [(1, 1)]
        for acting_on, signs, gax in itertools.product(ACTING_ON, sign_sets, gravity_axes):
            d = np.zeros(3)
            d["xyz".index(gax[1])] = 1.0 if gax[0] == "+" else -1.0
            F = mag * d
            ld = Load(force=F, moment=np.cross(load.point - load.point, F), point=load.point,
                      description=f"{mag:.6g} N along {gax} at the reference point")
            res = audit_reactions(robot, pose, tables, frame=frame, acting_on=acting_on, load=ld,
                                  signs=signs, tol=tol)
            offset = np.zeros(3)
            if free_com and mag > 0:
                rM = np.array([res[f"platform.M_{a}"].residual for a in "xyz"])
                offset = np.cross(rM, F) / mag**2
                ld = Load(force=F, moment=np.cross(offset, F), point=load.point,
                          description=f"{mag:.6g} N along {gax} at reference point + {np.round(offset, 6).tolist()} m")
                res = audit_reactions(robot, pose, tables, frame=frame, acting_on=acting_on, load=ld,
                                      signs=signs, tol=tol)
            readings.append(Reading(frame=frame, acting_on=acting_on, signs=signs, gravity_axis=gax,
                                    audit=res, com_offset=offset,
                                    max_force_residual=res.max_residual("N"),
                                    max_moment_residual=res.max_residual("N*m")))
    return ReadingsResult(readings=tuple(readings))


# --------------------------------------------------------------------------- rigid solution


def determinate_reactions(robot, pose, load: Load | None = None, *, joint: str | None = None) -> dict:
    """The statically determinate rigid-body reactions of a 3-PRS-like machine.

    Each limb's closing S joint transmits a force with no component along v = w x u (the free
    axis u of the limb's base-side joint forbids the moment l f_v), so each limb contributes
    two unknowns (along u and w of the limb frame); with three limbs the six platform
    equations determine them. Returns ``{limb: force on the platform at S, base frame}``.
    Independent of every stiffness: the reactions of any linear elastic model with these
    freedoms must equal these.
    """
    if load is None:
        load = platform_load(robot, pose)
    p_ref = np.asarray(pose.p_base_reference, dtype=float)
    limbs = [l.name for l in (robot.limbs if robot is not None else pose.limbs)]
    cols = []
    for name in limbs:
        ls = pose.limb(name)
        R = np.asarray(ls.R_base_limb, dtype=float)
        pS = np.asarray(ls.joints[-1].p_base, dtype=float)
        for d in (R[:, 0], R[:, 2]):
            cols.append(np.r_[d, np.cross(pS - p_ref, d)])
    A = np.column_stack(cols)
    if A.shape != (6, 6):
        raise ModelError("determinate_reactions needs exactly three limbs with a closing S joint",
                         expected="3 limbs", got=f"{len(limbs)}")
    b = -np.r_[load.force, load.moment_about(p_ref)]
    x = np.linalg.solve(A, b)
    out = {}
    for i, name in enumerate(limbs):
        R = np.asarray(pose.limb(name).R_base_limb, dtype=float)
        out[name] = x[2 * i] * R[:, 0] + x[2 * i + 1] * R[:, 2]
    return out
