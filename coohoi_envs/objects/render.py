"""Contact sheet of the object library: every category at several random draws, with its
bounding box (grey), handle boxes (one colour per handle) and stand points (dots).

Drawn with matplotlib 3-D from the trimesh visual meshes, so it needs no OpenGL context.
CLI: ``coohoi render objects --out docs/images/objects.png`` (``add_objects_parser`` under ``coohoi render``).
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import numpy as np

from ..rotations import quat_rotate
from .base import ObjectAsset

HANDLE_COLOURS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:cyan")
STAND_OFFSET = 0.2  # SPEC §3 default


def _box_edges(center: np.ndarray, half: np.ndarray, quat: np.ndarray | None = None) -> list[np.ndarray]:
    """The 12 edges of a box as (2, 3) point pairs."""
    signs = np.array(list(itertools.product((-1, 1), repeat=3)), dtype=np.float64)
    corners = signs * half
    if quat is not None:
        corners = quat_rotate(np.broadcast_to(quat, (8, 4)), corners)
    corners = corners + center
    return [corners[[i, j]] for i, j in itertools.combinations(range(8), 2)
            if np.sum(signs[i] != signs[j]) == 1]


def draw_asset(ax, asset: ObjectAsset, title: str = "") -> None:
    """Draw one asset (resting on the floor, z up) into a matplotlib 3-D axis."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    lift = np.array([0.0, 0.0, asset.rest_height])
    mesh = asset.visual_mesh()
    tris = mesh.vertices[mesh.faces] + lift
    shade = 0.45 + 0.55 * np.clip(mesh.face_normals @ np.array([0.3, -0.5, 0.8]), 0, 1)
    colours = np.clip(np.outer(shade, asset.rgba[:3]), 0, 1)
    ax.add_collection3d(Poly3DCollection(tris, facecolors=colours, edgecolors="none", alpha=0.9))
    ax.add_collection3d(Line3DCollection(_box_edges(asset.bbox_center + lift, asset.half_extents),
                                         colors="0.35", linewidths=0.8, linestyles="--"))
    for k, h in enumerate(asset.handles):
        c = HANDLE_COLOURS[k % len(HANDLE_COLOURS)]
        centre = h.center + lift
        ax.add_collection3d(Line3DCollection(_box_edges(centre, h.half_extents, h.quat), colors=c, linewidths=1.2))
        fx = quat_rotate(h.quat, np.array([1.0, 0.0, 0.0]))
        stand = centre - fx * (h.half_extents[0] + STAND_OFFSET)
        stand[2] = 0.0
        ax.scatter(*stand, color=c, s=14, depthshade=False)
        ax.plot(*np.stack((stand, stand + 0.15 * fx)).T, color=c, linewidth=1.0)  # handle x: towards the object
    r = max(float(np.max(asset.half_extents[:2])) + STAND_OFFSET + 0.1, 0.6)
    ax.set_xlim(-r, r)
    ax.set_ylim(-r, r)
    ax.set_zlim(0, 2 * r)
    ax.set_box_aspect((1, 1, 1), zoom=1.4)
    ax.view_init(elev=25, azim=-60)
    ax.set_axis_off()
    ax.set_title(title, fontsize=8)


def render_contact_sheet(out_path: str | Path, draws: int = 3, seed: int = 0,
                         size: tuple[float, float] = (2.6, 2.6), dpi: int = 110) -> Path:
    """Write a PNG grid: one row per category, ``draws`` random draws per row (the first column
    is the category's default dimensions). ``size`` is one cell in inches."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import OBJECT_CATEGORIES

    if not isinstance(draws, int) or draws < 1:
        raise ValueError(f"draws={draws!r} must be an int >= 1")
    rng = np.random.default_rng(seed)
    names = list(OBJECT_CATEGORIES)
    fig = plt.figure(figsize=(size[0] * draws, size[1] * len(names)), dpi=dpi)
    for row, name in enumerate(names):
        cls = OBJECT_CATEGORIES[name]
        for col in range(draws):
            params = cls() if col == 0 else cls.sample(rng)
            asset = params.build()
            ext = 2 * asset.half_extents
            label = f"{name}{' (default)' if col == 0 else ''}\n{ext[0]:.2f}×{ext[1]:.2f}×{ext[2]:.2f} m, {asset.mass:.0f} kg"
            ax = fig.add_subplot(len(names), draws, row * draws + col + 1, projection="3d")
            draw_asset(ax, asset, label)
    fig.tight_layout()
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def _cmd_objects(args: argparse.Namespace) -> int:
    out = render_contact_sheet(args.out, draws=args.draws, seed=args.seed)
    print(f"wrote {out}")
    return 0


def add_objects_parser(render_subparsers) -> argparse.ArgumentParser:
    """Add ``objects`` under an existing ``render`` command's subparsers."""
    p = render_subparsers.add_parser("objects", help="contact sheet of every object category")
    p.add_argument("--out", default="docs/images/objects.png", help="PNG path")
    p.add_argument("--draws", type=int, default=3, help="draws per category (first: defaults)")
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_cmd_objects)
    return p
