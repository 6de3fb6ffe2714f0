"""Synthetic Tango-style scans with exact ground truth: floor plans, meshes and their truth.

>>> plan = office_plan(seed=0)
>>> scan = generate_scan(plan, ScanConfig(seed=1, up="y"))
>>> scan.mesh, scan.true_xy, scan.kind, scan.room  # doctest: +SKIP

``true_xy`` is each vertex's noise-free position in the frame of
``plan.layout_map()`` (metres, x right, y up), before the bend and pose;
``scan.layout_to_mesh(xy, z)`` applies that same bend and pose to any
layout-frame points. :func:`degrade` gives a converted sensor map a real sensor's faults
(:class:`SensorNoise`).
"""

from meshmap.synth.degrade import SensorNoise, degrade
from meshmap.synth.plans import FloorPlan, apartment_plan, office_plan, plan_from_layout
from meshmap.synth.scan import (CEILING, CLUTTER, FLOOR, FURNITURE, KIND_NAMES, TALL_FURNITURE, WALL, ScanConfig,
                                ScanPose, SyntheticScan, choose_rooms, generate_scan, place_furniture)

__all__ = ["FloorPlan", "apartment_plan", "office_plan", "plan_from_layout", "ScanConfig", "ScanPose",
           "SyntheticScan", "generate_scan", "choose_rooms", "place_furniture", "WALL", "FLOOR", "CEILING",
           "FURNITURE", "TALL_FURNITURE", "CLUTTER", "KIND_NAMES", "SensorNoise", "degrade"]
