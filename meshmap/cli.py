"""The ``meshmap`` command line: thin wrappers around the library's pipelines.

Every subcommand turns a :class:`~meshmap.errors.MeshmapError` into one line on
stderr and exit code 2; nothing is written unless the command succeeds.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from meshmap.errors import MeshmapError


def _convert(args: argparse.Namespace) -> None:
    from meshmap.convert import ConvertConfig, convert_file

    cfg = ConvertConfig(resolution=args.resolution, heights=args.heights, up=args.up)
    out = Path(args.output) if args.output else Path(Path(args.mesh).stem + ".png")
    result = convert_file(args.mesh, out, cfg, preview=args.preview, progress=not args.quiet)
    for line in result.summary():
        print(line)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="meshmap",
        description="Turn indoor 3D scans into 2D occupancy maps, align them to floor plans, "
        "and label every mesh vertex with its room.",
    )
    parser.add_argument("--version", action="version", version=f"meshmap {__import__('meshmap').__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser(
        "convert",
        help="triangle mesh -> 2D occupancy map (PNG/PGM + ROS map_server YAML)",
        description="Convert an indoor triangle mesh (PLY, OBJ, GLB/glTF, OFF, STL; metres) into a 2D "
        "occupancy map. The up axis, floor and ceiling are detected from the mesh; the mesh is sliced "
        "at several heights between clutter and ceiling and a cell is occupied where most slices hit; "
        "free space is ray-cast from viewpoints along the medial axis of the scanned floor. Writes "
        "OUT (0 = occupied, 254 = free, 205 = unknown) and OUT's .yaml in ROS map_server format, "
        "including mesh_to_map, the 4x4 matrix from mesh coordinates to the map frame.",
    )
    p.add_argument("mesh", help="input mesh file")
    p.add_argument("-o", "--output", help="output image (.png or .pgm); default: ./<mesh stem>.png")
    p.add_argument("--resolution", type=float, default=0.05, help="metres per cell (default 0.05)")
    p.add_argument("--heights", type=float, nargs="+", metavar="H",
                   help="slice heights in metres above the floor (default: derived from floor and ceiling)")
    p.add_argument("--up", choices=["auto", "x", "y", "z", "-x", "-y", "-z"], default="auto",
                   help="coordinate axis closest to up (default auto: +Y or +Z, as scanning apps "
                   "export; the tilt is always detected)")
    p.add_argument("--preview", action="store_true", help="also write <OUT stem>_preview.png")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_convert)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 1
    try:
        args.func(args)
    except MeshmapError as exc:
        print(f"meshmap {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("meshmap: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
