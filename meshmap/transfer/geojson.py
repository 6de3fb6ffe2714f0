"""Rooms as GeoJSON: one polygon feature per room, in metres, with the drawing's own coordinates beside.

The geometry is in metres in the layout's map frame (``OccupancyMap.pixel_to_world``: x right,
y up, as ROS and GIS tools expect; for a DXF the drawing's own coordinates in metres), so
shapely, GeoPandas and QGIS measure true areas and lengths (the collection names no CRS: a
floor plan is a local, unreferenced plane). Each feature's properties are ``id``, ``name``,
``number`` (null when the drawing gives none), ``area_m2`` (of the polygon), ``source``
(``"drawing"``: the drawing's own room polygon, exact; ``"segmented"``: vectorised from the
label image, to the pixel) and ``drawing_wkt``, the same polygon in the drawing's own
coordinates and units (SVG user units, DXF units; pixels for raster layouts), readable with
``shapely.wkt.loads``.
"""

from __future__ import annotations

import cv2
import numpy as np
import shapely
from shapely.geometry import MultiPolygon, Polygon, mapping

from meshmap.layouts import Layout, Room


def rooms_geojson(labels: np.ndarray, table: list[dict], plan: Layout, outlines: dict[int, Room] | None = None) -> dict:
    """A FeatureCollection of the rooms of ``table`` (room_table rows) on ``labels`` (layout px).

    ``outlines``: room id -> the drawing's own polygon, used instead of the vectorised label.
    """
    outlines = outlines or {}
    to_drawing = np.linalg.inv(plan.drawing_to_pixel)
    features = []
    for row in table:
        room = outlines.get(row["id"])
        px = Polygon(room.polygon, room.holes) if room is not None else vectorise(labels == row["id"])
        px = px if px.is_valid else px.buffer(0)
        metres = shapely.transform(px, lambda xy: plan.map.pixel_to_world(xy))
        drawing = shapely.transform(px, lambda xy: xy @ to_drawing[:2, :2].T + to_drawing[:2, 2])
        features.append({
            "type": "Feature",
            "id": row["id"],
            "geometry": mapping(shapely.set_precision(metres, 0.001)),
            "properties": {"id": row["id"], "name": row.get("name"), "number": row.get("number"),
                           "area_m2": round(float(metres.area), 3), "source": "drawing" if room else "segmented",
                           "drawing_wkt": shapely.to_wkt(drawing, rounding_precision=4)},
        })
    unit = plan.metres_per_unit
    return {"type": "FeatureCollection", "name": plan.path.stem if plan.path else "rooms",
            "meshmap": {"geometry": "metres, layout map frame (x right, y up)",
                        "drawing_wkt": f"drawing units ({'pixels' if unit is None else f'{unit:g} m per unit'})"},
            "features": features}


def vectorise(mask: np.ndarray) -> Polygon | MultiPolygon:
    """The cells of ``mask`` as polygons along the cells' edges (pixel coordinates, centres at integers),
    holes included, simplified to within half a pixel."""
    contours, hierarchy = cv2.findContours(np.pad(mask, 1).astype(np.uint8), cv2.RETR_CCOMP,
                                           cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return Polygon()
    rings = [c[:, 0, :].astype(float) - 1.0 for c in contours]  # the pad
    parts = []
    for i, (_, _, child, parent) in enumerate(hierarchy[0]):
        if parent >= 0:
            continue
        holes = []
        while child >= 0:
            holes.append(_ring(rings[child]))
            child = hierarchy[0][child][0]
        # contours run through boundary cells' centres: half a cell out to their edges (holes shrink)
        parts.append(shapely.difference(_ring(rings[i]), shapely.union_all(holes)) if holes else _ring(rings[i]))
    shape = shapely.union_all(parts).buffer(0.5, join_style="mitre")
    return shape.simplify(0.5)


def _ring(points: np.ndarray):
    """A contour as an area: a polygon, or a line or point of one-cell width."""
    if len(points) >= 3:
        polygon = Polygon(points)
        return polygon if polygon.is_valid else shapely.make_valid(polygon)
    return shapely.LineString(points) if len(points) == 2 else shapely.Point(points[0])
