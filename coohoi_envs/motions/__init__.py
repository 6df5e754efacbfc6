"""Reference motions (SPEC §7): clip format, importers, library, procedural generator."""

from .clip import MotionClip
from .importers import fix_height, import_amass, import_bvh, import_poselib
from .library import MotionLibrary, load_motion_set, place_states

BUNDLED_DIR = __import__("pathlib").Path(__file__).resolve().parents[2] / "motions"
DEFAULT_MOTION_SET = BUNDLED_DIR / "coohoi_mix.yaml"


def library_of(motion_set) -> MotionLibrary:
    """The library a ``CarryConfig.motion_set`` names: a loaded library as it is, a motion-set file
    loaded, ``None`` the bundled default set."""
    return motion_set if hasattr(motion_set, "sample_states") else MotionLibrary.from_file(motion_set or DEFAULT_MOTION_SET)

__all__ = ["MotionClip", "MotionLibrary", "load_motion_set", "place_states", "import_amass",
           "import_bvh", "import_poselib", "fix_height", "BUNDLED_DIR", "DEFAULT_MOTION_SET", "library_of"]
