#!/usr/bin/env python3
"""Writes data/torus.nrrd: a small, deterministic test volume for workspaces/nrrd.vfw.

64 x 64 x 40 unsigned 8-bit voxels, gzip encoding, anisotropic spacing (1, 1, 1.5) given as
NRRD space directions: a torus (value ~200) around a smaller sphere (value ~110) in a faint
shell (value ~40). Pure Python, no third-party modules; re-running it rewrites the same bytes.
"""
import gzip
import math
import os

NX, NY, NZ = 64, 64, 40
SPACING = (1.0, 1.0, 1.5)


def value(x, y, z):
    # Physical position relative to the centre, in voxel-spacing units.
    px = (x + 0.5 - NX / 2) * SPACING[0]
    py = (y + 0.5 - NY / 2) * SPACING[1]
    pz = (z + 0.5 - NZ / 2) * SPACING[2]
    r_xy = math.hypot(px, py)
    torus = math.hypot(r_xy - 18.0, pz) / 6.0
    sphere = math.sqrt(px * px + py * py + pz * pz) / 8.0
    shell = (math.sqrt(px * px + py * py + pz * pz) - 28.0) / 2.0
    v = 200.0 * math.exp(-torus ** 4) + 110.0 * math.exp(-sphere ** 4) + 40.0 * math.exp(-shell ** 2)
    return max(0, min(255, int(round(v))))


def main():
    data = bytes(value(x, y, z) for z in range(NZ) for y in range(NY) for x in range(NX))
    header = (
        "NRRD0004\n"
        "# torus around a sphere in a faint shell; made by data/make_torus_nrrd.py\n"
        "type: uchar\n"
        "dimension: 3\n"
        f"sizes: {NX} {NY} {NZ}\n"
        "space: 3D-right-handed\n"
        f"space directions: ({SPACING[0]},0,0) (0,{SPACING[1]},0) (0,0,{SPACING[2]})\n"
        "space origin: (0,0,0)\n"
        "encoding: gzip\n"
        "\n"
    )
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "torus.nrrd")
    with open(out, "wb") as f:
        f.write(header.encode("ascii"))
        f.write(gzip.compress(data, compresslevel=9, mtime=0))
    print(f"wrote {out} ({len(data)} voxels)")


if __name__ == "__main__":
    main()
