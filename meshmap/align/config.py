"""Parameters of the alignment, in metres of the layout unless said otherwise (paper, sec. III-IV)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

# the verdict's terms (:class:`meshmap.align.verdict.Terms`), in the order of ``VerdictConfig.weights``
TERMS = ("forward", "reverse", "contradiction", "explained", "distortion", "area", "evidence", "bounds")
REVERSE, EVIDENCE, BOUNDS = (TERMS.index(t) for t in ("reverse", "evidence", "bounds"))


@dataclass(frozen=True)
class SearchConfig:
    """Global stage: correlative search over rotations x scales x all translations."""

    scale_range: tuple[float, float] = (0.5, 2.0)  # relative to the resolutions' ratio, where it may be off: a
    # raster plan's resolution is an estimate (Halmstad's, taken as 0.02 m/px, are 0.83 and 1.16 of their scans')
    known_scale_range: tuple[float, float] = (0.87, 1.15)  # ... and where the plan's own units give its size
    # (``Layout.scale_known``: a DXF, an SVG in cm or on a physical page): a metric scan fits it at scale 1 but
    # for the scan's drift (phones' VIO a few %) and the drawing's accuracy (printed dimensions agree to 10 %),
    # and a room scanned alone can no longer take a room of half or twice its size
    coarse_cell: float = 0.32  # m, cell of the exhaustive FFT level
    sigma: float = 1.0  # m, fitness neighbourhood of the search (the paper's sigma_f)
    free_weight: float = 1.0  # score = walls' fitness - free_weight * share of sensor free space off the layout's
    angle_step: float = 2.0  # degrees, around each dominant-orientation hypothesis
    angle_span: float = 4.0  # degrees searched either side of each hypothesis
    scale_step: float = 0.05  # relative step between scales (log-spaced)
    max_orientations: int = 8  # rotation hypotheses from the orientation spectra (mod 180 deg): a rectangular
    # floor has 2 peaks, a five-fold symmetric one 5 (each of its 5 rotations is a placement)
    orientation_cell: float = 0.05  # m: maps finer than this are read at it for their wall orientations ...
    orientation_blur: float = 0.075  # m: ... both blurred by this (a slanted wall's staircase of pixels on a
    # plan drawn at 0.02 m/px, blurred 1.5 px, drew orientations along the axes)
    orientation_clip: float = 0.35  # the layout's orientation spectrum clipped at this share of its peak: which
    # orientations its walls take, not how much of each (lines along the page's axes hid a five-fold floor's)
    peaks: int = 4  # translations kept per angle and scale: the best and local maxima within `alike` of it,
    # none within `distinct` of a better one
    hypotheses: int = 8  # best coarse hypotheses refined at full resolution (Halmstad: the right one ranks 0 or 1)
    max_hypotheses: int = 32  # ... and up to this many in all when they score within `alike` of the best (a
    # room alone fits every room of its size: each is refined, judged and listed)
    likely: int = 3  # ... and the best coarse hypotheses within `known_scale_range` of the resolutions' ratio, where
    # a metric scan's scale lies when the plan's resolution is right, kept besides (when they differ from those)
    alike: float = 0.05  # share of the best coarse score: look-alike rooms score within 1-3 %, a floor's next
    # best place 5-15 % below (Halmstad)
    refine_sigmas: tuple[float, ...] = (0.5, 0.25, 0.1)  # m, coarse-to-fine similarity refinement, the last
    # near a sensor wall's spread (0.25 m leaves generated floors 1-2 cm off where their truth is 2 cm)
    wall_band: float = 0.1  # m of the sensor map: the last refinement fits the occupied cells this close to its
    # free space (both cells straddling a wall's face at 0.05 m/px), not clutter or the far side of thick walls
    wall_middle: float | None = 0.15  # m: ... each moved to the middle of its wall's band of cells this close
    # (``OptimizeConfig.wall_middle``): depth noise spreads a wall's hits to either side of its surface, so the
    # face next to free space stands in front of it and a room's faces make the room look small (degraded small
    # scans came out 2-4 % large); None fits the faces
    sided: bool = False  # True: the last refinement matches each wall cell the sensor saw to the layout's faces
    # looking its way only (``fitness.sided_face_distance``): a partition's two faces, 0.1 m apart, pull a wall's
    # band of cells onto its middle, and refined from the truth the 24 rooms of rooms.py's flats scanned alone came
    # out 0.3-5 % large, 0.074 m off in the median (sided: 0.026 m, their truth 0.023 m). Not the default: held
    # out at known scale it accepted a wrong flat (a part scan placed as exactly in another flat), and rooms.py
    # lists or accepts 78 rooms' own against 85, the verdict having been fitted on rooms placed large (README,
    # *Every room alone*)
    sided_answer: bool = True  # the placement the verdict chose (whatever its status) refined once more as
    # ``sided`` refines every one: it is judged as the verdict's bars were fitted, on placements matched to either
    # face, and the answer given then sits on the faces its walls look from
    thin_wall: float = 0.07  # m of the layout, rounded to whole pixels (4 at 0.02 m/px: walls up to 0.08 m): a
    # wall this thin is a line drawn for the whole wall, one surface seen from both rooms, both its faces matched
    # from either side (Halmstad's plans: 0.04-0.06 m lines)
    free_core: float | None = 0.32  # m of the sensor map (a coarse cell): the free space scored is the inside of
    # the sensor's own walls closed by this, opened by twice this and grown back by twice this over its rim
    # (``global_search.walled_in``): not what leaked beyond them through windows and glass; None scores it all
    pinhole: float = 0.1  # m of the sensor map: gaps in a ragged wall this narrow still stop a ray
    distinct: float = 1.0  # m, hypotheses placing the sensor within this of a better one are dropped
    ambiguity: float = 0.9  # hypotheses scoring at least this fraction of the best also get the nonrigid stage
    keep: int = 3  # best refined hypotheses kept (listed in ALIGNMENT.json); see ambiguity
    max_keep: int = 12  # ... and up to this many in all when they score within 1 - `ambiguity` of the best
    max_points: int = 2000  # occupied sensor cells used by the refinement
    coarse_points: int = 1000  # ... of which the coarser refinements climb on a share, the finest sigma over theirs,
    # but no fewer than this (all a room alone has; scored on all of them): smoother maps need fewer points

    def scale_bounds(self, nominal: float) -> tuple[float, float]:
        """The scales searched (``scale_range``) of a map whose resolutions' ratio is ``nominal``."""
        return nominal * self.scale_range[0], nominal * self.scale_range[1]

    def for_layout(self, scale_known: bool) -> "SearchConfig":
        """The search of a layout whose scale is known (``known_scale_range`` searched) or not (``scale_range``)."""
        return replace(self, scale_range=self.known_scale_range) if scale_known else self


@dataclass(frozen=True)
class PointsConfig:
    """Control points X: Good Features to Track on the sensor map's occupied cells."""

    max_points: int = 600  # K
    min_distance: float = 0.4  # m between control points (sensor metres)
    band: float = 0.06  # m, occupied cells this close to free space are walls seen by the sensor
    quality: float = 0.01  # cv2.goodFeaturesToTrack qualityLevel
    block_size: int = 5  # px


@dataclass(frozen=True)
class OptimizeConfig:
    """Nonrigid stage: coherent gradient ascent on the layout's fitness map (Alg. 1)."""

    sigma_f: tuple[float, ...] = (1.0, 0.15)  # m, fitness neighbourhood sigma_f of successive ascents, each from
    # where the last ended: the paper's 1 m reaches walls the similarity left far off, but so wide a neighbourhood
    # is a least-squares pull, which furniture and clutter in front of the walls bias by cm; the last, near the
    # spread of a sensor's wall cells, fits the walls alone
    sigma_n: float = 8.0  # m, coherency neighbourhood sigma_n
    step: float = 1.5  # gradient-ascent step in units of sigma_f^2: motion = step sigma_f^2 grad M_f; stable below 2
    wall_middle: float | None = 0.15  # m: each control point is first moved to the mean of the sensor's occupied
    # cells this close that face the same free space, the middle of its wall's band of cells: where the surface
    # is, which the layout's face is. The corners lie on the cells next to free space, which stops a cell or more
    # in front of the surface (its hits spread around it); None leaves them there
    min_motion: float = 1e-3  # m, min_motion (1 cm in the 1 m ascent left Halmstad at 0.174 m RMS, not 0.164)
    counterpart: tuple[float | None, ...] = (0.3, 0.15)  # m, one per ascent: control points still farther than
    # this from every layout wall after it have no counterpart in the layout (furniture, glass, noise) and are
    # dropped before it is run again (and from every later one); None keeps them all
    max_iteration: int = 2000  # max_iteration: an ascent on a wrong building may never settle (a 100 m floor's
    # ascents on a small lab's plan hit 10 000 in 12 of 16: 1.5 minutes); right ones end within 600 (E5 230),
    # but for a few noisy maps' first, 1 m ascent (up to 4000, still moving a mm per step)
    folds: int = 4  # the warp is cross-validated: each fold of the control points is held out of one more ascent,
    # in which it only follows its neighbours, and says whether the warp brought it closer to the layout's walls
    # (distances capped at ``counterpart``) than the similarity; below 2 the warp is always kept
    agreement: float = 0.5  # m: ... where the warp kept puts a held-out point farther than this from where its
    # fold's ascent did, that check says nothing about it and the point counts as having lost its wall: an ascent
    # pulled by clutter can drift metres along the walls, and each fold's differently; on real maps (E5) the folds'
    # ascents end up to 0.3-0.5 m from the whole one's, and 0.3 m dropped warps that helped there
    region: float | None = 2.0  # m: the warp is kept where the held-out points within about this came closer,
    # the similarity elsewhere; None decides for the whole map at once


@dataclass(frozen=True)
class VerdictConfig:
    """Sec. IV-A extended: the terms of :class:`meshmap.align.verdict.Terms`, a linear score and the rules.

    The weights and both thresholds are fitted by ``benchmarks/heldout.py`` on every building
    it has (E5, HIH, the ipa plans, generated floors), which reports each building with
    them fitted on the others only.
    """

    sigma: float = 0.1  # m of the sensor map
    distortion_floor: float = 0.05  # m added to the warp's motion before its log10: smaller motions are noise
    tolerance: float = 0.3  # m of the sensor map: free cells farther from layout free space contradict it,
    # walls closer to a layout wall are explained
    # forward, reverse, contradiction, explained, distortion, area, evidence, bounds (TERMS); fitted on all buildings
    weights: tuple[float, ...] = (0.0, 0.2619, 0.0, 0.4467, -0.0571, 0.0, 0.2343, 0.0)  # forward, contradiction and
    # area came out against their meaning (they add nothing the others do not) and were left out. Kept since
    # specks are left out (the bars refitted): refitted, they weigh the warp's distortion twice and the forward
    # fitness in, refuse 5 of E5's 28 maps held out and still accept a wrong one (``heldout.py``, README). The
    # bounds weigh in the fit alone (:meth:`fit`): regressed into the score beside the others they take the reverse
    # fitness's weight, and held out a wrong flat was accepted (flat_1's part scan in flat_5)
    threshold: float = 1.0255  # accept when the score exceeds this (and no distinct placement comes close): the
    # lowest bar accepting no wrong placement, plus the margin a building left out of the fit needs (refitted on
    # all buildings when the search began scoring the free space within the scan's walls: 1.0251 before) ...
    fit_threshold: float = 0.7028  # ... ambiguous when only the fit (:meth:`fit`: the score without its evidence,
    # walls missed forgiven) exceeds this: it fits, but so might others; rejected when neither does
    hint_threshold: float = 0.6825  # with --near or --room a placement that fits is accepted when the fit of the walls the
    # sensor saw (``fit(seen=True)``) exceeds this: the fit bar before missed walls were forgiven (fitted then by
    # heldout.py, kept). A hint says where, not that a placement turned or stretched in that room is right because
    # the walls that would refute it were not seen (rooms.py: two offices of a row, none of whose placements judged
    # was right, were accepted 6.6 m off with the forgiving fit)
    # both bars where the plan's units give its size (``Layout.scale_known``: an SVG, a DXF), the weights kept,
    # fitted by ``benchmarks/heldout.py --known-scale`` on the generated and ipa buildings aligned so: there a
    # placement of another building can no longer take a room of half or twice its size, but a flat scanned at
    # its own scale fits another flat's rooms of that size (with last round's weights the bars above accepted
    # 2 wrong flats of those 168 cases). The accepting bar refitted on all of them when the search began scoring
    # the free space within the scan's walls: it finds flat_1's degraded part scan a place in flat_4 scoring 1.0262,
    # which the bar before (1.0262) accepted by its fifth decimal
    known_threshold: float = 1.0333
    known_fit_threshold: float = 0.684
    known_hint_threshold: float = 0.7005
    ambiguity: float = 0.5  # another placement more than `distinct` from the best, scoring within this share of
    # the way from the threshold to the best score ...
    ambiguity_margin: float = 0.08  # ... or within this of the best, makes the answer ambiguous
    distinct: float = 1.0  # m (layout) ...
    distinct_angle: float = 10.0  # ... or degrees: placements this far apart are different answers
    max_points: int = 20_000  # occupied cells sampled for each fitness

    def for_layout(self, scale_known: bool) -> "VerdictConfig":
        """The verdict of a layout whose scale is known (the ``known_`` bars) or not."""
        return replace(self, threshold=self.known_threshold, fit_threshold=self.known_fit_threshold,
                       hint_threshold=self.known_hint_threshold) if scale_known else self

    def score(self, terms) -> float:
        """w . terms (a :class:`~meshmap.align.verdict.Terms` or its vector): how well and how much of the scan fits."""
        v = terms.vector() if hasattr(terms, "vector") else terms
        return float(sum(w * t for w, t in zip(self.weights, v)))

    def fit(self, terms, seen: bool = False) -> float:
        """How well the placement fits, however little of a scan that is (a room alone fits as well as a floor):
        the score without its evidence, and with the reverse fitness's weight on the bounds instead (a layout
        wall the sensor did not see is no misfit, one across the floor it saw is). ``seen``: the fit of the walls
        the sensor saw, the reverse fitness kept."""
        v = np.asarray(terms.vector() if hasattr(terms, "vector") else terms, float)
        w = np.array(self.weights, float)
        if not seen:
            w[BOUNDS] += w[REVERSE]
            w[REVERSE] = 0.0
        w[EVIDENCE] = 0.0
        return float(w @ v)


@dataclass(frozen=True)
class AlignConfig:
    search: SearchConfig = field(default_factory=SearchConfig)
    points: PointsConfig = field(default_factory=PointsConfig)
    optimize: OptimizeConfig = field(default_factory=OptimizeConfig)
    verdict: VerdictConfig = field(default_factory=VerdictConfig)
    nonrigid: bool = True  # False: the global similarity only
    speck: float = 0.3  # m of the sensor map: its occupied pieces spanning less than this either way are specks
    # (depth outliers, passers-by), not walls, and are aligned as unknown

    def for_layout(self, scale_known: bool) -> "AlignConfig":
        """The alignment of a layout whose scale is known or not: its search range and its verdict's bars."""
        return replace(self, search=self.search.for_layout(scale_known), verdict=self.verdict.for_layout(scale_known))
