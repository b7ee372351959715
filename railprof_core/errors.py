"""The one error hierarchy of railprof.

Every message says what was wrong and, where it helps, what to do about it. The CLI prints
``str(error)`` without a traceback; ROS services return it in ``message``.
"""


class RailprofError(Exception):
    """Root of all errors railprof raises on purpose."""


class ProfileError(RailprofError):
    """A profile is missing, malformed, in the wrong units or geometrically unusable."""


class ProfileFormatError(ProfileError):
    """A profile file could not be parsed (unknown format, bad header, text in numbers, ...)."""


class ContactError(RailprofError):
    """The contact problem has no valid solution for the given inputs."""


class ParameterError(RailprofError):
    """A parameter is outside its valid range."""


class OptimisationError(RailprofError):
    """A profile optimisation is ill-posed, infeasible or produced an unusable design."""


class DynamicsError(RailprofError):
    """A vehicle–track simulation cannot be set up or has left its valid range (e.g. derailed)."""


class BudgetError(ParameterError):
    """A job asks for more work or memory than its cap (:mod:`railprof_core.budget`) allows."""


class ExecutionError(RailprofError):
    """The execution engine (a Dask cluster) cannot be reached."""
