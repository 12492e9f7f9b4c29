"""hitl_formation: distance-based formation control of robot arms led by a
human through haptic feedback, from Python (bindings of the Rust library
of the same name).

Arrays are numpy float64 in SI units (m, rad, s, N, N·m); the shapes and
conventions are in the repository's docs/design.md, section "The Python
package". Every refusal of the library raises ``hitl_formation.Error``, a
``ValueError`` whose message names the parameter, its value and the limit.
"""

from ._native import (
    Arm,
    Error,
    Formation,
    Framework,
    GradientLaw,
    Graph,
    Hitl,
    HitlState,
    Impedance,
    ImpedanceState,
    LawState,
    ModifiedLaw,
    __version__,
    run_paper,
)

#: The keys of the table ``run_paper`` returns, in the order of the
#: README's two tables (m, N, dimensionless fractions; ``faults`` a count).
TABLE_KEYS = (
    "first_rms",
    "first_peak",
    "later_rms",
    "later_peak",
    "shape_first_rms",
    "distance_peak",
    "force_rms",
    "force_peak",
    "whole_rms",
    "periodic_rms",
    "shape_whole_rms",
    "peak_distance_error_per_edge",
    "rate_limited_fraction",
    "hand_deviation_rms",
    "hand_deviation_peak",
    "leader_speed_ratio",
    "final_force",
    "faults",
)

__all__ = [
    "Arm",
    "Error",
    "Formation",
    "Framework",
    "GradientLaw",
    "Graph",
    "Hitl",
    "HitlState",
    "Impedance",
    "ImpedanceState",
    "LawState",
    "ModifiedLaw",
    "TABLE_KEYS",
    "__version__",
    "run_paper",
]
