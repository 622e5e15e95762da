"""The grids and durations of a report's analyses (:class:`ReportSettings`)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ReportSettings:
    """Grids and durations of the analyses in a report.

    Attributes
    ----------
    speed_range : (float, float)
        Speeds searched for crossings (rad/s).
    locus_speeds : (float, float, int)
        Root locus: lowest and highest speed (rad/s), number of speeds (geometric).
    map_speeds : (float, float, int)
        Stability map: speeds (rad/s), geometric.
    map_mu : (float, float, int)
        Stability map: friction coefficients, linear.
    boundary_points : int
        Values per boundary curve.
    duration : float
        Simulated time of each time response (s).
    operating_points : (float, float)
        The two simulated speeds as multiples of the critical speed (below, above).
    """

    speed_range: tuple[float, float] = (0.01, 1e4)
    locus_speeds: tuple[float, float, int] = (0.5, 50.0, 300)
    map_speeds: tuple[float, float, int] = (1.0, 30.0, 240)
    map_mu: tuple[float, float, int] = (0.05, 0.8, 151)
    boundary_points: int = 31
    duration: float = 0.2
    operating_points: tuple[float, float] = (0.5, 2.0)

    def __post_init__(self):
        if not 0 < self.speed_range[0] < self.speed_range[1]:
            raise ValueError(f"speed_range must be 0 < lo < hi, got {self.speed_range}")
        if self.duration <= 0:
            raise ValueError(f"duration must be > 0 s, got {self.duration}")
        if self.boundary_points < 2:
            raise ValueError(f"boundary_points must be >= 2, got {self.boundary_points}")

    @classmethod
    def quick(cls) -> ReportSettings:
        """Coarser grids and shorter simulations (tests, previews)."""
        return cls(locus_speeds=(0.5, 50.0, 120), map_speeds=(1.0, 30.0, 100),
                   map_mu=(0.05, 0.8, 61), boundary_points=11, duration=0.05)
