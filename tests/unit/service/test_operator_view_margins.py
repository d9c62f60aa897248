"""The ground station is told, in a STATUSTEXT, when a channel cuts a vessel's margin."""

from __future__ import annotations

from unit.planning.seaway import SERVICE
from unit.planning.test_channel import banks, channel, grown, oncoming, picture

from papf_companion.guidance.outputs import Outbox
from papf_companion.planning import Goal, PlannerInputs, plan
from papf_companion.service.operator_view import OperatorView
from papf_companion.service.status import ServiceStatus


def texts(out: Outbox) -> list[tuple[int, str]]:
    return [(m.severity, m.text) for m in out.take().messages if m.get_type() == "STATUSTEXT"]


def test_a_margin_the_planner_cuts_in_a_channel_is_told_and_so_is_its_return() -> None:
    """The planner's own output in a 30 m channel with a ferry coming down it (the margin
    conflict of tests/unit/planning/test_channel.py), then open water."""
    own, ships = oncoming(-5.0)
    pic = picture(own, ships)
    squeezed, _ = plan(PlannerInputs(own, Goal(0.0, 800.0), grown(banks(15.0)), pic.current,
                                     pic.predicted, pic.traffic, channels=channel(30.0)),
                       SERVICE)
    assert squeezed.channel.margins_m  # the planner did cut it
    [(vessel, margin_m)] = squeezed.channel.margins_m
    assert vessel == "ferry"  # not an MMSI: the texts name it -1, as the encounter texts do
    out = Outbox()
    view = OperatorView(out, ServiceStatus())
    view.cycle(10.0, squeezed, ())
    assert texts(out) == [(4, f"Margin to -1 cut to {margin_m:.0f}m (channel)")]  # WARNING
    view.cycle(10.2, squeezed, ())
    assert texts(out) == []  # told once
    wide, _ = plan(PlannerInputs(own, Goal(0.0, 800.0), grown(banks(40.0)), pic.current,
                                 pic.predicted, pic.traffic), SERVICE)
    assert not wide.channel.margins_m
    view.cycle(10.4, wide, ())
    assert texts(out) == [(6, "Margin to -1 restored")]  # INFO
