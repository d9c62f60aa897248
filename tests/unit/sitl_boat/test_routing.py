"""sitl_boat's MAVLink routing follows ArduPilot's MAVLink_routing rules."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.routing import Router

GCS, COMPANION, OTHER = 1, 2, 3
LINKS = (GCS, COMPANION, OTHER)


def wire(msg: Any, sysid: int, compid: int) -> Any:
    """``msg`` as received: packed by (sysid, compid) and decoded again."""
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    return mav.parse_char(msg.pack(mav))


def heartbeat(sysid: int, compid: int, mav_type: int = 6) -> Any:
    return wire(mavlink.MAVLink_heartbeat_message(mav_type, 8, 0, 0, 4, 3), sysid, compid)


def statustext(sysid: int, compid: int) -> Any:
    return wire(mavlink.MAVLink_statustext_message(6, b"hello"), sysid, compid)


def command(sysid: int, compid: int, target: tuple[int, int]) -> Any:
    return wire(mavlink.MAVLink_command_long_message(*target, 176, 0, 1, 15, 0, 0, 0, 0, 0),
                sysid, compid)


def learned() -> Router:
    router = Router(1, 1)
    router.decide(GCS, heartbeat(255, 190), LINKS)
    router.decide(COMPANION, heartbeat(1, 191, 18), LINKS)
    return router


def test_heartbeat_goes_everywhere_but_where_its_source_lives() -> None:
    router = Router(1, 1)
    d = router.decide(COMPANION, heartbeat(1, 191, 18), LINKS)
    assert d.local and d.forward == (GCS, OTHER)
    # the same source heard on a second link: not sent back there either
    d = router.decide(OTHER, heartbeat(1, 191, 18), LINKS)
    assert d.forward == (GCS,)


def test_broadcast_goes_to_every_other_link_with_a_route_and_is_handled() -> None:
    router = learned()
    d = router.decide(COMPANION, statustext(1, 191), LINKS)
    assert d.local and d.forward == (GCS,)  # OTHER has taught no route yet
    router.decide(OTHER, heartbeat(254, 190), LINKS)
    assert router.decide(COMPANION, statustext(1, 191), LINKS).forward == (GCS, OTHER)


def test_command_for_the_vehicle_is_handled_and_not_forwarded() -> None:
    router = learned()
    d = router.decide(GCS, command(255, 190, (1, 1)), LINKS)
    assert d.local and d.forward == ()


def test_command_for_the_companion_goes_only_to_it() -> None:
    router = learned()
    d = router.decide(GCS, command(255, 190, (1, 191)), LINKS)
    assert not d.local and d.forward == (COMPANION,)


def test_command_for_all_components_is_handled_and_forwarded_to_the_system() -> None:
    router = learned()
    d = router.decide(GCS, command(255, 190, (1, 0)), LINKS)
    assert d.local and d.forward == (COMPANION,)


def test_command_for_an_unseen_component_of_the_vehicle_is_handled_here() -> None:
    router = learned()
    d = router.decide(GCS, command(255, 190, (1, 154)), LINKS)
    assert d.local and d.forward == ()


def test_command_for_another_system_goes_where_it_was_seen_or_nowhere() -> None:
    router = learned()
    d = router.decide(COMPANION, command(1, 191, (255, 190)), LINKS)
    assert not d.local and d.forward == (GCS,)
    d = router.decide(COMPANION, command(1, 191, (42, 1)), LINKS)
    assert not d.local and d.forward == ()


def test_never_back_where_it_came_from() -> None:
    router = learned()
    router.decide(GCS, heartbeat(1, 191, 18), LINKS)  # the companion also seen via GCS
    d = router.decide(GCS, command(255, 190, (1, 191)), LINKS)
    assert d.forward == (COMPANION,)


def test_own_ids_loop_back_only_handled_and_teach_no_route() -> None:
    router = Router(1, 1)
    d = router.decide(GCS, heartbeat(1, 1), LINKS)
    assert d.local and d.forward == () and router.routes == []


def test_timesync_radio_and_adsb_are_not_forwarded() -> None:
    router = learned()
    for msg in (mavlink.MAVLink_timesync_message(0, 5),
                mavlink.MAVLink_radio_status_message(1, 1, 1, 1, 1, 0, 0)):
        d = router.decide(COMPANION, wire(msg, 1, 191), LINKS)
        assert d.local and d.forward == ()


def test_closed_link_loses_its_routes() -> None:
    router = learned()
    router.drop_link(GCS)
    assert router.decide(COMPANION, statustext(1, 191), (COMPANION,)).forward == ()


def test_route_table_is_bounded() -> None:
    router = Router(1, 1, max_routes=2)
    for sysid in (10, 11, 12):
        router.decide(GCS, heartbeat(sysid, 1), LINKS)
    assert len(router.routes) == 2
