"""MAVLink routing between the simulator's links, as ArduPilot's MAVLink_routing does it.

A companion computer on one port and a ground station on another only see each other through
the autopilot, which forwards what it hears. The rules (libraries/GCS_MAVLink/MAVLink_routing.cpp):

- every message teaches a route: its source (sysid, compid) lives behind the link it came on
  (not sysid 0, not the vehicle's own ids; at most ``MAX_ROUTES`` routes);
- a message from the vehicle's own (sysid, compid), a loop back, is only handled locally;
- HEARTBEAT goes out on every other link except those where that (sysid, compid) is known;
- RADIO, RADIO_STATUS and ADSB_VEHICLE are never forwarded;
- a broadcast (no target_system, or 0) goes out on every other link that has a route;
- a targeted message goes out on each other link with a route to its target system (and
  component, unless that is 0 or the target system is not the vehicle's);
- never back on the link it came on, at most once per link;
- the vehicle handles it if it is for the vehicle's system and component (or broadcast), or
  is for the vehicle's system and was not forwarded anywhere (a component no one has seen).

One deliberate difference: TIMESYNC is never forwarded. In sitl_boat it carries the lockstep
handshake between the simulator and each client (docs/sitl_boat.md); forwarded, a client
would answer another client's requests.

Pure: no sockets, no clock. The caller passes the decoded message and the ids of the open
links, and sends the raw frame on the links returned.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

MAX_ROUTES = 20
"""MAVLINK_MAX_ROUTES on boards with room for it."""

NEVER_FORWARDED = frozenset({"RADIO", "RADIO_STATUS", "ADSB_VEHICLE", "TIMESYNC"})


@dataclass(frozen=True, slots=True)
class Route:
    sysid: int
    compid: int
    link: int


@dataclass(frozen=True, slots=True)
class Decision:
    """What to do with one received message: handle it here, and/or send it on ``forward``."""

    local: bool
    forward: tuple[int, ...] = ()


class Router:
    """The routing table of one vehicle (``sysid``, ``compid``) and its decisions."""

    def __init__(self, sysid: int, compid: int, max_routes: int = MAX_ROUTES) -> None:
        self.sysid = sysid
        self.compid = compid
        self.max_routes = max_routes
        self.routes: list[Route] = []
        self.forwarded = 0
        """Messages sent on at least one other link (a counter for the truth log and tests)."""

    def learn(self, link: int, sysid: int, compid: int) -> None:
        if sysid == 0 or (sysid == self.sysid and compid == self.compid):
            return
        route = Route(sysid, compid, link)
        if route not in self.routes and len(self.routes) < self.max_routes:
            self.routes.append(route)

    def drop_link(self, link: int) -> None:
        """A link closed: its routes go (ArduPilot's channels are fixed; these links come and
        go, and their ids are never reused)."""
        self.routes = [r for r in self.routes if r.link != link]

    def decide(self, link: int, msg: Any, open_links: Iterable[int]) -> Decision:
        """Route one message that arrived on ``link``; ``open_links`` are all current links."""
        src_sys, src_comp = int(msg.get_srcSystem()), int(msg.get_srcComponent())
        if src_sys == self.sysid and src_comp == self.compid:
            return Decision(True)
        self.learn(link, src_sys, src_comp)
        name = msg.get_type()
        if name in NEVER_FORWARDED:
            return Decision(True)
        if name == "HEARTBEAT":
            sources = {r.link for r in self.routes if (r.sysid, r.compid) == (src_sys, src_comp)}
            out = tuple(sorted(lk for lk in open_links if lk != link and lk not in sources))
            return self._counted(Decision(True, out))
        target_sys = int(getattr(msg, "target_system", -1))
        target_comp = int(getattr(msg, "target_component", -1))
        broadcast_sys = target_sys in (0, -1)
        broadcast_comp = target_comp in (0, -1)
        match_sys = broadcast_sys or target_sys == self.sysid
        local = match_sys and (broadcast_comp or target_comp == self.compid)
        if local and not broadcast_sys and not broadcast_comp:
            return Decision(True)
        out: list[int] = []
        for r in self.routes:
            if r.link == link or r.link in out:
                continue
            if broadcast_sys or (target_sys == r.sysid and (
                    broadcast_comp or target_comp == r.compid or not match_sys)):
                out.append(r.link)
        if not out and match_sys:
            local = True
        return self._counted(Decision(local, tuple(out)))

    def _counted(self, decision: Decision) -> Decision:
        if decision.forward:
            self.forwarded += 1
        return decision
