"""The result of an alignment: maps points both ways, says how far to trust itself, saves and loads itself."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from meshmap.align.config import VerdictConfig
from meshmap.align.similarity import Similarity
from meshmap.align.verdict import distinct_answers
from meshmap.align.warp import PiecewiseAffine, is_delaunay
from meshmap.errors import MeshmapError
from meshmap.fileio import atomic_path, read_json, write_json

CHOOSE = "--room NAME (the room scanned, as the plan names it) or --near X Y (a layout point the scan covers, metres)"
# told where already (--near or --room): which way round, or a point the scan covers, nearer
HINTED_CHOOSE = "--rotation DEG [TOL], or --near X Y R with a small R (a point the scan covers)"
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
    ascents: list = field(default_factory=list)  # [{'iterations': int, 'converged': bool}] of the nonrigid stage
    nonrigid: dict = field(default_factory=dict)  # {'kept': share of the warp kept, 'summary': what and why, ...}
    status: str = ""  # accepted, ambiguous or rejected ("": from ``accepted``); ``accepted`` is status == accepted
    score: float = float("nan")  # the verdict's score (VerdictConfig.score of ``terms``)
    terms: dict = field(default_factory=dict)  # the verdict's terms (meshmap.align.verdict.Terms)
    alternatives: list = field(default_factory=list)  # when ambiguous: the placements that fit, best first (one
    # when it fits but too little of the scan does to single it out)
    hinted: bool = False  # the search was narrowed to where the user said the scan was made (--near, --room)
    unhinted: dict = field(default_factory=dict)  # told where and accepted there: what the maps alone answer, the
    # scan aligned again without the hint ({'status', 'placements' listed, 'same': accepted at this placement})

    def __post_init__(self):
        self.status = self.status or ("accepted" if self.accepted else "rejected")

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
            "status": self.status,
            "accepted": self.accepted,
            "on_hint": self.on_hint(),
            "score": round(self.score, 4),
            **{k: round(v, 4) for k, v in self.terms.items() if k not in ("forward", "reverse")},
            "fitness_forward": round(self.fitness_forward, 4),
            "fitness_reverse": round(self.fitness_reverse, 4),
            "scale": round(sim.scale, 5),
            "rotation_deg": round(float(np.degrees(sim.angle)), 3),
            "translation_px": [round(float(v), 2) for v in self.similarity[:2, 2]],
            "specks": self.inputs.get("sensor", {}).get("specks", 0),  # the sensor's occupied cells left out
            "control_points": k,
            "max_motion_px": round(float(motion.max()), 2),
            "hypotheses": len(self.hypotheses),
            "ascent_iterations": [a["iterations"] for a in self.ascents],
            "ascent_converged": all(a["converged"] for a in self.ascents),
            "nonrigid": self.nonrigid.get("summary", ""),
            "seconds": round(float(sum(self.timings.values())), 3),
            "alternatives": [{k: v for k, v in a.items() if k not in ("similarity", "terms")} for a in self.alternatives],
        }

    def on_hint(self) -> bool:
        """Accepted on the user's word: told where the scan was made or which way round (``--near``, ``--room``,
        ``--rotation``) and accepted so, where the maps alone (``unhinted``: the scan aligned again without the
        hints) do not accept that placement: too little of it fits to single that place out (a room alone fits
        every room of its shape), other places or rotations fit about as well (a symmetric floor), or they place it
        elsewhere; or its score is at or under the bar an unhinted placement must pass. (An ALIGNMENT.json
        written before ``unhinted`` was kept: told where and its score at or under the bar.)"""
        if self.status != "accepted":
            return False
        if self.unhinted:
            return self.under_bar() or not self.unhinted.get("same", False)
        return self.hinted and self.under_bar()

    def why_on_hint(self) -> str:
        """What says an answer :meth:`on_hint` rests on the hints, to be said after ``hints.ON_HINT``: what the
        maps alone answer, or (an older file) its score against the bar."""
        u, score = self.unhinted, f"score {self.score:.4f}, at or under the {self.bar():.4f} it needs unhinted"
        if u.get("status") == "accepted" and not u.get("same", False):
            return (f"unhinted, it is accepted at ({u['x']:.1f}, {u['y']:.1f}) m, rotation {u['rotation_deg']:.0f} deg"
                    if "x" in u else "unhinted, it is accepted elsewhere")
        if u.get("status") == "ambiguous":
            return (f"unhinted, {u['placements']} placements fit about as well" if u.get("placements", 0) > 1 else
                    "unhinted, too little of it fits to single out its place")
        return "unhinted, it is rejected" if u.get("status") == "rejected" else score

    def own_placement(self) -> dict | None:
        """The placement judged that this alignment is (where it puts the scan's middle, its rotation, ...)."""
        return next((h["placement"] for h in self.hypotheses
                     if "placement" in h and np.allclose(h["placement"]["similarity"], self.similarity)), None)

    def too_little(self) -> bool:
        """Ambiguous because too little of the scan fits to single out a place (its score is below the verdict's
        threshold although it fits), rather than because distinct placements score as well."""
        return self.status == "ambiguous" and self.under_bar()

    def under_bar(self) -> bool:
        """Its score is at or under the verdict's threshold, the bar a placement must pass to be accepted unhinted."""
        return self.score <= self.bar()

    def bar(self) -> float:
        """The verdict's threshold this alignment was judged by (that of its layout: ``VerdictConfig.for_layout``)."""
        return self.parameters.get("verdict", {}).get("threshold", np.inf)

    def list_is_full(self) -> bool:
        """Ambiguous with as many placements as an answer lists (``SearchConfig.max_keep``): in a floor of more
        look-alike rooms than that (a corridor of identical offices) the scan's own may be one not listed."""
        return self.status == "ambiguous" and len(self.alternatives) >= self.parameters.get("search", {}).get(
            "max_keep", np.inf)

    def full_list_note(self) -> str:
        """`` (the most an answer lists: more places may fit as well)`` when :meth:`list_is_full`, else ``""``."""
        return " (the most an answer lists: more places may fit as well)" if self.list_is_full() else ""

    def refusal(self) -> str | None:
        """Why labelling through this alignment would be a guess (one line), or None when it is accepted."""
        if self.status == "ambiguous":
            where = "; ".join(f"{_place(a)} at {a['rotation_deg']:.0f} deg" for a in self.alternatives)
            if self.too_little() and self.hinted:
                return (f"the scan fits the layout where it was said to be made ({where}), but the walls it saw fit too "
                        "little to accept it there (a noisy scan: walls missing, grown or cluttered): --force takes "
                        "the best placement there")
            if self.too_little():
                places = "at " + where if len(self.alternatives) == 1 else f"in {len(self.alternatives)} places ({where})"
                return (f"the scan fits the layout {places}{self.full_list_note()}, but too little of it to tell its "
                        f"place from any other of its shape (one room alone fits every room like it): choose with "
                        f"{CHOOSE}, or --force to take the best")
            choose = (HINTED_CHOOSE if self.hinted else
                      f"{CHOOSE} or --rotation DEG [TOL]")  # told where: which way round, or nearer
            return (f"{len(self.alternatives)} placements fit the layout about equally well ({where})"
                    f"{self.full_list_note()}: choose with {choose}, or --force to take the best")
        if self.status == "rejected":
            judged = "; ".join(f"{_place(p)} at {p['rotation_deg']:.0f} deg, score {p['score']:.2f}"
                               for p in self.placements_judged())
            return (f"the alignment to the layout was rejected (verdict score {self.score:.2f}, forward fitness "
                    f"{self.fitness_forward:.2f}, reverse {self.fitness_reverse:.2f}): the scan may not belong to this "
                    "layout, or too little of it fits (a noisy scan of one room)"
                    + (f"; the best placements judged: {judged}" if judged else "")
                    + ("; --force takes the best placement where it was said to be made, and --rotation DEG which "
                       "way round: a room turned in place fits about as well" if self.hinted else
                       "; if you know where it was made, --near X Y --force or --room NAME --force (the room "
                       "scanned, as the plan names it) takes the best placement there (--force alone the best "
                       "anywhere), and --rotation DEG which way round: a room turned in place fits about as well"))
        return None

    def name_places(self, room_at) -> None:
        """Say in each placement judged and listed which room its middle lands in: ``room_at(x, y)`` (layout
        metres) gives the room's name, or None."""
        for p in [h["placement"] for h in self.hypotheses if "placement" in h] + self.alternatives:
            if (room := room_at(p["x"], p["y"])) is not None:
                p["room"] = room

    def placements_judged(self, most: int = 4) -> list[dict]:
        """Up to ``most`` of the placements the verdict judged, this alignment's own first, then by score, each a
        different answer from every one before it (:func:`meshmap.align.verdict.distinct_answers`): where else, or which
        way round, the scan may go."""
        given = self.parameters.get("verdict", {})
        cfg = VerdictConfig(**{k: given[k] for k in ("distinct", "distinct_angle") if k in given})
        judged, own = [h["placement"] for h in self.hypotheses if "placement" in h], self.own_placement()
        order = sorted(range(len(judged)), key=lambda i: (judged[i] is not own, -judged[i]["score"]))  # its own first
        return [judged[i] for i in distinct_answers(judged, order, cfg, most)]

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
            "status": self.status,
            "accepted": self.accepted,
            "verdict": {"score": self.score, "terms": self.terms},
            "alternatives": self.alternatives,
            "hinted": self.hinted,
            "unhinted": self.unhinted,
            "hypotheses": self.hypotheses,
            "ascents": self.ascents,
            "nonrigid": self.nonrigid,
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
            similarity = _array(data["similarity"], "similarity", (3, 3))
            if not np.allclose(similarity[2], [0, 0, 1]) or abs(np.linalg.det(similarity[:2, :2])) < 1e-12:
                raise ValueError("similarity is not an invertible 2D transform")
            nodes = _array(data["warp"]["nodes"], "warp nodes", (-1, 2))
            displacements = _array(data["warp"]["displacements"], "warp displacements", nodes.shape)
            if len(nodes) < 3:
                raise ValueError(f"the warp needs at least 3 nodes, got {len(nodes)}")
            control_points = _array(data["control_points"]["source"], "control points", (-1, 2))
            if len(control_points) > len(nodes):
                raise ValueError(f"{len(control_points)} control points but only {len(nodes)} warp nodes")
            shapes = [tuple(int(v) for v in data[k]) for k in ("src_shape", "dst_shape")]
            if any(len(sh) != 2 or min(sh) < 1 for sh in shapes):
                raise ValueError(f"src_shape and dst_shape must be two positive integers, got {shapes}")
            try:
                warp = PiecewiseAffine(nodes, displacements)
            except ValueError as exc:
                raise ValueError(f"the warp nodes have no triangulation ({exc})") from None
            triangles = _array(data["warp"]["triangles"], "warp triangles", (-1, 3))
            if not np.array_equal(_canonical(triangles), _canonical(warp.tri.simplices)):
                # four cocircular nodes split the other way (Qhull's, before meshmap triangulated with OpenCV)
                # is the same warp's Delaunay triangulation too: kept as saved, the file maps as it did
                saved = triangles.astype(int)
                if not (np.array_equal(saved, triangles) and is_delaunay(nodes, saved, warp.tri.simplices)):
                    raise ValueError("the warp triangles are not the Delaunay triangulation of its nodes")
                warp = PiecewiseAffine(nodes, displacements, saved)
            return cls(
                similarity=similarity,
                warp=warp,
                control_points=control_points,
                fitness_forward=float(data["fitness"]["forward"]),
                fitness_reverse=float(data["fitness"]["reverse"]),
                accepted=bool(data["accepted"]),
                src_shape=shapes[0],
                dst_shape=shapes[1],
                inputs=data.get("inputs", {}),
                timings=data.get("timings", {}),
                parameters=data.get("parameters", {}),
                hypotheses=data.get("hypotheses", []),
                ascents=data.get("ascents", []),
                nonrigid=data.get("nonrigid", {}),
                status=_status(data),
                score=float(data.get("verdict", {}).get("score", float("nan"))),
                terms=dict(data.get("verdict", {}).get("terms", {})),
                alternatives=list(data.get("alternatives", [])),
                hinted=bool(data.get("hinted", False)),
                unhinted=dict(data.get("unhinted", {})),
            )
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            what = f"missing {exc}" if isinstance(exc, KeyError) else " ".join(str(exc).split())
            raise MeshmapError(path, f"broken {FORMAT} file ({what})") from None


STATUSES = ("accepted", "ambiguous", "rejected")


def _status(data: dict) -> str:
    """The file's status; files from before it existed have only ``accepted``."""
    accepted = bool(data["accepted"])
    status = data.get("status", "accepted" if accepted else "rejected")
    if status not in STATUSES or (status == "accepted") != accepted:
        raise ValueError(f"status {status!r} with accepted {accepted} (status is one of {', '.join(STATUSES)}, "
                         "accepted is true exactly when it is 'accepted')")
    return status


def _canonical(triangles: np.ndarray) -> np.ndarray:
    """Triangles as a sorted list of sorted vertex triples, to compare triangulations."""
    t = np.sort(np.asarray(triangles).astype(np.int64), axis=1)
    return t[np.lexsort(t.T[::-1])]


def _array(value, what: str, shape: tuple[int, ...]) -> np.ndarray:
    """``value`` as a finite float array of ``shape`` (-1: any length), else ValueError naming ``what``."""
    try:
        a = np.asarray(value, float)
    except (TypeError, ValueError):
        raise ValueError(f"{what}: not an array of numbers") from None
    if a.ndim == 1 and a.size == 0 and len(shape) == 2 and shape[0] == -1:
        a = a.reshape(0, shape[1])
    if a.ndim != len(shape) or any(n not in (-1, m) for n, m in zip(shape, a.shape)):
        want = " x ".join("N" if n == -1 else str(n) for n in shape)
        raise ValueError(f"{what}: expected {want}, got shape {' x '.join(map(str, a.shape)) or 'scalar'}")
    if not np.isfinite(a).all():
        raise ValueError(f"{what}: not finite")
    return a


def _place(p: dict) -> str:
    """Where a placement puts the scan's middle: "(x, y) m", and "in ROOM" when that is in a named room."""
    return f"({p['x']:.1f}, {p['y']:.1f}) m" + (f" in {p['room']}" if p.get("room") else "")
