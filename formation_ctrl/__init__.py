"""formation_ctrl: a testbed for the formation tracking controller of Do (IEEE TCST 2008).

[Do2008] K. D. Do, "Formation Tracking Control of Unicycle-Type Mobile Robots With
Limited Sensing Ranges", IEEE Trans. Control Systems Technology 16(3), 2008.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("formation-ctrl")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
