"""Lockstep with the companions: simulated time waits until each one has answered.

ArduPilot's SITL runs its lockstep physics back ends by waiting, every frame, for the physics
to answer the servo outputs it was sent. Here the roles are the simulator's and its MAVLink
clients', and the handshake is MAVLink's own TIMESYNC (the request/response pair ArduPilot
answers in GCS_MAVLINK::handle_timesync):

* A client *joins* by sending a TIMESYNC request (tc1 = 0). A ground station that only watches
  sends none, so it never holds the simulation back.
* Whenever the simulator has sent a joined client anything (a frame's telemetry, or replies to
  what the client said), it follows with a TIMESYNC request of its own: tc1 = 0 and ts1 = a
  *token*, the vehicle's boot time in nanoseconds plus a count within the frame, so tokens
  strictly increase and still read as vehicle time.
* The client answers each request (tc1 = its time, ts1 echoed) once it has handled everything
  that came before it and sent whatever that made it say. Because TCP keeps order, everything
  the client said about a frame has arrived when its answer does.
* Before the next frame the simulator waits until every joined client has answered its newest
  request. A client that does not answer within the wall-clock budget is *late*: it is counted,
  the simulation goes on without waiting for it, and it is waited for again from the moment it
  answers again (so a dead client costs one budget, not one per frame, and a slow one that
  comes back is waited for until it has caught up).
* When the last joined client leaves, simulated time stands still until another joins: the end
  of a run is then the frame its companion last answered, whatever the wall clock did.

This module only keeps the books; the main loop (sim.py) does the I/O. Pure: the wall time is
passed in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

DEFAULT_TIMEOUT_S = 3.0
"""Wall seconds a joined client may take to answer before the simulation goes on without it."""


@dataclass
class Client:
    """One joined link."""

    link: int
    owed_token: int | None = None
    """The newest request sent and not answered yet (None: nothing owed)."""
    owed_since_wall_s: float = 0.0
    late: bool = False
    late_count: int = 0
    answered: int = 0


@dataclass
class Lockstep:
    """Which links have joined, what each owes, and who was late."""

    timeout_s: float = DEFAULT_TIMEOUT_S
    clients: dict[int, Client] = field(default_factory=dict)
    ever_joined: bool = False
    late_events: list[dict[str, Any]] = field(default_factory=list)
    _last_token: int = -1

    def __post_init__(self) -> None:
        if not self.timeout_s > 0.0:
            raise ValueError(f"lockstep timeout must be > 0 s, got {self.timeout_s!r}")

    # -- membership ------------------------------------------------------------------------
    def join(self, link: int) -> bool:
        """A TIMESYNC request arrived on ``link``; True if it joined now."""
        if link in self.clients:
            return False
        self.clients[link] = Client(link)
        self.ever_joined = True
        return True

    def leave(self, link: int) -> None:
        self.clients.pop(link, None)

    @property
    def holding(self) -> bool:
        """True when clients have joined and all have left: time stands still."""
        return self.ever_joined and not self.clients

    # -- the handshake ---------------------------------------------------------------------
    def token(self, sim_time_s: float) -> int:
        """A fresh request token: boot time in ns, nudged up to stay strictly increasing."""
        token = max(round(sim_time_s * 1e9), self._last_token + 1)
        self._last_token = token
        return token

    def sent(self, link: int, token: int, wall_s: float) -> None:
        """A request with ``token`` went to ``link``."""
        client = self.clients.get(link)
        if client is None:
            return
        if client.owed_token is None:
            client.owed_since_wall_s = wall_s
        client.owed_token = token

    def answer(self, link: int, ts1: int, wall_s: float) -> None:
        """A TIMESYNC response (tc1 != 0) arrived on ``link``, echoing ``ts1``.

        An answer to an older request from a late client shows it is alive and catching up:
        it is waited for again (with a fresh budget) until it answers the newest.
        """
        client = self.clients.get(link)
        if client is None or client.owed_token is None:
            return
        client.answered += 1
        if ts1 >= client.owed_token:
            client.owed_token = None
            client.late = False
        elif client.late:
            client.late = False
            client.owed_since_wall_s = wall_s

    def owing(self) -> list[Client]:
        """Joined clients that owe an answer and are not late: the ones to wait for."""
        return [c for c in self.clients.values() if c.owed_token is not None and not c.late]

    def wait_s(self, wall_s: float) -> float:
        """Wall seconds until the first owed answer runs out of budget (0 if one has)."""
        owing = self.owing()
        if not owing:
            return 0.0
        return max(0.0, min(c.owed_since_wall_s for c in owing) + self.timeout_s - wall_s)

    def expire(self, wall_s: float, sim_time_s: float) -> list[Client]:
        """Mark the clients whose budget ran out as late; return them."""
        out = []
        for c in self.owing():
            if wall_s - c.owed_since_wall_s >= self.timeout_s:
                c.late = True
                c.late_count += 1
                self.late_events.append({"t_s": round(sim_time_s, 6), "link": c.link,
                                         "waited_wall_s": round(wall_s - c.owed_since_wall_s,
                                                                3)})
                out.append(c)
        return out

    def summary(self) -> dict[str, Any]:
        """For the truth log: how often a companion was late, and when."""
        return {"timeout_s": self.timeout_s, "late_replies": len(self.late_events),
                "late": list(self.late_events)}
