"""Room segmentation of layouts and its transfer to aligned sensor maps (paper, sec. IV-C).

* :mod:`~meshmap.transfer.segment`: morphological and distance-transform room
  segmentation (Bormann et al., ICRA 2016);
* :mod:`~meshmap.transfer.names`: room names from JSON points or SVG labels;
* :mod:`~meshmap.transfer.rooms`: label images, room tables, previews;
* :mod:`~meshmap.transfer.transfer`: transition points, padding, segmentation
  of the padded sensor map, majority vote through the alignment;
* :mod:`~meshmap.transfer.pipeline`: the file-level commands.
"""

from meshmap.transfer.names import name_rooms, read_names
from meshmap.transfer.rooms import load_rooms_image, room_table
from meshmap.transfer.segment import SegmentConfig, distance_segmentation, morphological_segmentation, segment_rooms
from meshmap.transfer.transfer import TransferConfig, transfer_rooms, transition_points

__all__ = ["SegmentConfig", "TransferConfig", "distance_segmentation", "load_rooms_image", "morphological_segmentation",
           "name_rooms", "read_names", "room_table", "segment_rooms", "transfer_rooms", "transition_points"]
