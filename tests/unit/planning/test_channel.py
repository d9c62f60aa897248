"""Narrow channels (rule 9): the lane on our starboard side, channel traffic met in the lanes,
speed before margins and a reported, bounded margin reduction; and the closed loop through the
40 m channel of config/sim/narrow_channel.yaml on the kinematic seaway (the ferry beyond 10 m,
the banks beyond the chart margin, the boat on the starboard side)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import Polygon
from unit.planning.seaway import DT_S, NORTH, SERVICE, SOUTH, Ship, reversals

from papf_companion.planning import (
    Goal,
    ObstacleSet,
    OwnShip,
    PlannerInputs,
    PlannerMemory,
    Status,
    plan,
)
from papf_companion.planning.channel import (
    Channel,
    ChannelParams,
    ChannelSet,
    lateral_offset_m,
)
from papf_companion.planning.lanes import DEAD_BAND_M, SLANT_LANE, channel_advice
from papf_companion.planning.moving import moving_obstacles
from papf_companion.planning.moving_inputs import MovingParams

CHART_MARGIN_M = 3.0
OWN_LENGTH_M, OWN_BEAM_M = 2.0, 1.0


def banks(half_width_m: float, buoy: bool = False) -> list[Polygon]:
    w = half_width_m
    out = [Polygon([(-w, 0), (-w, 700), (-200, 700), (-200, 0)]),
           Polygon([(w, 0), (200, 0), (200, 700), (w, 700)])]
    if buoy:
        out.append(shapely.Point(10.0, 450.0).buffer(1.5, quad_segs=16))
    return out


def grown(polygons: list[Polygon]) -> ObstacleSet:
    return ObstacleSet([p.buffer(CHART_MARGIN_M, join_style="mitre") for p in polygons])


def channel(width_m: float = 40.0, **params: float) -> ChannelSet:
    return ChannelSet((Channel("main", ((0.0, 0.0), (0.0, 700.0)), width_m),),
                      ChannelParams(**params))


def picture(own: OwnShip, ships: list[Ship]):
    velocity = (own.speed_mps * math.cos(own.heading_enu_rad),
                own.speed_mps * math.sin(own.heading_enu_rad))
    pic, _ = moving_obstacles(own, velocity, [s.track() for s in ships], MovingParams(), None)
    return pic


# --- parameters and geometry ------------------------------------------------------------------

@pytest.mark.parametrize(("field", "value", "words"), [
    ("lane_fraction", 0.5, "lane_fraction must be in [0, 0.5)"),
    ("lookahead_m", 0.0, "lookahead_m must be > 0"),
    ("min_vessel_margin_m", -1.0, "min_vessel_margin_m must be >= 0"),
    ("along_deg", 120.0, "along_deg must be in (0, 90]"),
    ("meeting_speed_mps", math.nan, "meeting_speed_mps must be a finite number"),
    ("enabled", 1, "enabled must be true or false"),
])
def test_bad_parameters_name_the_field(field: str, value: object, words: str) -> None:
    with pytest.raises(ValueError, match=words.replace("(", r"\(").replace(")", r"\)")
                       .replace("[", r"\[").replace("]", r"\]")):
        ChannelParams(**{field: value})  # type: ignore[arg-type]


def test_bad_channels_are_refused_with_their_name() -> None:
    with pytest.raises(ValueError, match="'a': centreline needs two or more"):
        Channel("a", ((0.0, 0.0),), 10.0)
    with pytest.raises(ValueError, match="'b': width_m must be > 0"):
        Channel("b", ((0.0, 0.0), (0.0, 10.0)), 0.0)
    with pytest.raises(ValueError, match="'c': the centreline must not cross itself"):
        Channel("c", ((0, 0), (10, 10), (10, 0), (0, 10)), 5.0)


def test_the_lateral_offset_is_to_starboard_of_the_way_we_head() -> None:
    ch = Channel("main", ((0.0, 0.0), (0.0, 700.0)), 40.0)
    assert lateral_offset_m(ch, 5.0, 100.0, NORTH) == pytest.approx(5.0)  # east, northbound
    assert lateral_offset_m(ch, 5.0, 100.0, SOUTH) == pytest.approx(-5.0)  # east is port
    assert lateral_offset_m(ch, 25.0, 100.0, NORTH) is None  # outside the channel
    assert lateral_offset_m(ch, 0.0, -5.0, NORTH) is None  # before it begins


# --- one step ---------------------------------------------------------------------------------

def test_outside_a_channel_the_step_is_unchanged() -> None:
    static = grown(banks(20.0))
    own, goal = OwnShip(0.0, -200.0, NORTH, 2.0), Goal(300.0, -250.0)
    plain, _ = plan(PlannerInputs(own, goal, static), SERVICE)
    marked, _ = plan(PlannerInputs(own, goal, static, channels=channel()), SERVICE)
    assert marked.channel.channel == ""
    assert marked.heading_enu_rad == plain.heading_enu_rad
    assert marked.speed_mps == plain.speed_mps


@pytest.mark.parametrize(("heading", "goal_y", "lane_x"), [(NORTH, 800.0, 10.0),
                                                           (SOUTH, -100.0, -10.0)])
def test_the_lane_is_on_our_starboard_side_either_way(heading: float, goal_y: float,
                                                      lane_x: float) -> None:
    """Northbound the lane is east of the centreline, southbound west: 0.25 x 40 m; joined
    at ~11 deg (the virtual goal SLANT_LANE x the 10 m to go across ahead)."""
    adv = channel_advice(0.0, 300.0, heading, 2.0, (0.0, goal_y), channel(),
                         grown(banks(20.0)), ObstacleSet([]), None, 2.0)
    assert adv.channel == "main"
    assert adv.lane_goal_xy_m is not None
    assert adv.lane_goal_xy_m[0] == pytest.approx(lane_x)
    assert adv.lane_goal_xy_m[1] == pytest.approx(300.0 + math.copysign(SLANT_LANE * 10.0,
                                                                         goal_y - 300.0))
    # Steering for it turns the boat to starboard.
    out, _ = plan(PlannerInputs(OwnShip(0.0, 300.0, heading, 2.0), Goal(0.0, goal_y),
                                grown(banks(20.0)), channels=channel()), SERVICE)
    assert math.remainder(out.heading_enu_rad - heading, math.tau) < 0.0


def oncoming(x_m: float, beam_m: float = 7.0) -> tuple[OwnShip, list[Ship]]:
    own = OwnShip(10.0, 200.0, NORTH, 2.0)
    return own, [Ship("ferry", x_m, 330.0, SOUTH, 3.0, 25.0, beam_m)]


def advice_for(own: OwnShip, ships: list[Ship], half_width_m: float, width_m: float):
    pic = picture(own, ships)
    return channel_advice(own.x_m, own.y_m, own.heading_enu_rad, own.speed_mps,
                          (0.0, 800.0), channel(width_m), grown(banks(half_width_m)),
                          pic.current, pic.traffic, 2.0)


def test_a_ferry_in_its_lane_is_met_in_ours_with_its_full_margin() -> None:
    """Room for the 15 m margin: no slowing, no reduction; the target is outside its margin,
    and the ferry is taken from the open-water give-way manoeuvre."""
    own, ships = oncoming(-8.0)
    adv = advice_for(own, ships, 20.0, 40.0)
    assert adv.handled == ("ferry",)
    assert adv.speed_cap_mps is None and not adv.margins_m and not adv.waiting
    hull_edge = -8.0 + 3.5
    assert adv.lane_m >= hull_edge + 15.0
    assert adv.lane_m <= 20.0 - CHART_MARGIN_M  # never onto the grown bank
    out, _ = plan(PlannerInputs(own, Goal(0.0, 800.0), grown(banks(20.0)),
                                *(lambda p: (p.current, p.predicted, p.traffic))(
                                    picture(own, ships)),
                                channels=channel()), SERVICE)
    assert out.advice.action == ""  # not a 30 degree give-way alteration into the bank


def test_when_margins_conflict_it_slows_then_reduces_the_vessel_margin_and_says_so() -> None:
    """A 30 m channel: 15 m beside the ferry's hull does not fit inside the chart margin, 11 m
    does (after slowing): the margin is reduced to what fits, never below the minimum."""
    own, ships = oncoming(-5.0)
    adv = advice_for(own, ships, 15.0, 30.0)
    assert adv.speed_cap_mps == pytest.approx(ChannelParams().meeting_speed_mps)
    (name, margin), = adv.margins_m
    assert name == "ferry"
    fits = (15.0 - CHART_MARGIN_M) - (-5.0 + 3.5) - 2.0  # to the grown bank, less the slack
    assert margin == pytest.approx(fits)
    assert ChannelParams().min_vessel_margin_m <= margin < 15.0
    assert "margin to ferry reduced to" in adv.reason
    assert not adv.waiting


def test_with_no_room_even_for_the_minimum_it_waits() -> None:
    own, ships = oncoming(-2.0, beam_m=10.0)
    adv = advice_for(own, ships, 12.0, 24.0)
    assert adv.waiting and adv.speed_cap_mps == 0.0
    assert "waiting for ferry" in adv.reason


def test_a_slower_vessel_is_not_overtaken_where_its_margin_does_not_fit() -> None:
    """Slowing does not move the passing place of a vessel we overtake: we follow at its
    speed instead, and the margin is not reduced for an overtaking."""
    own = OwnShip(10.0, 200.0, NORTH, 2.0)
    ships = [Ship("slow", 4.0, 240.0, NORTH, 1.0, 8.0, 3.0)]
    adv = advice_for(own, ships, 15.0, 30.0)
    assert adv.waiting and adv.speed_cap_mps == pytest.approx(1.0)
    assert not adv.margins_m
    assert "not overtaking slow here" in adv.reason
    wide = advice_for(own, ships, 30.0, 60.0)  # with room it overtakes, full margin
    assert not wide.waiting and wide.speed_cap_mps is None
    assert wide.lane_m >= 4.0 + 1.5 + 15.0


def test_the_planner_applies_the_cap_within_the_deceleration_limit() -> None:
    own, ships = oncoming(-5.0)
    pic = picture(own, ships)
    out, _ = plan(PlannerInputs(own, Goal(0.0, 800.0), grown(banks(15.0)), pic.current,
                                pic.predicted, pic.traffic, channels=channel(30.0)), SERVICE)
    assert out.status is Status.OK
    assert out.speed_mps == pytest.approx(own.speed_mps - SERVICE.decel_mps2 * SERVICE.dt_s)
    assert "reduced to" in out.reason


# --- what made the lane logic chatter (heading reversals) -------------------------------------

def test_a_vessel_coming_into_the_channel_along_it_is_met_in_the_lanes() -> None:
    """The ferry still beyond the channel's end, coming down it: it will be met in the
    channel, so it is not given to the open-water give-way manoeuvre, whose 30 degree turn
    toward the bank the lane keeping then fought (four reversals in the channel-ferry runs;
    in harbour-outbound it took the boat out of the entrance channel)."""
    own = OwnShip(10.0, 20.0, NORTH, 2.0)
    ships = [Ship("ferry", -8.0, 860.0, SOUTH, 3.0, 25.0, 7.0)]  # the channel ends at 700 m
    adv = advice_for(own, ships, 20.0, 40.0)
    assert adv.handled == ("ferry",)
    pic = picture(own, ships)
    out, _ = plan(PlannerInputs(own, Goal(0.0, 800.0), grown(banks(20.0)), pic.current,
                                pic.predicted, pic.traffic, channels=channel()), SERVICE)
    assert out.advice.action == ""
    # One going away from the channel, or crossing its end, stays with the seamanship layer.
    away = advice_for(own, [Ship("away", -8.0, 860.0, NORTH, 3.0, 25.0, 7.0)], 20.0, 40.0)
    assert away.handled == ()


def test_a_slant_across_the_lane_does_not_move_a_meeting_in_and_out() -> None:
    """A meeting ~150 s off (meet_tcpa_s): our slant across the lane must not take it out
    (and the target with it) and straightening bring it back, step after step."""
    long = ChannelSet((Channel("main", ((0.0, 0.0), (0.0, 2000.0)), 40.0),), ChannelParams())
    ferry = [Ship("ferry", -8.0, 200.0 + 148.0 * 5.0, SOUTH, 3.0, 25.0, 7.0)]
    targets = []
    for heading in (NORTH, NORTH - math.radians(18.0)):
        own = OwnShip(10.0, 200.0, heading, 2.0)
        pic = picture(own, ferry)
        adv = channel_advice(own.x_m, own.y_m, heading, 2.0, (0.0, 1900.0), long,
                             grown(banks(20.0)), pic.current, pic.traffic, 2.0)
        targets.append(adv.lane_m)
    assert targets[0] > 10.0  # out of the ferry's margin ...
    assert targets[1] == pytest.approx(targets[0])  # ... slanting or not


def test_the_banks_field_does_not_reach_out_to_the_boat_when_the_target_moves_in() -> None:
    """The boat still out at 13 m beside the bank (a vessel just passed), the lane at 10 m:
    the bank's field starts beyond the boat, not at once 3 m inside where it is (which
    threw the boat 60 degrees across the channel)."""
    adv = channel_advice(13.0, 300.0, NORTH, 2.0, (0.0, 800.0), channel(),
                         grown(banks(20.0)), ObstacleSet([]), None, 2.0)
    assert adv.lane_m == pytest.approx(10.0)
    grown_bank = 20.0 - CHART_MARGIN_M
    assert adv.bank_range_m <= max(3.0, grown_bank - 13.0)
    # On the lane, the field stops DEAD_BAND_M short of it.
    on = channel_advice(10.0, 300.0, NORTH, 2.0, (0.0, 800.0), channel(),
                        grown(banks(20.0)), ObstacleSet([]), None, 2.0)
    assert on.bank_range_m == pytest.approx(grown_bank - 10.0 - DEAD_BAND_M)


def test_a_buoy_in_the_lane_is_seen_early_and_passed_outside_its_field() -> None:
    """50 m before the buoy in our lane (config/sim/narrow_channel.yaml): the target is
    already beside it, at most ~18 deg off the axis, and the buoy's field does not reach the
    target (it did by 0.5 m, and the target jumped 7 m when the buoy was 28 m off)."""
    static = grown(banks(20.0, buoy=True))
    adv = channel_advice(10.0, 400.0, NORTH, 2.0, (0.0, 800.0), channel(), static,
                         ObstacleSet([]), None, 2.0)
    buoy_port_edge = 10.0 - 1.5 - CHART_MARGIN_M
    assert adv.lane_m < buoy_port_edge
    assert adv.lane_m > 0.0  # still on our side of the centreline
    assert buoy_port_edge - adv.lane_m >= adv.bank_range_m + DEAD_BAND_M - 1e-9
    assert adv.lane_goal_xy_m is not None
    gx, gy = adv.lane_goal_xy_m
    assert math.degrees(math.atan2(10.0 - gx, gy - 400.0)) <= 18.5


# --- the narrow_channel scenario, closed loop ---------------------------------------------------

def transit(channels: ChannelSet | None) -> dict[str, float]:
    """config/sim/narrow_channel.yaml on the kinematic seaway: banks at x = +-20 m, a buoy
    in our lane at (10, 450), a 25 x 7 m ferry coming down x = -8 m at 3 m/s."""
    raw = banks(20.0, buoy=True)
    static = grown(raw)
    ferry = Ship("ferry", -8.0, 900.0, SOUTH, 3.0, 25.0, 7.0)
    own, goal = OwnShip(0.0, -50.0, NORTH, 0.0), Goal(0.0, 800.0, 8.0)
    memory, pmemory = None, PlannerMemory()
    box = shapely.box(-OWN_LENGTH_M / 2, -OWN_BEAM_M / 2, OWN_LENGTH_M / 2, OWN_BEAM_M / 2)
    ferry_m = bank_m = math.inf
    inside = starboard = 0
    headings = []
    ch = Channel("main", ((0.0, 0.0), (0.0, 700.0)), 40.0)
    status = Status.OK
    for k in range(6000):
        if k * DT_S >= 23.0:  # the ferry starts after the boat is under way (scenario: 30 s)
            ferry.step()
        hull = affinity.translate(affinity.rotate(box, own.heading_enu_rad, use_radians=True,
                                                  origin=(0, 0)), own.x_m, own.y_m)
        ferry_m = min(ferry_m, hull.distance(ferry.hull()))
        bank_m = min(bank_m, min(hull.distance(p) for p in raw))
        side = lateral_offset_m(ch, own.x_m, own.y_m, own.heading_enu_rad)
        if side is not None:
            inside += 1
            starboard += side > 0.0
        velocity = (own.speed_mps * math.cos(own.heading_enu_rad),
                    own.speed_mps * math.sin(own.heading_enu_rad))
        pic, memory = moving_obstacles(own, velocity, [ferry.track()], MovingParams(), memory)
        out, pmemory = plan(PlannerInputs(own, goal, static, pic.current, pic.predicted,
                                          pic.traffic, channels=channels), SERVICE, pmemory)
        status = out.status
        if status is not Status.OK:
            break
        step = out.speed_mps * DT_S
        own = OwnShip(own.x_m + step * math.cos(out.heading_enu_rad),
                      own.y_m + step * math.sin(out.heading_enu_rad), out.heading_enu_rad,
                      out.speed_mps)
        headings.append(out.heading_enu_rad)
    return {"reached": status is Status.REACHED, "ferry_m": ferry_m, "bank_m": bank_m,
            "starboard": starboard / inside if inside else 0.0,
            "reversals": reversals(np.unwrap(np.array(headings)))}


def test_narrow_channel_transit_keeps_the_ferry_and_the_banks_off() -> None:
    marked = transit(channel())
    assert marked["reached"]
    assert marked["ferry_m"] >= 10.0, marked
    assert marked["bank_m"] >= CHART_MARGIN_M, marked
    assert marked["starboard"] >= 0.95, marked
    # Lane entry, the move out for the ferry and the buoy passed, not chatter (9 before the
    # lane logic was made to stop fighting the fields: the give-way turn, the bank's field
    # reaching out after the ferry, the buoy seen late).
    assert marked["reversals"] <= 5, marked
    # Without the channel marked, the same transit is not kept to the starboard side and
    # the ferry passes closer than 10 m (the failure rule 9 removes).
    plain = transit(None)
    assert plain["starboard"] < 0.95 or plain["ferry_m"] < 10.0, plain
