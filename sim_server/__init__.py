"""udoftt simulation server: the dynamics library (pure) and its drivers."""
from sim_server.version import __version__

__all__ = ["__version__"]
