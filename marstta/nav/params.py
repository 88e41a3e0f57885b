"""Settings of the navigation loop (:mod:`marstta.nav.navigator`), in one frozen object."""

from __future__ import annotations

from dataclasses import dataclass, field

from marstta.core.validation import integer_at_least, positive, unit_interval
from marstta.planners import PlannerParams
from marstta.planners.margins import PlanningMargins
from marstta.tta import TTAParams

from .follower import FollowerParams
from .pursuit import PursuitParams


@dataclass(frozen=True)
class NavigatorParams:
    """Settings of the navigation loop (reasons, modes and recovery: module docstring).

    ``planner`` a name of :func:`marstta.planners.available_planners`; ``semantic``
    True plans on the TTA-GEP cost with terrain classes, False on geometry alone.
    ``tta`` the thresholds, weights and class costs of the cost; the features come with
    the env's perceived map, and are recomputed when ``tta``'s ``window_m`` or
    ``min_valid_fraction`` differ from the map's analysis. The rover (footprint, R_mr) is
    the env's: :meth:`Navigator.reset` puts ``env.rover`` into ``planner_params`` and
    ``pursuit``.
    ``attitude_radius_m`` 3.0: the eq 11 limit (the slope a cell may have at the
    rover's current pitch and roll) applies within this distance of the rover, where
    that attitude holds; beyond it the cost is that of zero attitude. The ground under
    the rover's footprint (plus ``clear_margin_m``) at the start and at the goal is never
    impassable to the planner: the rover is already there.
    ``inflate_m``: impassable cells grow by this radius before planning, the usual
    configuration-space inflation for planners that treat the rover as a point
    (classical A*); None means half the rover width for ``astar`` and 0 for planners
    that check the footprint themselves (hybrid A*).
    ``margins`` (:class:`marstta.planners.margins.PlanningMargins`): the clearance band
    beside impassable ground and its decaying cost, so that paths keep a margin for the
    follower's tracking error where there is room (a footprint that only just clears
    sand puts a wheel in it), and the steering reserve: plans curve at most
    ``1 - steer_reserve`` of the rover's largest curvature, so that the follower keeps
    steering in hand on the tightest arcs (a plan at full lock leaves none, and the
    rover, which understeers on loose ground, drifts to the outside of the turn). Not
    part of the paper's method: ``hybrid_gep_fwd`` plans without either, at R_mr.
    ``final_approach_m`` 3.0: closer than this to the goal, with a rover-wide band to the
    goal free of impassable cells and the goal outside the turning circles, the rover
    stops planning and drives the single arc through the goal (forward when the goal is
    ahead, backward when behind and ``reverse``). Hysteresis: it stays in this mode
    within twice the distance while the centre line to the goal is free, so that a band
    grazing one impassable cell does not toggle it. A goal inside a turning circle is
    left to the plan (with reverse legs, a turn in a few moves).
    ``blind_radius_m`` 2.0: the mast cannot see the ground this close to the rover (its
    lowest ray meets the ground about 1.5 m from the mast; the deck hides the ground
    behind to about 1.7 m from the centre), so reverse legs may cross unseen ground
    within it; farther out they keep to ground the Navcam has mapped.
    ``planner_params`` limit each search by expansions (300 000), not by time, so
    that an episode is the same on a loaded machine; the 60 s time limit is a guard.
    ``pursuit`` the geometry of the path follower, ``follower`` its slip estimate and
    compensation (:mod:`marstta.nav.follower`).
    ``keep_margin`` 0.1 also decides a map update: the Navcam map changed, and the plan
    is searched again only when the path ahead is blocked or its cost per metre rose by
    more than this share since it was last scored.
    ``attitude_limit_deg`` 10 (the paper's slope threshold) for ``attitude_time_s`` 1.0:
    a roll or pitch beyond it for that long stops the rover and backs it down its track
    (recovery ``back_down``) before eq 11 closes the map around it.
    ``retrace_max_m`` 6.0: a rover that stands on impassable ground (start occupied)
    retraces its track at most this far to the newest pose whose footprint was clear,
    and ``retrace_beyond_m`` 0.5 past it.
    """

    planner: str = "hybrid_astar"
    semantic: bool = True
    reverse: bool = True
    tta: TTAParams = field(default_factory=TTAParams)
    planner_params: PlannerParams = field(default_factory=lambda: PlannerParams(
        max_expansions=300_000, max_time_s=60.0, goal_tolerance_m=0.4,
        goal_tolerance_yaw_deg=180.0))
    pursuit: PursuitParams = field(default_factory=PursuitParams)
    follower: FollowerParams = field(default_factory=FollowerParams)
    replan_distance_m: float = 3.0
    keep_margin: float = 0.1
    detour_ratio: float = 2.0
    max_deviation_m: float = 1.0
    stall_time_s: float = 10.0
    stall_fraction: float = 0.25
    attitude_radius_m: float = 3.0
    clear_margin_m: float = 0.3
    inflate_m: float | None = None
    margins: PlanningMargins = field(default_factory=PlanningMargins)
    blind_radius_m: float = 2.0
    final_approach_m: float = 3.0
    backout_m: float = 2.0
    max_backouts: int = 3
    attitude_limit_deg: float = 10.0
    attitude_time_s: float = 1.0
    retrace_max_m: float = 6.0
    retrace_beyond_m: float = 0.5
    widen_factor: int = 4
    retry_after_s: float = 2.0
    give_up_after: int = 3

    def __post_init__(self) -> None:
        for name in ("replan_distance_m", "max_deviation_m", "stall_time_s",
                     "attitude_radius_m", "clear_margin_m", "blind_radius_m",
                     "final_approach_m", "backout_m", "retry_after_s", "attitude_limit_deg",
                     "attitude_time_s", "retrace_max_m", "retrace_beyond_m"):
            positive(name, getattr(self, name))
        unit_interval("keep_margin", self.keep_margin)
        unit_interval("stall_fraction", self.stall_fraction)
        if not isinstance(self.follower, FollowerParams):
            raise ValueError(f"follower must be a FollowerParams, got {self.follower!r}")
        if not isinstance(self.margins, PlanningMargins):
            raise ValueError(f"margins must be a PlanningMargins, got {self.margins!r}")
        if not positive("detour_ratio", self.detour_ratio) >= 1.0:
            raise ValueError(f"detour_ratio must be >= 1, got {self.detour_ratio}")
        if self.inflate_m is not None and not self.inflate_m >= 0:
            raise ValueError(f"inflate_m must be >= 0 or None, got {self.inflate_m!r}")
        if not isinstance(self.reverse, bool):
            raise ValueError(f"reverse must be a bool, got {self.reverse!r}")
        integer_at_least("max_backouts", self.max_backouts, 0)
        integer_at_least("widen_factor", self.widen_factor, 1)
        integer_at_least("give_up_after", self.give_up_after, 1)
