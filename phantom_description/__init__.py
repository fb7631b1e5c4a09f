"""Robot description of the PHANToM Premium 1.5: device data, D-H kinematics, inertias, URDF, loaders.

Stands alone (never imports phantom_pin). Constants in the style of robot_descriptions:

- ``PACKAGE_PATH``: the ROS description package folder (holds ``package.xml`` and ``urdf/``);
- ``URDF_PATH``: the generated URDF, ``PACKAGE_PATH / "urdf" / "phantom_premium_1_5.urdf"``;
- :func:`load_pinocchio` and :func:`load_yourdfpy` load it (frames: docs/conventions.md).
"""

__version__ = "0.1.0"

from .paths import PACKAGE_PATH, URDF_PATH  # noqa: E402
from .loaders import load_pinocchio, load_yourdfpy  # noqa: E402

__all__ = ["PACKAGE_PATH", "URDF_PATH", "load_pinocchio", "load_yourdfpy", "__version__"]
