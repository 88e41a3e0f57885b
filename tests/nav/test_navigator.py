"""The navigator: its cost map, and the failure cases of the closed loop it must handle
(each test names the behaviour it guards)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from kinematic import RES, bicycle_step, drive, fake_env, obs_at

from marstta.core.classes import TerrainClass
from marstta.core.grid import ELEVATION, LABEL
from marstta.core.rover import RoverSpec
from marstta.envs.perception import GroundTruthMap
from marstta.envs.terrain import Terrain
from marstta.nav import Navigator, NavigatorParams
from marstta.nav.agents import PAPER_MARGINS
from marstta.nav.navigator import MODES, REASONS
from marstta.nav.replan_policy import ProgressMonitor
from marstta.tta import TTAParams, gep_cost, terrain_features

START = (3.0, 3.0, 0.0)


def block_env(rover: RoverSpec | None = None):
    """20 m of flat soil with a 0.3 m block; the goal a quarter circle of 8 m radius to the
    left of :data:`START`."""
    h = np.zeros((200, 200))
    h[145:155, 145:155] = 0.3
    return fake_env(h, (11.0, 11.0), rover)


def wall(h: np.ndarray, x0, x1, y0, y1, height=0.5) -> None:
    """Raise the cells of [x0, x1) x [y0, y1) (m) by ``height``: impassable by step."""
    h[int(y0 / RES):int(y1 / RES), int(x0 / RES):int(x1 / RES)] = height


def events(nav, **match):
    return [e for e in nav.stats()["events"] if all(e[k] == v for k, v in match.items())]


def test_the_navigator_analyses_with_its_own_window():
    wide = TTAParams(window_m=1.5)
    navs = {}
    for name, tta in (("default", TTAParams()), ("wide", wide)):
        nav = Navigator(replace(NavigatorParams(), tta=tta, margins=PAPER_MARGINS))
        nav.reset(block_env(), obs_at(START), {})
        navs[name] = nav.costs.cost_map(0.0, 0.0)
    env = block_env()
    grid = env.perception.grid
    expect = gep_cost(terrain_features(grid[ELEVATION], RES, params=wide), grid[LABEL], wide)
    # the band where a footprint would put the rover's centre within the env's map
    # margin (1 m) is impassable: the margin less half the rover's width
    band = int(np.ceil((env.map_margin_m - env.rover.width_m / 2) / RES - 1e-9))
    assert 0 < band < 10
    inner = np.s_[band:-band, band:-band]
    np.testing.assert_array_equal(navs["wide"][inner], expect[inner])
    np.testing.assert_array_equal(navs["default"][inner], grid["cost"][inner])
    for nav in navs.values():
        assert (nav[:band] >= 1.0).all() and (nav[:, -band:] >= 1.0).all()
    assert (navs["default"][inner] < 1.0).any()
    # the step of a wider window reaches farther from the block
    assert (navs["wide"][inner] >= 1.0).sum() > 1.5 * (navs["default"][inner] >= 1.0).sum()


def test_the_clearance_band_raises_the_cost_near_impassable_cells_only():
    env = block_env()
    nav = Navigator()
    nav.reset(env, obs_at(START), {})
    m = nav.params.margins
    cost, base = nav.costs.cost_map(0.0, 0.0), env.perception.grid["cost"]
    blocked = base >= 1.0
    right = int(np.flatnonzero(blocked[150, 100:-20]).max()) + 100  # the block's right edge
    half = env.rover.width_m / 2
    inside = int(round((half + m.clearance_m / 2) / RES))  # the side inside the band
    assert cost[150, right + inside] == pytest.approx(m.clearance_cost)
    past = 0.2  # the side 0.2 m past the band: on the decay
    decay = int(round((half + m.clearance_m + past) / RES))
    assert cost[150, right + decay] >= m.decay_cost * (1 - past / m.decay_m) - 1e-3
    assert base[150, right + decay] < cost[150, right + decay] < m.clearance_cost
    clear = int(round((half + m.clearance_m + m.decay_m + 0.2) / RES))  # beyond: untouched
    assert cost[150, right + clear] == base[150, right + clear]
    inner = np.s_[10:-10, 10:-10]
    assert ((cost[inner] >= 1.0) == blocked[inner]).all()  # nothing passable was closed


def test_the_plan_is_for_the_env_rover():
    rover = RoverSpec(min_turn_radius_m=8.0)
    nav = Navigator()
    nav.reset(block_env(rover), obs_at(START), {})
    path = nav.path
    assert path is not None and len(path) > 2
    ds = np.hypot(*np.diff(path[:, :2], axis=0).T)
    turn = np.abs(np.angle(np.exp(1j * np.diff(path[:, 2]))))
    assert (turn[ds > 1e-6] / ds[ds > 1e-6]).max() <= 1.001 / rover.min_turn_radius_m


def test_the_record_explains_every_replan():
    env = block_env()
    nav = Navigator()
    trace = drive(nav, env, START, 800)
    assert np.hypot(*(env.goal - trace[-1, :2])) < 0.5
    record = nav.stats()["events"]
    assert record[0]["reason"] == "start" and record[0]["result"] == "new"
    for e in record:
        assert e["reason"] in REASONS
        assert e["result"] in ("new", "kept", "failed", "backout", "approach")
        if e["result"] in ("new", "kept"):
            assert e["mode"] in MODES and e["expansions"] > 0
    assert nav.stats()["replans"] == sum(e["result"] in ("new", "kept", "failed")
                                         for e in record)


def test_a_valid_plan_is_kept_unless_a_much_better_one_appears():
    """Periodic replans on an unchanged map keep the plan (an equal new plan used to
    replace it); a map update that opens a shorter way searches nothing (the path ahead
    costs no more), and the next periodic replan takes the shorter way."""
    h = np.zeros((200, 300))
    wall(h, 14.0, 15.0, 0.0, 16.0)  # a wall across the way, open at the top
    env = fake_env(h, (27.0, 5.0))
    nav = Navigator()
    nav.reset(env, obs_at((3.0, 5.0, 0.0)), {})
    first = nav.path
    assert first[:, 1].max() > 15.5  # around the top of the wall
    pose = np.array([3.0, 5.0, 0.0])
    for _ in range(120):  # past one replan distance
        pose = bicycle_step(pose, nav.act(obs_at(pose), {}), env.rover)
    assert events(nav, reason="distance", result="kept")
    assert nav.path is first
    # the wall falls: the map changes, and the straight way is much cheaper
    grid_map = env.perception
    flat = GroundTruthMap(Terrain(height=np.zeros_like(h), labels=grid_map.grid[LABEL],
                                  resolution=RES), RES)
    grid_map.grid, grid_map.features = flat.grid, flat.features
    grid_map.version += 1
    plans = len(nav.events)
    pose = bicycle_step(pose, nav.act(obs_at(pose), {}), env.rover)
    assert len(nav.events) == plans and not events(nav, reason="map_update")
    for _ in range(80):  # to the next replan distance
        pose = bicycle_step(pose, nav.act(obs_at(pose), {}), env.rover)
        if nav.path is not first:
            break
    assert events(nav, reason="distance", result="new")
    assert nav.path[:, 1].max() < 12.0  # heads for the goal, not round the wall


def test_a_map_update_that_raises_the_cost_ahead_replans():
    """A wall appears just beside the line ahead: not on it (nothing is blocked), but the
    line now runs in the wall's clearance band, so the path ahead costs more per metre
    and the map update searches again."""
    h = np.zeros((200, 300))
    env = fake_env(h, (27.0, 5.0))
    nav = Navigator()
    nav.reset(env, obs_at((3.0, 5.0, 0.0)), {})
    wall(h, 8.0, 20.0, 5.9, 8.0)
    grid_map = env.perception
    walled = GroundTruthMap(Terrain(height=h, labels=grid_map.grid[LABEL], resolution=RES),
                            RES)
    assert (walled.grid["cost"][50, :] < 1.0).all()  # the line itself stays passable
    grid_map.grid, grid_map.features = walled.grid, walled.features
    grid_map.version += 1
    nav.act(obs_at((3.5, 5.0, 0.0)), {})
    assert events(nav, reason="map_update")
    assert not events(nav, reason="blocked")


def test_a_map_update_that_blocks_the_path_ahead_replans():
    h = np.zeros((200, 300))
    env = fake_env(h, (27.0, 5.0))
    nav = Navigator()
    nav.reset(env, obs_at((3.0, 5.0, 0.0)), {})
    assert np.abs(nav.path[:, 1] - 5.0).max() < 0.5
    wall(h, 14.0, 15.0, 0.0, 12.0)
    grid_map = env.perception
    blocked = GroundTruthMap(Terrain(height=h, labels=grid_map.grid[LABEL], resolution=RES),
                             RES)
    grid_map.grid, grid_map.features = blocked.grid, blocked.features
    grid_map.version += 1
    nav.act(obs_at((3.5, 5.0, 0.0)), {})
    assert events(nav, reason="blocked", result="new")
    assert nav.path[:, 1].max() > 11.5


def test_shunting_along_a_planned_turn_is_progress_not_a_stall():
    """A 3.5 m corridor, the rover across it and the goal along it: the plan turns with
    reverse legs. Net displacement stays small for longer than the stall window, so the
    old displacement rule called it a stall; progress along the path does not."""
    h = np.full((300, 80), 0.5)
    h[:, 22:57] = 0.0  # the corridor: x in [2.2, 5.7) m
    env = fake_env(h, (4.0, 24.0))
    nav = Navigator()
    trace = drive(nav, env, (4.0, 4.0, 0.0), 3000)
    assert np.hypot(*(env.goal - trace[-1, :2])) < 0.5
    assert max(e["cusps"] for e in nav.stats()["events"]) >= 2
    assert not events(nav, reason="stall")


def test_progress_monitor():
    steps = 50  # 10 s at 0.2 s
    shunting = ProgressMonitor(steps, 0.25)
    slipping = ProgressMonitor(steps, 0.25)
    waiting = ProgressMonitor(steps, 0.25)
    for k in range(200):  # half the distance asked for comes along the path: progress
        assert not shunting.stalled(0.01 * k, 0.02)
        assert not waiting.stalled(0.0, 0.0)  # nothing asked: no stall
    assert not any(slipping.stalled(0.1 * math.sin(k), 0.05) for k in range(steps))
    assert slipping.stalled(0.0, 0.05)  # a full window with 0.1 m of 2.5 m asked for


def test_the_attitude_limit_holds_around_the_rover_only():
    """Eq 11 at 7 deg of roll forbids slopes over 8 deg; a 9 deg ramp 10 m away stays
    passable (the rover will not be at that roll there), one beside the rover does not."""
    x = (np.arange(300) + 0.5) * RES
    ramp = np.tan(math.radians(9.0)) * np.clip(x - 20.0, 0.0, 5.0)  # 9 deg over x in 20-25
    h = np.tile(ramp, (100, 1))
    env = fake_env(h, (28.0, 5.0))
    nav = Navigator()
    nav.reset(env, obs_at((10.0, 5.0, 0.0)), {})
    roll = math.radians(7.0)
    local = nav.costs.cost_map(roll, 0.0, np.array([10.0, 5.0]))
    whole = nav.costs.cost_map(roll, 0.0)
    cells = (slice(40, 60), slice(210, 240))  # on the ramp
    assert (nav.costs.cost_map(0.0, 0.0)[cells] < 1.0).all()
    assert (whole[cells] >= 1.0).all()
    assert (local[cells] < 1.0).all()
    beside = nav.costs.cost_map(roll, 0.0, np.array([22.0, 5.0]))
    assert (beside[cells] >= 1.0).mean() > 0.5
    nav.reset(env, obs_at((10.0, 5.0, 0.0), roll=roll), {})
    assert events(nav, reason="start", result="new")


def test_the_final_approach_has_hysteresis():
    """Entered with a clear rover-wide band; a band that then grazes an impassable cell
    does not end it (it used to toggle every step), a blocked centre line does."""
    h = np.zeros((200, 200))
    env = fake_env(h, (12.0, 10.0))
    nav = Navigator()
    nav.reset(env, obs_at((9.5, 10.0, 0.0)), {})
    nav.act(obs_at((9.5, 10.0, 0.0)), {})
    assert events(nav, result="approach")
    # impassable cells from 0.3 m off the centre line: inside the band, off the line
    wall(h, 11.0, 11.2, 10.5, 10.7)
    grid_map = env.perception
    grazed = GroundTruthMap(Terrain(height=h, labels=grid_map.grid[LABEL], resolution=RES),
                            RES)
    grid_map.grid, grid_map.features = grazed.grid, grazed.features
    grid_map.version += 1
    assert not nav._clear_to_goal(np.array([9.6, 10.0]), wide=True)
    n_events = len(nav.stats()["events"])
    for x in np.linspace(9.6, 10.4, 10):
        a = nav.act(obs_at((x, 10.0, 0.0)), {})
        assert a[0] > 0.0
    assert len(nav.stats()["events"]) == n_events  # still approaching, nothing replanned
    wall(h, 11.0, 11.2, 9.9, 10.1)  # now on the centre line
    blocked = GroundTruthMap(Terrain(height=h, labels=grid_map.grid[LABEL], resolution=RES),
                             RES)
    grid_map.grid, grid_map.features = blocked.grid, blocked.features
    grid_map.version += 1
    nav.act(obs_at((10.5, 10.0, 0.0)), {})
    assert [e for e in events(nav, reason="approach") if e["result"] != "approach"]


def ring_env():
    """The goal inside a closed ring wall: no path exists."""
    h = np.zeros((200, 300))
    yy, xx = np.mgrid[:200, :300]
    r = np.hypot((xx + 0.5) * RES - 22.0, (yy + 0.5) * RES - 10.0)
    h[(r > 2.5) & (r < 3.2)] = 0.5
    return fake_env(h, (22.0, 10.0))


def test_recovery_is_bounded_then_the_navigator_gives_up():
    """No path to the goal: the rover backs out straight (it never drove a plan), and
    each back-out goes on from where the last ended, never back over it: from x = 5 to
    3, then 1; a third would leave the map. Then it retries and gives up."""
    env = ring_env()
    nav = Navigator()
    p = nav.params
    trace = drive(nav, env, (5.0, 10.0, 0.0), 2000)
    assert nav.gave_up
    record = nav.stats()["events"]
    backouts = [e for e in record if e["result"] == "backout"]
    failed = [e for e in record if e["result"] == "failed"]
    assert len(backouts) == 2 < p.max_backouts
    assert all(e["mode"] == "retrace" for e in backouts)
    ends = [trace[e["step"], 0] for e in record if e["reason"] == "recovery"
            and e["result"] == "failed"]
    assert len(ends) == 2 and ends[0] == pytest.approx(3.0, abs=0.3)
    assert ends[1] == pytest.approx(1.0, abs=0.3)  # on from the first, not back over it
    assert len(failed) == len(backouts) + p.give_up_after
    assert any(e["reason"] == "recovery" and e["mode"] == "" for e in failed)
    retries = [e["step"] for e in failed if e["reason"] == "retry"]
    assert len(retries) == p.give_up_after - 1
    assert min(np.diff([failed[-p.give_up_after]["step"], *retries])) >= p.retry_after_s / 0.2
    assert len(trace) < 2000
    assert trace[:, 0].min() < 5.0 - 1.8 * p.backout_m  # it did back out, twice


def test_the_forward_only_navigator_never_reverses():
    env = ring_env()
    nav = Navigator(NavigatorParams(reverse=False))
    trace = drive(nav, env, (5.0, 10.0, 0.0), 2000)
    assert nav.gave_up
    assert not events(nav, result="backout")
    assert len(events(nav, result="failed")) == nav.params.give_up_after
    assert (np.diff(trace[:, 0]) >= -1e-9).all()
    assert all(e["mode"] in ("", "forward") for e in nav.stats()["events"])


def test_a_stall_backs_out_then_replans():
    h = np.zeros((200, 300))
    env = fake_env(h, (25.0, 10.0))
    nav = Navigator()
    trap = lambda pose: 9.0 < pose[0] < 9.5  # noqa: E731 - the wheels spin, nothing moves
    trace = drive(nav, env, (3.0, 10.0, 0.0), 400, stuck=trap)
    record = nav.stats()["events"]
    stall_step = next(e["step"] for e in record if e["result"] == "backout")
    assert stall_step >= nav.params.stall_time_s / 0.2
    assert events(nav, reason="recovery", result="new", mode="widened")
    assert not nav.gave_up and len(trace) == 401


def unseen_behind_env(unseen_below_x: float):
    """20 m x 20 m of flat soil, the goal 6 m behind a rover at (12, 10) facing +x; map
    cells west of ``unseen_below_x`` have no elevation (a Navcam map that never saw
    them; the cost, analysed before, is that of flat soil)."""
    env = fake_env(np.zeros((200, 200)), (6.0, 10.0))
    env.perception.grid[ELEVATION][:, :int(unseen_below_x / RES)] = np.nan
    return env


def reverse_steps(poses: np.ndarray) -> np.ndarray:
    """The poses (K, 3) reached by a step against the heading."""
    d = np.diff(poses[:, :2], axis=0)
    back = (d * np.c_[np.cos(poses[:-1, 2]), np.sin(poses[:-1, 2])]).sum(axis=1) < 0.0
    return poses[1:][back]


def test_the_rover_backs_only_over_ground_it_has_seen():
    start = (12.0, 10.0, 0.0)
    seen = Navigator()
    seen.reset(unseen_behind_env(0.0), obs_at(start), {})
    assert seen.path is not None and len(reverse_steps(seen.path)) > 20  # backs straight
    nav = Navigator()
    nav.reset(unseen_behind_env(11.0), obs_at(start), {})
    assert nav.path is not None
    back = reverse_steps(nav.path)
    # no pose it backs into lies on unseen ground beyond the blind radius of its start
    assert not len(back) or (np.hypot(*(back[:, :2] - start[:2]).T) <= nav.params.blind_radius_m
                             + 1e-9)[back[:, 0] < 11.0].all()
    assert nav.path[:, 0].min() < 7.0  # it turned and drove forward over that ground


def test_a_straight_back_out_stays_off_unseen_ground_and_the_map_margin():
    for unseen_x, x, expect in ((0.0, 12.0, True), (11.0, 12.0, False), (0.0, 2.5, False)):
        env = unseen_behind_env(unseen_x)
        nav = Navigator(NavigatorParams(blind_radius_m=0.5))  # the 2 m back-out reaches past
        nav.reset(env, obs_at((x, 10.0, 0.0)), {})
        # a 2 m straight back-out from x = 2.5 would end 0.5 m from the edge (margin 1 m)
        assert nav._back_out("retrace", "stall", np.array([x, 10.0, 0.0])) is expect, (
            unseen_x, x)


def test_the_tight_mode_answers_only_when_the_others_fail(monkeypatch):
    """Plans at the steering reserve's radius fail (a start boxed in for its wider arcs):
    the full lock of the rover answers; when they succeed it is not tried. A roll that
    closes the ground around the rover (eq 11) is left out of the tight plan."""
    import marstta.nav.navigator as navigator

    env = block_env()
    radii = []
    real_plan = navigator.plan

    def plan(*args, params, **kwargs):
        radii.append(params.rover.min_turn_radius_m)
        if fail_reserved and params.rover.min_turn_radius_m > env.rover.min_turn_radius_m:
            return real_plan(*args, params=replace(params, max_expansions=1), **kwargs)
        return real_plan(*args, params=params, **kwargs)

    monkeypatch.setattr(navigator, "plan", plan)
    for fail_reserved, mode in ((True, "tight"), (False, "forward")):
        radii.clear()
        nav = Navigator()
        nav.reset(env, obs_at(START), {})
        assert events(nav, reason="start")[0]["mode"] == mode
        assert (env.rover.min_turn_radius_m in radii) is fail_reserved
    assert "tight" in MODES
    monkeypatch.undo()
    # boxed in by its roll: on a 9 deg side slope at 7 deg of roll, eq 11 forbids every
    # cell within attitude_radius_m; the tight plan is made at zero attitude
    y = (np.arange(100) + 0.5) * RES
    env = fake_env(np.tile(np.tan(math.radians(9.0)) * y[:, None], (1, 300)), (25.0, 5.0))
    for roll, mode in ((7.0, "tight"), (0.0, "forward")):
        nav = Navigator()
        nav.reset(env, obs_at((8.0, 5.0, 0.0), roll=math.radians(roll)), {})
        assert events(nav, reason="start")[0]["mode"] == mode, roll


def test_bad_params():
    with pytest.raises(ValueError, match="keep_margin"):
        NavigatorParams(keep_margin=1.5)
    with pytest.raises(ValueError, match="detour_ratio"):
        NavigatorParams(detour_ratio=0.5)
    with pytest.raises(ValueError, match="reverse"):
        NavigatorParams(reverse=1)
    with pytest.raises(ValueError, match="max_backouts"):
        NavigatorParams(max_backouts=-1)


def sand_beside_env():
    """Flat soil, the goal 24 m ahead along y = 5, sand from y = 6.5 to 9 beside the way."""
    h = np.zeros((200, 300))
    labels = np.full(h.shape, TerrainClass.SOIL, np.uint8)
    labels[65:90, 80:220] = TerrainClass.SAND
    return fake_env(h, (27.0, 5.0), labels=labels)


def test_a_start_on_sand_retraces_out_and_never_plans_from_inside():
    """The rover slides sideways onto the sand (0.08 m per step, as on a side slope): the
    deviation replan finds its footprint on impassable ground, records ``start_occupied``,
    retraces the slide to the newest pose whose footprint was clear and plans from there;
    no plan is searched from the sand and the rover reaches the goal."""
    env = sand_beside_env()
    nav = Navigator()
    pose = np.array([3.0, 5.0, 0.0])
    nav.reset(env, obs_at(pose), {})
    for step in range(1500):
        action = nav.act(obs_at(pose), {})
        pose = bicycle_step(pose, action, env.rover)
        if 60 <= step < 80 and not events(nav, result="start_occupied"):
            pose = pose + [0.0, 0.08, 0.0]  # the slide
        if np.hypot(*(env.goal - pose[:2])) < 0.5 or nav.gave_up:
            break
    record = nav.stats()["events"]
    kinds = [(e["reason"], e["result"], e["mode"]) for e in record]
    i = kinds.index(("deviation", "start_occupied", ""))
    assert kinds[i + 1] == ("deviation", "backout", "retrace")
    assert kinds[i + 2][0] == "recovery" and kinds[i + 2][1] == "new"
    assert not any(e["message"].startswith("the footprint at the start") for e in record)
    assert np.hypot(*(env.goal - pose[:2])) < 0.5


def test_a_second_back_out_does_not_undo_the_first():
    """A stall backs the rover out 2 m along the track it drove; the map then closes
    round the goal, the recovery plan fails, and the second back-out goes on back along
    the forward track (x 10 -> 8), never forward over the first (the old track held the
    back-out itself, and the second back-out drove it forward into the hazard again)."""
    env = ring_env()
    open_map = fake_env(np.zeros((200, 300)), (22.0, 10.0)).perception
    closed = env.perception
    env.perception = open_map
    nav = Navigator()
    pose = np.array([3.0, 10.0, 0.0])
    nav.reset(env, obs_at(pose), {})
    trace, walled = [pose], False
    for _ in range(900):
        action = nav.act(obs_at(pose), {})
        if nav._mode == "backout" or pose[0] < 12.0:  # stuck from x = 12 on
            pose = bicycle_step(pose, action, env.rover)
        trace.append(pose)
        if events(nav, result="backout") and not walled:
            open_map.grid, open_map.features = closed.grid, closed.features
            open_map.version += 1  # the goal is walled in: the recovery plan fails
            walled = True
        if len(events(nav, result="backout")) == 3 or nav.gave_up:
            break
    outs = events(nav, result="backout")
    assert len(outs) >= 2 and all(e["mode"] == "retrace" for e in outs)
    trace = np.array(trace)
    first_end = trace[outs[1]["step"], 0]
    assert first_end == pytest.approx(12.0 - nav.params.backout_m, abs=0.3)
    second = trace[outs[1]["step"]:outs[2]["step"] if len(outs) > 2 else None, 0]
    assert second.max() <= first_end + 0.05  # never forward again
    assert second[-1] == pytest.approx(first_end - nav.params.backout_m, abs=0.3)


def test_an_attitude_over_the_limit_stops_and_backs_down():
    """A roll over ``attitude_limit_deg`` held for ``attitude_time_s`` while following:
    the rover stops going on and backs down its track (recovery ``back_down``) before
    any plan is made at that roll; a shorter spike does nothing."""
    env = fake_env(np.zeros((200, 300)), (27.0, 5.0))
    nav = Navigator()
    p = nav.params
    pose = np.array([3.0, 5.0, 0.0])
    nav.reset(env, obs_at(pose), {})
    over = math.radians(p.attitude_limit_deg + 2.0)
    hold = int(math.ceil(p.attitude_time_s / 0.2))
    trace = [pose]
    for step in range(120):
        roll = over if 40 <= step < 40 + hold - 1 or step >= 80 else 0.0
        pose = bicycle_step(pose, nav.act(obs_at(pose, roll=roll), {}), env.rover)
        trace.append(pose)
        if events(nav, result="backout"):
            break
    down = events(nav, result="backout")
    assert down and down[0]["reason"] == "attitude" and down[0]["mode"] == "back_down"
    assert down[0]["step"] == 80 + hold  # the spike at step 40 was too short
    for _ in range(20):
        pose = bicycle_step(pose, nav.act(obs_at(pose), {}), env.rover)
        trace.append(pose)
    assert trace[-1][0] < trace[len(trace) - 21][0] - 0.5  # it drives back down


def test_plans_widen_by_the_understeer_the_follower_measured():
    """A rover that achieves 0.8 of the curvature it steers turns at R_mr / 0.8: the next
    plan curves at most 0.8 (1 - reserve) / R_mr, the first (nothing measured yet) at
    (1 - reserve) / R_mr."""
    env = fake_env(np.zeros((200, 300)), (12.0, 14.0))
    nav = Navigator()
    start = (3.0, 5.0, 0.0)
    nav.reset(env, obs_at(start), {})
    reserve, r_mr = nav.params.margins.steer_reserve, env.rover.min_turn_radius_m

    def curvature(path):
        ds = np.hypot(*np.diff(path[:, :2], axis=0).T)
        turn = np.abs(np.angle(np.exp(1j * np.diff(path[:, 2]))))
        return (turn[ds > 1e-6] / ds[ds > 1e-6]).max()
    assert curvature(nav.path) == pytest.approx((1 - reserve) / r_mr, rel=0.01)
    nav._estimator.curvature_ratio = 0.8
    nav._replan(obs_at(start), "start")
    assert curvature(nav.path) == pytest.approx(0.8 * (1 - reserve) / r_mr, rel=0.01)


def test_a_periodic_replan_at_the_end_of_the_path_adopts_the_new_plan():
    """With one pose of the path left ahead there is nothing to keep: the new plan is
    adopted (scoring the single pose crashed in split_at_cusps)."""
    env = fake_env(np.zeros((200, 300)), (27.0, 5.0))
    nav = Navigator()
    nav.reset(env, obs_at((3.0, 5.0, 0.0)), {})
    pursuit = nav._follower.pursuit
    pursuit._leg = len(pursuit.legs) - 1
    pursuit.leg.index = len(pursuit.leg.xy) - 1
    assert len(pursuit.remaining_poses()) == 1
    nav._replan(obs_at((5.0, 5.0, 0.0)), "distance")
    assert nav.events[-1].reason == "distance" and nav.events[-1].result == "new"
