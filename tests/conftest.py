import os
import sys
from pathlib import Path

if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

# ../shared/data beside the clone (CI and developers); users won't have it: tests skip then.
SHARED_DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"
