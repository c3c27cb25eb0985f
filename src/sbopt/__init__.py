"""sbopt: shear-band configurations in granular biaxial tests, selected by minimal dissipation."""

import logging

from sbopt.scene import Box, Loading, Material, Scene, SceneError, Walls

__version__ = "0.1.0"

# a library logs to "sbopt" and leaves the handlers to the application (the CLI's -v shows them)
logging.getLogger("sbopt").addHandler(logging.NullHandler())

__all__ = ["Box", "Loading", "Material", "Scene", "SceneError", "Walls", "__version__"]
