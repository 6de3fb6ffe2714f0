"""``meshmap align`` and ``meshmap map-points``: the command-line edge of the alignment stage."""

from __future__ import annotations

import argparse
import csv
import io
import json
import sys
from pathlib import Path

from meshmap.errors import MeshmapError


def add_commands(sub: argparse._SubParsersAction) -> None:
    from meshmap.align.config import SearchConfig  # dataclasses only: cheap
    from meshmap.layouts import add_reading_options, add_svg_options

    p = sub.add_parser(
        "align",
        help="align a sensor map to a building layout (similarity + nonrigid warp) -> ALIGNMENT.json",
        description="Align a partial, noisy, possibly bent SENSOR occupancy map (ROS YAML or image) to a "
        "LAYOUT (ROS YAML, image, SVG or DXF): a global similarity found without an initial guess "
        "(correlative search over rotations, scales and all translations), then the paper's coherent "
        "gradient ascent of Good-Features-to-Track control points on the layout's fitness map, giving a "
        "piece-wise affine warp. Prints the verdict (accepted, ambiguous with the placements that fit, or "
        "rejected) and its terms; writes ALIGNMENT.json.",
    )
    p.add_argument("sensor", help="sensor map: ROS map YAML or image")
    p.add_argument("layout", help="layout: ROS map YAML, image, .svg or .dxf")
    p.add_argument("-o", "--output", required=True, help="ALIGNMENT.json to write")
    p.add_argument("--overlay", help="also write an overlay PNG (the layout as read: inside, walls, outside, openings; warped "
                   "sensor map, motion arrows; a legend and what was read below)")
    p.add_argument("--scale-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="sensor-to-layout scale searched, relative to the resolutions' ratio (default "
                   f"{' '.join(f'{v:g}' for v in SearchConfig.scale_range)}; "
                   f"{' '.join(f'{v:g}' for v in SearchConfig.known_scale_range)} for a DXF or SVG whose units give "
                   "its size, which the scan, in metres, then has)")
    p.add_argument("--src-resolution", type=float, help="metres per pixel of a bare sensor image (or override)")
    p.add_argument("--dst-resolution", type=float,
                   help="metres per pixel of a bare layout image (or override), and the raster of SVG/DXF (default 0.02, coarser for drawings over ~5 Mpx)")
    add_svg_options(p)
    add_reading_options(p)
    p.add_argument("--no-nonrigid", action="store_true", help="stop after the global similarity")
    add_hint_arguments(p)
    p.add_argument("--names", help='NAMES.json {"Kitchen": [x, y], ...} in layout pixels (or {"xy": [x, y], "units": '
                   '"m"}): room names for --room and for the placements listed, besides the drawing\'s own')
    p.set_defaults(func=_align)

    p = sub.add_parser(
        "map-points",
        help="map x,y points through an ALIGNMENT.json (sensor px -> layout px, or back with --inverse)",
        description="Read rows 'x,y' (pixels: x = column, y = row, origin at the centre of the top-left "
        "pixel) and write them mapped from sensor to layout pixels, or from layout to sensor pixels "
        "with --inverse. A first row that is not numeric is taken as a header and copied.",
    )
    p.add_argument("alignment", help="ALIGNMENT.json from 'meshmap align'; with --from/--to, a 'meshmap batch' OUT_DIR")
    p.add_argument("points", help="input CSV of x,y rows")
    p.add_argument("-o", "--output", help="output CSV (default: stdout)")
    p.add_argument("--inverse", action="store_true", help="layout pixels -> sensor pixels")
    p.add_argument("--from", dest="from_scan", metavar="SCAN_A",
                   help="with --to: scan A's sensor pixels -> scan B's, through the layout (B.inverse(A.forward))")
    p.add_argument("--to", dest="to_scan", metavar="SCAN_B", help="the scan to map into (see --from)")
    p.set_defaults(func=_map_points)


def add_hint_arguments(p: argparse.ArgumentParser) -> None:
    """``--near``, ``--room`` and ``--rotation``: what the user knows of the placement, for symmetric or repetitive
    floors."""
    p.add_argument("--near", type=float, nargs="+", metavar=("X Y", "R"),
                   help="a layout point the scan covers (metres, the layout's frame; an alternative's printed centre "
                   "is one): only placements covering it, whose middle lies within R (default 3) metres of it, are "
                   "searched")
    p.add_argument("--room", metavar="NAME",
                   help="the layout's room the scan was made in, as the plan prints it (name, number or both, any "
                   "case): only placements putting the middle of what the scan explored in that room (or within "
                   "0.5 m of it) are searched; for a scan of several rooms, the room its middle lies in")
    p.add_argument("--rotation", type=float, nargs="+", metavar=("DEG", "TOL"),
                   help="only rotations within TOL (default 10) degrees of DEG (the 'rotation_deg' printed)")


def check_hints(args: argparse.Namespace) -> None:
    from meshmap.align.hints import Hints

    problem = Hints.problem(args.near, args.rotation, args.room)
    if problem:
        raise MeshmapError(None, problem)


def _align(args: argparse.Namespace) -> None:
    import dataclasses
    from concurrent.futures import ThreadPoolExecutor

    from meshmap.align.config import AlignConfig
    from meshmap.layouts import options_from_args, read_layout
    from meshmap.fileio import atomic_group, stage, write_image, write_json
    from meshmap.occupancy import OccupancyMap

    base = AlignConfig()
    if args.scale_range is not None and not 0 < args.scale_range[0] < args.scale_range[1]:
        raise MeshmapError(None, "--scale-range needs 0 < LO < HI, got {:g} {:g}".format(*args.scale_range))
    if args.overlay and Path(args.overlay).suffix.lower() != ".png":  # checked before the costly alignment
        raise MeshmapError(args.overlay, "the overlay must be a .png")
    for out in filter(None, (args.output, args.overlay)):
        if Path(out).is_dir():
            raise MeshmapError(out, "is a directory; give the file's path")
    check_hints(args)
    with ThreadPoolExecutor(1) as pool:  # the plan is read while the sensor map loads, the aligner is imported and
        # the sensor's side of the alignment is prepared
        reading = pool.submit(read_layout, args.layout, options_from_args(args, args.dst_resolution))
        sensor = OccupancyMap.load(args.sensor, args.src_resolution)
        from meshmap.align import align, prepare_sensor
        from meshmap.align.alignment import CHOOSE, HINTED_CHOOSE
        from meshmap.align.hints import ON_HINT, Hints

        try:
            prepared = prepare_sensor(sensor, base)  # (what it takes of the configuration no plan changes)
        except MeshmapError:
            reading.result()  # a plan that cannot be read is said first, as before the sensor's side was prepared here
            raise
        plan = reading.result()
    layout = plan.map
    rooms = None if args.room is None else _rooms(plan, args.names)  # the layout's rooms by name
    within = None if rooms is None else rooms.region(rooms.find(args.room, args.layout), layout)
    cfg = base.for_layout(plan.scale_known)  # a plan in its units: the scan's scale is about 1, the bars its own
    if args.scale_range is not None:
        cfg = dataclasses.replace(cfg, search=dataclasses.replace(cfg.search, scale_range=tuple(args.scale_range)))
    cfg = dataclasses.replace(cfg, nonrigid=not args.no_nonrigid)
    alignment = align(sensor, layout, cfg, Hints.from_user(layout, args.near, args.rotation, within), prepared)
    if alignment.status != "accepted" and (rooms or args.names is not None or plan.names_rooms()):
        rooms = rooms or _rooms(plan, args.names)  # which room each placement listed is in
        alignment.name_places(lambda x, y: rooms.at(layout, x, y))
    picture = None
    if args.overlay:
        from meshmap.align.overlay import render_overlay

        picture = render_overlay(sensor, plan, alignment)
    with atomic_group() as staged:  # both files or neither
        write_json(stage(staged, args.output), alignment.to_json())
        if picture is not None:
            write_image(stage(staged, args.overlay), picture)
    print(f"meshmap align: read {plan.summary()}", file=sys.stderr)  # after success: an error stays one line
    if plan.scale_known and args.scale_range is None:
        print("meshmap align: scale searched {:g} to {:g}: the plan's units give its size (--scale-range to "
              "widen)".format(*cfg.search.scale_range), file=sys.stderr)
    if alignment.on_hint():
        print(f"meshmap align: accepted {ON_HINT} ({alignment.why_on_hint()})", file=sys.stderr)
    elif alignment.too_little() and alignment.hinted:
        print(f"meshmap align: ambiguous: {alignment.refusal()}:", file=sys.stderr)
    elif alignment.too_little():
        n = len(alignment.alternatives)
        print(f"meshmap align: ambiguous: the scan fits {'1 place' if n == 1 else f'{n} places'}"
              f"{alignment.full_list_note()}, but too little of it to tell its place from any other of its shape "
              f"(choose with {CHOOSE}):", file=sys.stderr)
    elif alignment.status == "ambiguous":
        print(f"meshmap align: ambiguous: {len(alignment.alternatives)} placements fit about equally well"
              f"{alignment.full_list_note()} (choose with "
              f"{HINTED_CHOOSE if alignment.hinted else CHOOSE + ' or --rotation DEG'}):", file=sys.stderr)
    elif alignment.status == "rejected":
        print(f"meshmap align: {alignment.refusal()}", file=sys.stderr)
    if alignment.status == "ambiguous":
        for i, a in enumerate(alignment.alternatives, 1):
            print(f"  {i}. score {a['score']:.3f}: centre at ({a['x']:.2f}, {a['y']:.2f}) m"
                  + (f" in {a['room']}" if a.get("room") else "") + ", rotation "
                  f"{a['rotation_deg']:.1f} deg, scale {a['scale']:.3f}", file=sys.stderr)
    print(json.dumps(alignment.summary()))


def _rooms(plan, names: str | None):
    """The layout's rooms by name, as ``meshmap label`` finds them (the transfer stage, loaded only for this)."""
    from meshmap.transfer.room_hint import room_index

    return room_index(plan, names)


def _map_points(args: argparse.Namespace) -> None:
    import numpy as np

    from meshmap.align.alignment import Alignment
    from meshmap.fileio import atomic_path

    if (args.from_scan is None) != (args.to_scan is None):
        raise MeshmapError(None, "--from and --to go together")
    if args.from_scan is not None:  # scan to scan in a batch's OUT_DIR
        from meshmap.batch.floors import map_between

        header, xy = _read_points(Path(args.points))
        out_xy = map_between(args.alignment, args.from_scan, args.to_scan, xy)
    else:
        alignment = Alignment.load(args.alignment)
        header, xy = _read_points(Path(args.points))
        out_xy = alignment.inverse(xy) if args.inverse else alignment.forward(xy)
    text = io.StringIO()
    writer = csv.writer(text, lineterminator="\n")
    if header:
        writer.writerow(header)
    writer.writerows([f"{x:.6f}", f"{y:.6f}"] for x, y in np.asarray(out_xy).reshape(-1, 2))
    if args.output:
        with atomic_path(args.output) as tmp:
            tmp.write_text(text.getvalue())
    else:
        print(text.getvalue(), end="")


def _read_points(path: Path):
    import numpy as np

    if not path.is_file():
        raise MeshmapError(path, "no such file")
    reader = csv.reader(path.read_text().splitlines())
    numbered = [(reader.line_num, r) for r in reader if r and any(c.strip() for c in r)]  # the file's line numbers
    header = None
    if numbered and not _numeric(numbered[0][1]):
        header, numbered = numbered[0][1], numbered[1:]
    for n, row in numbered:
        if len(row) < 2 or not _numeric(row[:2]):
            raise MeshmapError(path, f"line {n}: expected 'x,y' numbers, got {','.join(row)!r}")
    points = np.array([[float(r[0]), float(r[1])] for _, r in numbered], float).reshape(-1, 2)
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():  # NaN in, NaN out would pass unnoticed
        n, row = numbered[int(np.argmax(bad))]
        raise MeshmapError(path, f"line {n}: expected finite 'x,y' numbers, got {','.join(row)!r}")
    return header, points


def _numeric(cells: list[str]) -> bool:
    try:
        [float(c) for c in cells[:2]]
    except ValueError:
        return False
    return len(cells) >= 2
