"""Revolute joints with clearance: contact laws, bearings, integration, the slider-crank benchmark.

Modules (one concept each): :mod:`.geometry` (penetration from eccentricity and axial offset),
:mod:`.stiffness` (pin-in-hole K), :mod:`.normal` (Lankarani–Nikravesh, Hunt–Crossley, Flores
normal laws), :mod:`.friction` (regularized Coulomb), :mod:`.bearing` (one bearing's data and
force), :mod:`.integrate` (implicit trapezoidal + Newton with onset location, explicit DOP853
with events, run statistics), :mod:`.ked_model` and :mod:`.ked` (the robot's KED with its
bearings' clearance: ``pk.simulate(..., clearance=...)``), :mod:`.slider_crank` and
:mod:`.mechanism_file` (the benchmark), :mod:`.robot_bearings` (the bearings a robot file
declares), :mod:`.sampling` and :mod:`.monte_carlo` (Eq. (28)
sampling, seeded per sample; local or dask execution; xarray results), :mod:`.robot_monte_carlo`
(``pk.monte_carlo``: the robot's KED runs with sampled clearances).
"""

from .bearing import Bearing, ContactState
from .friction import FRICTION_LAWS, friction_coefficient, friction_force
from .geometry import axial_penetration, radial_penetration, tangent
from .integrate import RunStats, Trajectory, integrate
from .ked import (ClearanceOptions, KedContactProblem, bearing_names, problem_at,
                  resolve_clearance, simulate_clearance)
from .mechanism_file import load_slider_crank
from .robot_bearings import RobotBearing, robot_bearings
from .monte_carlo import SliderCrankTask, assemble, monte_carlo_samples, run_samples
from .robot_monte_carlo import RobotTask  # its monte_carlo is pk.monte_carlo (not here: the name
# would hide the module .monte_carlo)
from .sampling import (sample_bearings, sample_clearance, sample_rng, sample_robot_clearances,
                       sample_truncated_normal, stochastic_bearings)
from .normal import LAWS, check_law, hunt_crossley_equivalent, hysteresis_factor, normal_force
from .slider_crank import SliderCrank, ideal_slider_acceleration, simulate, window_stats
from .stiffness import material_parameter, pin_in_hole_stiffness

__all__ = [
    "Bearing", "ContactState", "FRICTION_LAWS", "friction_coefficient", "friction_force",
    "axial_penetration", "radial_penetration", "tangent", "RunStats", "Trajectory", "integrate",
    "load_slider_crank", "LAWS", "check_law", "hunt_crossley_equivalent", "hysteresis_factor",
    "normal_force", "SliderCrank", "ideal_slider_acceleration", "simulate", "window_stats",
    "material_parameter", "pin_in_hole_stiffness", "RobotBearing", "robot_bearings",
    "SliderCrankTask", "assemble", "monte_carlo_samples", "run_samples", "sample_clearance",
    "sample_rng", "sample_truncated_normal", "sample_bearings", "sample_robot_clearances",
    "stochastic_bearings", "ClearanceOptions", "KedContactProblem", "bearing_names", "problem_at", "resolve_clearance", "simulate_clearance",
    "RobotTask",
]
