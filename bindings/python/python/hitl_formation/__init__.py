"""hitl_formation: distance-based formation control of robot arms led by a
human through haptic feedback, from Python (bindings of the Rust library
of the same name).

Arrays are numpy float64 in SI units (m, rad, s, N, N·m); the conventions
are in the repository's docs/design.md, section "The Python package".
Every refusal of the library raises ``hitl_formation.Error``, a
``ValueError`` whose message names the parameter, its value and the limit.
"""

from ._native import *  # noqa: F401,F403
from ._native import __version__  # noqa: F401
