"""The ``meshmap`` command line: thin wrappers around the library's pipelines.

Every subcommand turns a :class:`~meshmap.errors.MeshmapError` into one line on
stderr and exit code 2; nothing is written unless the command succeeds.
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import os
import sys
from pathlib import Path

# BLAS on one thread, set before numpy loads (the user's own setting wins): align and batch run it on one thread
# anyway (threadpoolctl), and each of the three OpenBLAS copies (numpy's, scipy's, OpenCV's) would otherwise
# start a worker thread that spins while the command imports, 0.1-0.2 s of a 2-core machine's command
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from meshmap.align.commands import add_commands as add_align_commands, add_hint_arguments
from meshmap.errors import MeshmapError
from meshmap.layouts import add_reading_options, add_svg_options, options_from_args


def _convert(args: argparse.Namespace) -> None:
    from meshmap.convert import ConvertConfig, convert_file

    cfg = ConvertConfig(heights=args.heights, up=args.up, unit=args.unit, storey=args.storey)
    if args.resolution is not None:
        cfg = dataclasses.replace(cfg, resolution=args.resolution)
    out = Path(args.output) if args.output else Path(Path(args.mesh).stem + ".png")
    for result in convert_file(args.mesh, out, cfg, preview=args.preview, progress=not args.quiet):
        for line in result.summary():
            print(line)


def _segment(args: argparse.Namespace) -> None:
    from meshmap.transfer.pipeline import segment_file
    from meshmap.transfer.segment import SegmentConfig

    cfg = SegmentConfig(method=args.method, min_area=args.min_area, max_area=args.max_area)
    result = segment_file(args.map, args.output, args.resolution, cfg, names=args.names, labels=args.labels,
                          layout=options_from_args(args))
    for line in result.warnings:
        print(f"meshmap segment: warning: {line}", file=sys.stderr)
    for line in result.summary():
        print(line)


def _transfer(args: argparse.Namespace) -> None:
    from meshmap.transfer.pipeline import transfer_file
    from meshmap.transfer.segment import SegmentConfig
    from meshmap.transfer.transfer import TransferConfig

    default = TransferConfig().segment
    cfg = TransferConfig(segment=SegmentConfig(
        min_area=default.min_area if args.min_area is None else args.min_area,
        max_area=default.max_area if args.max_area is None else args.max_area))
    result = transfer_file(args.alignment, args.rooms, args.sensor_map, args.output, args.resolution,
                           force=args.force, cfg=cfg)
    for line in result.summary():
        print(line)


def _label(args: argparse.Namespace) -> None:
    from meshmap.align.commands import check_hints
    from meshmap.label import label_file

    check_hints(args)
    out = Path(args.output) if args.output else Path(Path(args.mesh).stem + "_labeled.ply")
    outcome = label_file(args.mesh, args.layout, out, args.layout_resolution, args.rooms, args.names,
                         per_room=args.per_room, intermediate=args.intermediate, force=args.force,
                         progress=not args.quiet, glb=args.glb, layout_options=options_from_args(args),
                         near=args.near, rotation=args.rotation, room=args.room)
    for warning in outcome.warnings:
        print(f"meshmap label: warning: {warning}", file=sys.stderr)
    for line in outcome.lines():
        print(line)


def _batch(args: argparse.Namespace) -> None:
    from meshmap.batch import run_batch

    if args.workers is not None and args.workers < 1:
        raise MeshmapError(None, f"--workers must be at least 1, got {args.workers}")
    result = run_batch(args.manifest, args.output, args.workers, args.scheduler, progress=not args.quiet,
                       log=lambda line: print(line, file=sys.stderr))
    for line in result.lines():
        print(line)


def _report(args: argparse.Namespace) -> None:
    from meshmap.report import write_report

    print(f"wrote {write_report(args.labelled, args.output)}")


def _demo(args: argparse.Namespace) -> None:
    from importlib.resources import as_file, files

    from meshmap.label import label_file

    out = Path(args.output) / "apartment_labeled.ply"
    with as_file(files("meshmap") / "samples" / "apartment") as scan:  # package data: runs from any folder
        print(f"meshmap demo: labelling {scan / 'scan.ply'} with the rooms of {scan / 'layout.yaml'}")
        outcome = label_file(scan / "scan.ply", scan / "layout.yaml", out, names_path=scan / "names.json",
                             intermediate=True, per_room=True, progress=not args.quiet, glb=True)
    for line in outcome.lines():
        print(line)
    print(f"open {out.with_suffix('.html')} in a browser (the labelled mesh in 3D, the rooms, the pictures), "
          f"{out.with_suffix('.glb')} in Blender or any glTF viewer (one node per room), "
          f"and {out} in MeshLab or CloudCompare (per-vertex room_id, layout_x, layout_y)")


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
        description="Convert an indoor triangle mesh (PLY, OBJ, GLB/glTF, OFF, STL; metres or --unit) into a 2D "
        "occupancy map. The up axis, floors (storeys) and ceiling are detected from the mesh; the mesh is sliced "
        "at several heights between clutter and the top of the scanned walls and a cell is occupied where most "
        "slices hit (a map without walls is an error); "
        "free space is ray-cast from viewpoints along the medial axis of the scanned floor. Writes "
        "OUT (0 = occupied, 254 = free, 205 = unknown) and OUT's .yaml in ROS map_server format, "
        "including mesh_to_map, the 4x4 matrix from mesh coordinates to the map frame.",
    )
    p.add_argument("mesh", help="input mesh file")
    p.add_argument("-o", "--output", help="output image (.png or .pgm); default: ./<mesh stem>.png")
    p.add_argument("--resolution", type=float, help="metres per cell (default 0.05)")
    p.add_argument("--heights", type=float, nargs="+", metavar="H",
                   help="slice heights in metres above the floor (default: from the scan's walls, floor and ceiling)")
    p.add_argument("--unit", metavar="UNIT", help="mesh unit: m, cm, mm, in, or metres per unit (default: metres, "
                   "or a guess said out loud when the scan is obviously not in metres)")
    p.add_argument("--storey", type=int, metavar="N", help="convert storey N only (0 = lowest), written as OUT; "
                   "default: every storey, a scan of several written as OUT_storey0, OUT_storey1, ...")
    p.add_argument("--up", choices=["auto", "x", "y", "z", "-x", "-y", "-z"], default="auto",
                   help="coordinate axis closest to up (default auto: +Y or +Z, as scanning apps "
                   "export; the tilt is always detected)")
    p.add_argument("--preview", action="store_true", help="also write <OUT stem>_preview.png")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_convert)

    p = sub.add_parser(
        "segment",
        help="occupancy map or layout -> room label image (+ ROOMS.json, preview)",
        description="Segment a map's free space into rooms (Bormann et al., ICRA 2016: morphological or "
        "distance-transform segmentation with room-area bounds in m^2, then a wavefront fill); a layout that "
        "outlines its rooms (SVG Space polygons, DXF room zones) gives those, segmentation fills what they leave. "
        "Writes OUT (16-bit PNG, 0 = no room), OUT's .json (per room: id, name, number, area_m2, centroid "
        "[x, y] px, colour), OUT_preview.png and OUT's .geojson (room polygons in metres), all or nothing.",
    )
    p.add_argument("map", help="map: ROS map YAML, an image with --resolution, or an SVG/DXF layout "
                   "(rasterised; an SVG's <text> labels name the rooms)")
    p.add_argument("-o", "--output", required=True, help="output label image (.png)")
    p.add_argument("--resolution", type=float, help="metres per pixel of a bare map image (raster of a drawing: "
                   "default 0.02, coarser up to 0.05 for a drawing over about 5 Mpx)")
    p.add_argument("--method", choices=["morphological", "distance"], default="morphological",
                   help="segmentation method (default morphological)")
    p.add_argument("--min-area", type=float, metavar="M2",
                   help="smallest room in m^2 (default 0.8 morphological, 0.35 distance)")
    p.add_argument("--max-area", type=float, metavar="M2",
                   help="area in m^2 above which a region is split further (default 30 morphological, 163 distance); a region that cannot be split stays one room, however large")
    p.add_argument("--names", metavar="NAMES",
                   help='room names: JSON {"Kitchen": [x, y]} in pixels or {"Kitchen": {"xy": [x, y], '
                   '"units": "m"}} in metres, or the layout SVG (its <text> labels)')
    p.add_argument("--labels", metavar="IMAGE",
                   help="use your own room label image (16/8-bit grey or palette PNG, 0 = no room, same size as "
                   "the map) instead of segmenting; its ids are kept")
    add_svg_options(p)
    add_reading_options(p)
    p.set_defaults(func=_segment)

    p = sub.add_parser(
        "transfer",
        help="layout rooms -> aligned sensor map rooms (paper, sec. IV-C)",
        description="Transfer a layout's room segmentation to an aligned sensor map: transition points between "
        "layout rooms (on the skeleton of the layout's free space) are mapped into the sensor map through the "
        "inverse alignment, the sensor map is padded with black disks there (radius: the sensor map's "
        "distance to the nearest wall), segmented morphologically, and each region takes the layout room "
        "most of its cells map to. Writes OUT, OUT's .json and OUT_preview.png like 'segment', with the "
        "layout's room ids and names.",
    )
    p.add_argument("alignment", help="ALIGNMENT.json from 'meshmap align' (sensor map -> layout)")
    p.add_argument("--rooms", required=True, help="the layout's room label image (from 'meshmap segment')")
    p.add_argument("sensor_map", help="sensor map: ROS map YAML, or an image with --resolution")
    p.add_argument("-o", "--output", required=True, help="output label image (.png)")
    p.add_argument("--resolution", type=float, help="metres per pixel of a bare sensor map image")
    p.add_argument("--min-area", type=float, metavar="M2", help="smallest region in m^2 (default 0.8)")
    p.add_argument("--max-area", type=float, metavar="M2",
                   help="largest region of the padded sensor map in m^2 (default 10; regions only carry votes)")
    p.add_argument("--force", action="store_true", help="transfer even through an alignment its verdict rejected")
    p.set_defaults(func=_transfer)

    p = sub.add_parser(
        "label",
        help="label every mesh vertex with its room from a floor plan -> labelled PLY",
        description="The whole chain: convert MESH to an occupancy map, align it to LAYOUT (similarity + the "
        "paper's coherent piece-wise affine warp), segment the layout into rooms unless --rooms is given, "
        "then take each vertex through mesh_to_map and the warp to its layout room. Writes OUT.ply (the "
        "input's vertices and faces in the same order and number, plus per-vertex room_id (int32, 0 = none), "
        "layout_x, layout_y (float32, layout pixels) and colours by room), OUT.json (legend, alignment "
        "summary, fitness and verdict), OUT_preview.png and OUT.html (the report page: the labelled mesh in 3D, "
        "legend, pictures, verdict). Refuses a rejected alignment unless --force.",
    )
    p.add_argument("mesh", help="input mesh (PLY, OBJ, GLB/glTF, OFF, STL; metres, or cm, mm or in guessed from its size and said)")
    p.add_argument("--layout", required=True, help="floor plan: ROS map YAML, image (+ --layout-resolution), SVG or DXF")
    p.add_argument("--layout-resolution", type=float, help="metres per pixel of a bare layout image (or of the SVG/DXF raster; "
                   "default 0.02, coarser up to 0.05 for a drawing over about 5 Mpx)")
    p.add_argument("--rooms", help="your own room label image on the layout's grid (uint16 or indexed PNG, 0 = no room)")
    p.add_argument("--names", help='NAMES.json {"Kitchen": [x, y], ...} in layout pixels (or {"xy": [x, y], "units": "m"})')
    p.add_argument("-o", "--output", help="labelled PLY to write; default ./<mesh stem>_labeled.ply")
    p.add_argument("--per-room", action="store_true", help="also write OUT_rooms/ID_NAME.ply, one mesh per room")
    p.add_argument("--glb", action="store_true",
                   help="also write OUT.glb (glTF binary): one node per room named after it, vertex colours, "
                   "room id as the vertex attribute _ROOM_ID")
    p.add_argument("--intermediate", action="store_true",
                   help="also write the sensor map, the alignment, its overlay and the layout's rooms")
    p.add_argument("--force", action="store_true",
                   help="label even when the alignment's verdict is 'rejected', or take the best of an 'ambiguous' one")
    add_hint_arguments(p)
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    add_svg_options(p)
    add_reading_options(p)
    p.set_defaults(func=_label)

    p = sub.add_parser(
        "batch",
        help="label every scan of a manifest on Dask into OUT_DIR, resumable",
        description="Run 'meshmap label' (with --intermediate) on every scan of MANIFEST (CSV or YAML, one row "
        "per scan: id, mesh, layout, layout_resolution, rooms, names, floor, options) as Dask tasks: on a "
        "local cluster of --workers processes, or on the cluster of --scheduler. Each scan's files go "
        "atomically into OUT_DIR/ID/ with its record _batch.json (status, reason, verdict, seconds); a "
        "scan that fails (bad mesh, unreadable layout, refused alignment) is recorded with its reason and "
        "the others go on. Running the same command again skips the scans whose inputs (content SHA-256) "
        "and options are unchanged and redoes the rest.",
    )
    p.add_argument("manifest", help="MANIFEST.csv or MANIFEST.yaml; relative paths are relative to its folder")
    p.add_argument("-o", "--output", required=True, metavar="OUT_DIR", help="output folder (made if missing)")
    p.add_argument("--workers", type=int, help="worker processes of the local cluster (default: one per core)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="use the Dask cluster at ADDRESS (tcp://host:8786) instead of a local one")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_batch)

    p = sub.add_parser(
        "report",
        help="rebuild the report page (OUT.html) of a labelled PLY from meshmap label's outputs",
        description="Write the self-contained report page of LABELED.ply (what 'meshmap label' writes as "
        "OUT.html): the labelled mesh in 3D with the room legend, the pictures found beside it (OUT_overlay.png, "
        "OUT_preview.png, OUT_layout_rooms.png), the verdict and the timings from OUT.json.",
    )
    p.add_argument("labelled", metavar="LABELED.ply", help="labelled PLY from 'meshmap label' (OUT.json beside it)")
    p.add_argument("-o", "--output", help="page to write; default LABELED.html")
    p.set_defaults(func=_report)

    p = sub.add_parser(
        "demo",
        help="label the bundled sample scan into ./meshmap-demo/ and say where to look",
        description="Run 'meshmap label' on the bundled sample apartment (a synthetic Tango-style scan with its floor "
        "plan and room names) and write everything, intermediate maps included, into OUTPUT.",
    )
    p.add_argument("-o", "--output", default="meshmap-demo", help="output directory (default ./meshmap-demo)")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_demo)

    add_align_commands(sub)  # align, map-points (meshmap/align/commands.py)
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
    except BrokenPipeError:  # output piped into a reader that stopped, e.g. head
        sys.stdout = open(os.devnull, "w")
        return 0
    except OSError as exc:  # the file system said no: unwritable output, a file where a folder should be, ...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"meshmap {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("meshmap: interrupted", file=sys.stderr)
        return 130
    return 0


def run() -> None:
    """The console script: :func:`main`, then the process's end, with no search for cycles among what is left:
    the interpreter's exit would look through every object the command made (20-40 ms of a 1 s ``align``)
    although the end of the process frees them all. (Not in :func:`main`, which tests call in-process.)"""
    code = main()
    gc.freeze()
    sys.exit(code)


if __name__ == "__main__":
    run()
