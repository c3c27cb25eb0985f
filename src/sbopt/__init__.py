"""sbopt: shear-band configurations in granular biaxial tests, selected by minimal dissipation."""

from sbopt.scene import Box, Loading, Material, Scene, SceneError, Walls

__version__ = "0.1.0"

__all__ = ["Box", "Loading", "Material", "Scene", "SceneError", "Walls", "__version__"]
