"""The one exception base of the library, and its children."""


class FormationCtrlError(Exception):
    """Base of every error formation_ctrl raises on purpose.

    The CLI prints ``str(error)`` as one line and exits with ``exit_code``.
    """

    exit_code = 2


class ConfigError(FormationCtrlError):
    """Bad user input: a scenario, a model path, a URDF, a recording."""


class ModelError(ConfigError):
    """A robot model that cannot be built or does not have the expected structure."""
