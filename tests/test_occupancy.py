"""OccupancyMap: ROS map YAML and bare images in, trinary PNG/PGM + YAML out, coordinates both ways."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
import yaml

from meshmap.errors import MeshmapError
from meshmap.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap


def _map():
    grid = np.full((40, 60), UNKNOWN, np.uint8)
    grid[5:35, 5:55] = FREE
    grid[5, 5:55] = OCCUPIED
    return OccupancyMap(grid, 0.05, (1.5, -2.0, 0.0), mesh_to_map=np.eye(4))


@pytest.mark.parametrize("suffix", [".png", ".pgm"])
def test_save_and_load_round_trip(tmp_path, suffix):
    m = _map()
    image, meta = m.save(tmp_path / f"map{suffix}")
    data = yaml.safe_load(meta.read_text())
    assert data["image"] == image.name and data["mode"] == "trinary" and data["negate"] == 0
    assert data["origin"] == [1.5, -2.0, 0.0]
    back = OccupancyMap.load(meta)
    assert np.array_equal(back.grid, m.grid) and back.resolution == 0.05
    assert np.array_equal(back.mesh_to_map, np.eye(4))


def test_bare_image_reads_127_and_205_as_unknown(tmp_path):
    image = np.array([[0, 127, 205, 254, 255]], np.uint8)
    cv2.imwrite(str(tmp_path / "m.png"), image)
    m = OccupancyMap.load(tmp_path / "m.png", resolution=0.1)
    assert m.grid.tolist() == [[OCCUPIED, UNKNOWN, UNKNOWN, FREE, FREE]]


def test_bare_image_needs_resolution(tmp_path):
    cv2.imwrite(str(tmp_path / "m.png"), np.zeros((4, 4), np.uint8))
    with pytest.raises(MeshmapError, match="resolution"):
        OccupancyMap.load(tmp_path / "m.png")


def test_pixel_world_round_trip_and_ros_origin():
    m = _map()
    # the centre of the lower-left pixel is half a cell from the origin
    assert np.allclose(m.pixel_to_world(np.array([[0.0, 39.0]])), [[1.525, -1.975]])
    xy = np.random.default_rng(0).uniform(0, 40, (50, 2))
    assert np.allclose(m.world_to_pixel(m.pixel_to_world(xy)), xy)


def test_bad_yaml_is_one_line_error(tmp_path):
    (tmp_path / "m.yaml").write_text("image: missing.png\nresolution: 0.05\n")
    with pytest.raises(MeshmapError, match="no such file"):
        OccupancyMap.load(tmp_path / "m.yaml")
    (tmp_path / "n.yaml").write_text("just text")
    with pytest.raises(MeshmapError, match="not a ROS map YAML"):
        OccupancyMap.load(tmp_path / "n.yaml")


def test_float_image_reads_as_zero_to_one(tmp_path):
    image = np.array([[0.0, 0.5, 1.0]], np.float32)
    cv2.imwrite(str(tmp_path / "m.tiff"), image)
    m = OccupancyMap.load(tmp_path / "m.tiff", resolution=0.05)
    assert m.grid.tolist() == [[OCCUPIED, UNKNOWN, FREE]]
