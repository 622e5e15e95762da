"""What ``brakectl/__init__.py`` exports, for IDEs and type checkers.

The package loads its public names on first use (a module ``__getattr__`` reading the
``_PUBLIC`` table), which no static tool can follow; this stub re-exports each name from the
module that defines it, so that completion, go-to-definition and the checkers see the real
signatures and classes. The rooms (``brakectl.plot``, ...) are listed too: ``__getattr__``
loads them on first use as well. ``tests/test_public_names.py`` checks that the stub lists
exactly the table's names, each from its module and of the kind (class, function, constant)
it has when imported.
"""

from brakectl import cli as cli
from brakectl import design as design
from brakectl import dynamics as dynamics
from brakectl import feedback as feedback
from brakectl import models as models
from brakectl import nonlinear as nonlinear
from brakectl import plot as plot
from brakectl import progress as progress
from brakectl import report as report
from brakectl import results as results
from brakectl import stability as stability
from brakectl import studies as studies
from brakectl.design.optimize import Design as Design
from brakectl.design.optimize import optimize as optimize
from brakectl.design.sensitivity import CrossingSensitivity as CrossingSensitivity
from brakectl.design.sensitivity import Sensitivity as Sensitivity
from brakectl.design.sensitivity import sensitivity as sensitivity
from brakectl.design.worst_case import WorstCase as WorstCase
from brakectl.design.worst_case import worst_case as worst_case
from brakectl.dynamics.coupled_floquet import PeriodicOrbit as PeriodicOrbit
from brakectl.dynamics.coupled_floquet import periodic_orbit as periodic_orbit
from brakectl.dynamics.floquet import floquet as floquet
from brakectl.dynamics.floquet_chart import FloquetChart as FloquetChart
from brakectl.dynamics.floquet_chart import Tongue as Tongue
from brakectl.dynamics.floquet_chart import floquet_chart as floquet_chart
from brakectl.dynamics.floquet_spectrum import FloquetResult as FloquetResult
from brakectl.dynamics.model_response import ModelResponse as ModelResponse
from brakectl.dynamics.periodic import PeriodicSystem as PeriodicSystem
from brakectl.dynamics.simulation import SimulationError as SimulationError
from brakectl.dynamics.simulation import SimulationResult as SimulationResult
from brakectl.dynamics.simulation import Spectrum as Spectrum
from brakectl.dynamics.simulation import simulate as simulate
from brakectl.feedback.closed_loop import ClosedLoop as ClosedLoop
from brakectl.feedback.closed_loop import Controller as Controller
from brakectl.feedback.closed_loop import closed_loop as closed_loop
from brakectl.feedback.controller_file import load_controller as load_controller
from brakectl.feedback.performance import LoopPerformance as LoopPerformance
from brakectl.feedback.performance import loop_performance as loop_performance
from brakectl.feedback.response import TimeResponse as TimeResponse
from brakectl.feedback.response import time_response as time_response
from brakectl.feedback.simulation import ClosedLoopResponse as ClosedLoopResponse
from brakectl.feedback.simulation import simulate_closed_loop as simulate_closed_loop
from brakectl.feedback.smallest_gain import SmallestGain as SmallestGain
from brakectl.feedback.smallest_gain import smallest_velocity_gain as smallest_velocity_gain
from brakectl.feedback.state_space import state_space as state_space
from brakectl.models.brake import brake_family as brake_family
from brakectl.models.brake import brake_matrices as brake_matrices
from brakectl.models.brake import brake_system as brake_system
from brakectl.models.brake import contact_direction as contact_direction
from brakectl.models.contract import NonlinearModel as NonlinearModel
from brakectl.models.contract import as_family as as_family
from brakectl.models.coupled import CoupledMatrices as CoupledMatrices
from brakectl.models.coupled import coupled_matrices as coupled_matrices
from brakectl.models.coupled import linear_matrices as linear_matrices
from brakectl.models.coupled import mesh_vector as mesh_vector
from brakectl.models.coupled import static_equilibrium as static_equilibrium
from brakectl.models.coupled_system import coupled_state_space as coupled_state_space
from brakectl.models.coupled_system import coupled_subsystems as coupled_subsystems
from brakectl.models.coupled_system import coupled_system as coupled_system
from brakectl.models.cubic import CubicSpring as CubicSpring
from brakectl.models.cubic import NonlinearFamily as NonlinearFamily
from brakectl.models.family import SpeedFamily as SpeedFamily
from brakectl.models.hidden_brakes import hidden_brakes as hidden_brakes
from brakectl.models.mesh_stiffness import MeshStiffness as MeshStiffness
from brakectl.models.mesh_stiffness import mesh_stiffness as mesh_stiffness
from brakectl.models.model_file import load_model as load_model
from brakectl.models.paramfile import load_params as load_params
from brakectl.models.paramfile import parse_angle as parse_angle
from brakectl.models.paramfile import save_params as save_params
from brakectl.models.params import BrakeParams as BrakeParams
from brakectl.models.params import GearParams as GearParams
from brakectl.models.params import InitialParams as InitialParams
from brakectl.models.params import LoadParams as LoadParams
from brakectl.models.params import Params as Params
from brakectl.models.params import preset as preset
from brakectl.models.state_family import StateFamily as StateFamily
from brakectl.nonlinear.limit_cycles import CycleBranch as CycleBranch
from brakectl.nonlinear.limit_cycles import Fold as Fold
from brakectl.nonlinear.limit_cycles import LimitCycles as LimitCycles
from brakectl.nonlinear.limit_cycles import limit_cycles as limit_cycles
from brakectl.nonlinear.lyapunov import Hopf as Hopf
from brakectl.nonlinear.lyapunov import hopf_points as hopf_points
from brakectl.report.build import build_report as build_report
from brakectl.report.settings import ReportSettings as ReportSettings
from brakectl.stability.boundary import StabilityBoundary as StabilityBoundary
from brakectl.stability.boundary import stability_boundary as stability_boundary
from brakectl.stability.certification import CertificationError as CertificationError
from brakectl.stability.chart import ChartCurve as ChartCurve
from brakectl.stability.chart import ChartRegion as ChartRegion
from brakectl.stability.chart import StabilityChart as StabilityChart
from brakectl.stability.chart import stability_chart as stability_chart
from brakectl.stability.critical_speed import CriticalSpeeds as CriticalSpeeds
from brakectl.stability.critical_speed import critical_speeds as critical_speeds
from brakectl.stability.critical_values import CriticalValues as CriticalValues
from brakectl.stability.critical_values import critical_values as critical_values
from brakectl.stability.crossing_record import Crossing as Crossing
from brakectl.stability.poles.mac import MacTable as MacTable
from brakectl.stability.poles.mac import mac as mac
from brakectl.stability.poles.modal import ModalTable as ModalTable
from brakectl.stability.poles.modal import ModalTableRow as ModalTableRow
from brakectl.stability.poles.modal import modal_table as modal_table
from brakectl.stability.poles.modes import ModeAtSpeed as ModeAtSpeed
from brakectl.stability.poles.modes import Modes as Modes
from brakectl.stability.poles.modes import modes as modes
from brakectl.stability.poles.pole_map import PoleMap as PoleMap
from brakectl.stability.poles.pole_map import pole_map as pole_map
from brakectl.stability.poles.pole_map import track_branches as track_branches
from brakectl.stability.poles.root_locus import contact_locus as contact_locus
from brakectl.stability.poles.root_locus import contact_loop as contact_loop
from brakectl.stability.stability_map import StabilityMap as StabilityMap
from brakectl.stability.stability_map import stability_map as stability_map
from brakectl.studies.scatter import Scatter as Scatter
from brakectl.studies.scatter import load_scatter as load_scatter
from brakectl.studies.study import study as study
from brakectl.studies.summary import Propensity as Propensity
from brakectl.studies.summary import RankCorrelation as RankCorrelation
from brakectl.studies.summary import propensity as propensity
from brakectl.studies.summary import rank_correlation as rank_correlation

__version__: str
__all__: list[str]
