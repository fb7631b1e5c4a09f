"""Where the URDF, the MJCF and the ROS package folder are, found through importlib.resources (no path guessing).

An installed wheel carries them in ``phantom_description/share/`` (package.xml, urdf/, mjcf/). A source checkout
(editable install, or the repository on sys.path) has them at the repository root, one folder above the
package; that is the only other place looked at, and a missing URDF is an error naming both.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["PACKAGE_PATH", "URDF_PATH", "URDF_NAME", "MJCF_PATH", "MJCF_NAME", "SCENE_PATH", "GIMBAL_URDF_NAME",
           "GIMBAL_URDF_PATH", "GIMBAL_MJCF_NAME", "GIMBAL_MJCF_PATH", "GIMBAL_SCENE_NAME", "GIMBAL_SCENE_PATH",
           "find_package_path"]

#: File names of the arm's URDF and MJCF.
URDF_NAME = "phantom_premium_1_5.urdf"
MJCF_NAME = "phantom_premium_1_5.xml"
#: The gimbal variant (the arm with its passive stylus gimbal: phantom_description.gimbal), beside the arm's files.
GIMBAL_URDF_NAME = "phantom_premium_1_5_gimbal.urdf"
GIMBAL_MJCF_NAME = "phantom_premium_1_5_gimbal.xml"
GIMBAL_SCENE_NAME = "scene_gimbal.xml"


def find_package_path() -> Path:
    """Folder holding package.xml and urdf/: the wheel's share/ folder, else the source checkout's root."""
    pkg = Path(str(resources.files("phantom_description")))
    for candidate in (pkg / "share", pkg.parent):
        if (candidate / "package.xml").is_file() and (candidate / "urdf").is_dir():
            return candidate
    return pkg / "share"


#: The ROS package folder (package.xml, urdf/, mjcf/): :func:`find_package_path` at import.
PACKAGE_PATH: Path = find_package_path()
#: The committed URDF of the arm (phantom-description generate writes it).
URDF_PATH: Path = PACKAGE_PATH / "urdf" / URDF_NAME
#: The native MJCF (the arm alone) and its scene (floor, stand, light), in Menagerie's layout.
MJCF_PATH: Path = PACKAGE_PATH / "mjcf" / MJCF_NAME
#: The MJCF scene: the arm on its stand, with a floor and a light.
SCENE_PATH: Path = PACKAGE_PATH / "mjcf" / "scene.xml"
#: The gimbal variant's URDF, MJCF and scene (``phantom-description generate --gimbal``).
GIMBAL_URDF_PATH: Path = PACKAGE_PATH / "urdf" / GIMBAL_URDF_NAME
#: The gimbal variant's MJCF.
GIMBAL_MJCF_PATH: Path = PACKAGE_PATH / "mjcf" / GIMBAL_MJCF_NAME
#: The gimbal variant's MJCF scene.
GIMBAL_SCENE_PATH: Path = PACKAGE_PATH / "mjcf" / GIMBAL_SCENE_NAME
