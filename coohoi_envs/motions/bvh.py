"""A small BVH reader: hierarchy, offsets, channels, motion; rotations via scipy."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

_ROT = {"Xrotation": "X", "Yrotation": "Y", "Zrotation": "Z"}
_POS = {"Xposition": 0, "Yposition": 1, "Zposition": 2}


@dataclass
class BVH:
    names: list[str]
    parents: list[int]
    offsets: np.ndarray  # (J, 3)
    channels: list[list[str]]
    channel_start: list[int]
    frame_time: float
    motion: np.ndarray  # (T, C)

    def rest_positions(self) -> np.ndarray:
        pos = np.zeros((len(self.names), 3))
        for j, p in enumerate(self.parents):
            pos[j] = self.offsets[j] + (pos[p] if p >= 0 else 0.0)
        return pos

    def local_rotations(self) -> list[Rotation]:
        t = self.motion.shape[0]
        out = []
        for j, chans in enumerate(self.channels):
            axes = "".join(_ROT[c] for c in chans if c in _ROT)
            cols = [self.channel_start[j] + i for i, c in enumerate(chans) if c in _ROT]
            if axes:
                # Channel order is the intrinsic rotation order (uppercase axes in scipy).
                out.append(Rotation.from_euler(axes, self.motion[:, cols], degrees=True))
            else:
                out.append(Rotation.identity(t))
        return out

    def global_rotations(self) -> list[Rotation]:
        local = self.local_rotations()
        glob: list[Rotation] = []
        for j, p in enumerate(self.parents):
            glob.append(local[j] if p < 0 else glob[p] * local[j])
        return glob

    def root_positions(self) -> np.ndarray:
        pos = np.tile(self.offsets[0], (self.motion.shape[0], 1))
        for i, c in enumerate(self.channels[0]):
            if c in _POS:
                pos[:, _POS[c]] = self.offsets[0][_POS[c]] + self.motion[:, self.channel_start[0] + i]
        return pos


def read_bvh(path: str | Path) -> BVH:
    """Parse a BVH file; ValueError names the line content that is wrong."""
    path = Path(path)
    try:
        tokens = path.read_text(errors="replace").split()
    except OSError as e:
        raise ValueError(f"{path}: cannot read BVH ({e})") from e
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    starts: list[int] = []
    stack: list[int] = []
    n_chan = 0
    i = 0

    def expect(tok: str) -> None:
        nonlocal i
        if i >= len(tokens) or tokens[i] != tok:
            got = tokens[i] if i < len(tokens) else "end of file"
            raise ValueError(f"{path}: BVH parse error, expected {tok!r}, got {got!r}")
        i += 1

    try:
        expect("HIERARCHY")
        while i < len(tokens) and tokens[i] != "MOTION":
            tok = tokens[i]
            if tok in ("ROOT", "JOINT"):
                names.append(tokens[i + 1])
                parents.append(stack[-1] if stack else -1)
                offsets.append([0.0, 0.0, 0.0])
                channels.append([])
                starts.append(n_chan)
                i += 2
                expect("{")
                stack.append(len(names) - 1)
            elif tok == "End":
                i += 2  # "End Site"
                expect("{")
                stack.append(-2)  # end sites hold only an offset we do not need
            elif tok == "OFFSET":
                vals = [float(v) for v in tokens[i + 1 : i + 4]]
                if stack and stack[-1] >= 0:
                    offsets[stack[-1]] = vals
                i += 4
            elif tok == "CHANNELS":
                k = int(tokens[i + 1])
                chans = tokens[i + 2 : i + 2 + k]
                bad = [c for c in chans if c not in _ROT and c not in _POS]
                if bad:
                    raise ValueError(f"{path}: unknown BVH channel {bad[0]!r}")
                channels[stack[-1]] = chans
                n_chan += k
                i += 2 + k
            elif tok == "}":
                stack.pop()
                i += 1
            else:
                raise ValueError(f"{path}: BVH parse error, unexpected token {tok!r}")
        expect("MOTION")
        expect("Frames:")
        n_frames = int(tokens[i])
        i += 1
        expect("Frame")
        expect("Time:")
        frame_time = float(tokens[i])
        i += 1
        values = np.array(tokens[i:], dtype=np.float64)
    except (IndexError, ValueError) as e:
        if isinstance(e, ValueError) and str(e).startswith(str(path)):
            raise
        raise ValueError(f"{path}: malformed BVH ({e})") from e
    if not names:
        raise ValueError(f"{path}: BVH has no joints")
    if not frame_time > 0:
        raise ValueError(f"{path}: BVH Frame Time must be > 0, got {frame_time}")
    if values.size != n_frames * n_chan:
        raise ValueError(f"{path}: BVH motion has {values.size} values, expected {n_frames} frames × {n_chan} channels")
    # Recompute channel starts in declaration order (they were assigned when CHANNELS was read).
    return BVH(names, parents, np.asarray(offsets), channels, starts, frame_time,
               values.reshape(n_frames, n_chan))
