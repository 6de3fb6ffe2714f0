"""The result of an alignment: maps points both ways, says how far to trust itself, saves and loads itself."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from meshmap.align.similarity import Similarity
from meshmap.align.warp import PiecewiseAffine
from meshmap.errors import MeshmapError
from meshmap.fileio import atomic_path, read_json, write_json

FORMAT = "meshmap-alignment"
VERSION = 1


@dataclass
class Alignment:
    """Sensor (source) pixels -> layout (destination) pixels: the similarity, then the nonrigid warp.

    ``forward(xy) = warp(S(xy))`` with ``S`` the global similarity (``similarity``, 3x3,
    source px -> destination px) and ``warp`` the piece-wise affine displacement field
    on the Delaunay triangulation of the control points (see :mod:`meshmap.align.warp`
    for how it is defined outside their hull). ``inverse`` is its exact inverse.
    """

    similarity: np.ndarray  # (3, 3) source px -> destination px
    warp: PiecewiseAffine  # in destination px; nodes = S(control points), then the anchors
    control_points: np.ndarray  # (K, 2) source px
    fitness_forward: float
    fitness_reverse: float
    accepted: bool
    src_shape: tuple[int, int]
    dst_shape: tuple[int, int]
    inputs: dict = field(default_factory=dict)
    timings: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)
    hypotheses: list = field(default_factory=list)  # [{'similarity': 3x3, 'score': float}], best first

    @property
    def destinations(self) -> np.ndarray:
        """(K, 2) optimised destination positions of the control points (destination px)."""
        k = len(self.control_points)
        return self.warp.nodes[:k] + self.warp.displacements[:k]

    def forward(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) source px -> (N, 2) destination px; defined on the whole plane."""
        return self.warp.forward(Similarity(self.similarity)(np.asarray(xy, float).reshape(-1, 2)))

    def inverse(self, xy: np.ndarray) -> np.ndarray:
        """(N, 2) destination px -> (N, 2) source px."""
        return Similarity(self.similarity).inverse()(self.warp.inverse(np.asarray(xy, float).reshape(-1, 2)))

    def summary(self) -> dict:
        sim = Similarity(self.similarity)
        k = len(self.control_points)
        motion = np.linalg.norm(self.warp.displacements[:k], axis=1) if k else np.zeros(1)
        return {
            "accepted": self.accepted,
            "fitness_forward": round(self.fitness_forward, 4),
            "fitness_reverse": round(self.fitness_reverse, 4),
            "scale": round(sim.scale, 5),
            "rotation_deg": round(float(np.degrees(sim.angle)), 3),
            "translation_px": [round(float(v), 2) for v in self.similarity[:2, 2]],
            "control_points": k,
            "max_motion_px": round(float(motion.max()), 2),
            "hypotheses": len(self.hypotheses),
            "seconds": round(float(sum(self.timings.values())), 3),
        }

    # ------------------------------------------------------------------ I/O
    def to_json(self) -> dict:
        return {
            "format": FORMAT,
            "version": VERSION,
            "inputs": self.inputs,
            "src_shape": list(self.src_shape),
            "dst_shape": list(self.dst_shape),
            "similarity": self.similarity.tolist(),
            "control_points": {"source": self.control_points.tolist(), "destination": self.destinations.tolist()},
            "warp": {"nodes": self.warp.nodes.tolist(), "displacements": self.warp.displacements.tolist(),
                     "triangles": self.warp.tri.simplices.tolist()},
            "fitness": {"forward": self.fitness_forward, "reverse": self.fitness_reverse},
            "accepted": self.accepted,
            "hypotheses": self.hypotheses,
            "timings": self.timings,
            "parameters": self.parameters,
        }

    def save(self, path: str | Path) -> Path:
        """Write the alignment as JSON, atomically."""
        path = Path(path)
        with atomic_path(path) as tmp:
            write_json(tmp, self.to_json())
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Alignment":
        data = read_json(path)
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise MeshmapError(path, f"not a {FORMAT} file")
        if data.get("version") != VERSION:
            raise MeshmapError(path, f"{FORMAT} version {data.get('version')!r}, this meshmap reads version {VERSION}")
        try:
            warp = PiecewiseAffine(np.asarray(data["warp"]["nodes"], float), np.asarray(data["warp"]["displacements"], float))
            return cls(
                similarity=np.asarray(data["similarity"], float).reshape(3, 3),
                warp=warp,
                control_points=np.asarray(data["control_points"]["source"], float).reshape(-1, 2),
                fitness_forward=float(data["fitness"]["forward"]),
                fitness_reverse=float(data["fitness"]["reverse"]),
                accepted=bool(data["accepted"]),
                src_shape=tuple(int(v) for v in data["src_shape"]),
                dst_shape=tuple(int(v) for v in data["dst_shape"]),
                inputs=data.get("inputs", {}),
                timings=data.get("timings", {}),
                parameters=data.get("parameters", {}),
                hypotheses=data.get("hypotheses", []),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise MeshmapError(path, f"broken {FORMAT} file ({exc})") from None
