"""brakectl: disc-brake squeal and its coupling with a helical gear drive, as control systems.

The public API is re-exported here; see the README for the vocabulary (speed, growth
rate, critical speed) and ``docs/model.md`` for the equations.
"""

from importlib.metadata import PackageNotFoundError, version

from brakectl.boundary import StabilityBoundary, stability_boundary
from brakectl.brake import brake_family, brake_matrices, brake_system, contact_direction
from brakectl.coupled import (
    CoupledMatrices,
    coupled_matrices,
    linear_matrices,
    mesh_vector,
    static_equilibrium,
)
from brakectl.coupled_system import coupled_subsystems, coupled_system
from brakectl.critical_speed import CertificationError, CriticalSpeeds, Crossing, critical_speeds
from brakectl.family import SpeedFamily
from brakectl.mesh_stiffness import MeshStiffness, mesh_stiffness
from brakectl.modal import ModalTable, modal_table
from brakectl.paramfile import load_params, parse_angle, save_params
from brakectl.params import BrakeParams, GearParams, InitialParams, LoadParams, Params, preset
from brakectl.pole_map import PoleMap, pole_map, track_branches
from brakectl.report import ReportSettings, build_report
from brakectl.root_locus import contact_locus, contact_loop
from brakectl.simulate import SimulationError, SimulationResult, Spectrum, simulate
from brakectl.stability_map import StabilityMap, stability_map

try:
    __version__ = version("brakectl")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

__all__ = [
    "CertificationError",
    "CoupledMatrices",
    "CriticalSpeeds",
    "Crossing",
    "GearParams",
    "InitialParams",
    "LoadParams",
    "MeshStiffness",
    "ModalTable",
    "coupled_matrices",
    "linear_matrices",
    "mesh_stiffness",
    "mesh_vector",
    "modal_table",
    "static_equilibrium",
    "coupled_subsystems",
    "coupled_system",
    "SimulationError",
    "SimulationResult",
    "Spectrum",
    "simulate",
    "BrakeParams",
    "Params",
    "PoleMap",
    "ReportSettings",
    "SpeedFamily",
    "StabilityBoundary",
    "StabilityMap",
    "brake_family",
    "brake_matrices",
    "brake_system",
    "build_report",
    "contact_direction",
    "contact_locus",
    "contact_loop",
    "critical_speeds",
    "load_params",
    "parse_angle",
    "pole_map",
    "preset",
    "save_params",
    "stability_boundary",
    "stability_map",
    "track_branches",
]
