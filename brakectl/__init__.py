"""brakectl: disc-brake squeal and its coupling with a helical gear drive, as control systems.

The public API is re-exported here; see the README for the vocabulary (speed, growth
rate, critical speed), ``docs/model.md`` for the equations and ``docs/architecture.md`` for
the map of the package. Names are loaded when first used (as numpy and xarray load their
submodules), so ``import brakectl`` costs no python-control, CasADi or matplotlib import.
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("brakectl")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

_PUBLIC = {
    "brakectl.models.params": ("BrakeParams", "GearParams", "InitialParams", "LoadParams",
                               "Params", "preset"),
    "brakectl.models.paramfile": ("load_params", "parse_angle", "save_params"),
    "brakectl.models.family": ("SpeedFamily",),
    "brakectl.models.model_file": ("load_model",),
    "brakectl.models.contact": ("LiftOffBrake",),
    "brakectl.models.cubic": ("CubicSpring", "NonlinearFamily"),
    "brakectl.models.contract": ("NonlinearModel", "as_family"),
    "brakectl.models.state_family": ("StateFamily",),
    "brakectl.models.hidden_brakes": ("hidden_brakes",),
    "brakectl.models.brake": ("brake_family", "brake_matrices", "brake_system",
                              "contact_direction"),
    "brakectl.models.coupled": ("CoupledMatrices", "coupled_matrices", "linear_matrices",
                                "mesh_vector", "static_equilibrium"),
    "brakectl.models.coupled_system": ("coupled_state_space", "coupled_subsystems",
                                       "coupled_system"),
    "brakectl.models.mesh_stiffness": ("MeshStiffness", "mesh_stiffness"),
    "brakectl.stability.certification": ("CertificationError",),
    "brakectl.stability.critical_speed": ("CriticalSpeeds", "critical_speeds"),
    "brakectl.stability.crossing_record": ("Crossing",),
    "brakectl.stability.critical_values": ("CriticalValues", "critical_values"),
    "brakectl.stability.boundary": ("StabilityBoundary", "stability_boundary"),
    "brakectl.stability.stability_map": ("StabilityMap", "stability_map"),
    "brakectl.stability.chart": ("ChartCurve", "ChartRegion", "StabilityChart", "stability_chart"),
    "brakectl.stability.poles.mac": ("MacTable", "mac"),
    "brakectl.stability.poles.pole_map": ("PoleMap", "pole_map", "track_branches"),
    "brakectl.stability.poles.root_locus": ("contact_locus", "contact_loop"),
    "brakectl.stability.poles.modal": ("ModalTable", "ModalTableRow", "modal_table"),
    "brakectl.stability.poles.modes": ("ModeAtSpeed", "Modes", "modes"),
    "brakectl.dynamics.simulation": ("simulate",),
    "brakectl.dynamics.simulation_result": ("SimulationError", "SimulationResult", "Spectrum"),
    "brakectl.design.sensitivity": ("CrossingSensitivity", "Sensitivity", "sensitivity"),
    "brakectl.design.worst_case": ("WorstCase", "worst_case"),
    "brakectl.design.optimize": ("Design", "optimize"),
    "brakectl.dynamics.model_response": ("ModelResponse",),
    "brakectl.dynamics.periodic": ("PeriodicSystem",),
    "brakectl.nonlinear.lyapunov": ("Hopf", "hopf_points"),
    "brakectl.nonlinear.limit_cycles": ("CycleBranch", "Fold", "LimitCycles", "limit_cycles"),
    "brakectl.dynamics.floquet": ("floquet",),
    "brakectl.dynamics.floquet_spectrum": ("FloquetResult",),
    "brakectl.dynamics.coupled_floquet": ("PeriodicOrbit", "periodic_orbit"),
    "brakectl.dynamics.floquet_chart": ("FloquetChart", "Tongue", "floquet_chart"),
    "brakectl.feedback.closed_loop": ("ClosedLoop", "Controller", "closed_loop"),
    "brakectl.feedback.controller_file": ("load_controller",),
    "brakectl.feedback.simulation": ("ClosedLoopResponse", "simulate_closed_loop"),
    "brakectl.feedback.performance": ("LoopPerformance", "loop_performance"),
    "brakectl.feedback.smallest_gain": ("SmallestGain", "smallest_velocity_gain"),
    "brakectl.feedback.state_space": ("state_space",),
    "brakectl.feedback.response": ("TimeResponse", "time_response"),
    "brakectl.report.build": ("build_report",),
    "brakectl.report.settings": ("ReportSettings",),
    "brakectl.studies.scatter": ("Scatter", "load_scatter"),
    "brakectl.studies.study": ("study",),
    "brakectl.studies.summary": ("Propensity", "RankCorrelation", "propensity",
                                 "rank_correlation"),
}
_WHERE = {name: module for module, names in _PUBLIC.items() for name in names}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None and not name.startswith("_"):
        # a room of the package, loaded on first use as numpy and scipy load theirs:
        # ``import brakectl; brakectl.plot.save(fig, "name")``
        try:
            return import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as err:
            if err.name != f"{__name__}.{name}":
                raise
    if module is None:
        raise AttributeError(f"module 'brakectl' has no attribute {name!r}")
    value = getattr(import_module(module), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
