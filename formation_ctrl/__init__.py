"""formation_ctrl: a testbed for the formation tracking controller of Do (IEEE TCST 2008).

[Do2008] K. D. Do, "Formation Tracking Control of Unicycle-Type Mobile Robots With
Limited Sensing Ranges", IEEE Trans. Control Systems Technology 16(3), 2008.
"""

__all__ = ["__version__"]


def __getattr__(name: str) -> str:
    """``__version__``, read from the installed package's metadata when first asked for:
    importing ``importlib.metadata`` takes ≈ 0.14 s, and until ``formation-ctrl``'s
    ``main()`` runs a signal gets Python's default handling (docs/security.md)."""
    if name != "__version__":
        raise AttributeError(f"module 'formation_ctrl' has no attribute {name!r}")
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("formation-ctrl")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "0.0.0+unknown"
