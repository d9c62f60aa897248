"""The simulator's output: pack what the autopilot queued for each link, batch a TCP
client's share into one write, end a lockstep client's share with the TIMESYNC request it
must answer, and log it all to the tlog.

A mixin of Simulation (sitl_boat.sim), kept apart so the loop reads as input -> frame ->
output; a message that cannot be packed is counted and dropped, never ends the run.
"""

from __future__ import annotations

import sys
import time
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl_boat.link import TcpLink

if TYPE_CHECKING:
    from sitl_boat.autopilot import Autopilot, MavCodec, Outgoing
    from sitl_boat.link import LinkHub
    from sitl_boat.lockstep import Lockstep
    from sitl_boat.tlog import TlogWriter
    from sitl_boat.world import World


class SendingMixin:
    """Simulation's sending side."""

    autopilot: Autopilot
    world: World
    hub: LinkHub
    lockstep: Lockstep | None
    tlog: TlogWriter | None
    epoch_unix_s: float
    _tlog_codec: MavCodec
    _encode_warned: set[str]

    def _flush(self) -> None:
        out = self.autopilot.take_outgoing()
        if out:
            self._send(out)

    def _send(self, out: list[Outgoing]) -> None:
        """Pack and send each message; one that cannot be packed is counted and dropped.

        What goes to one TCP client is sent in one write (a frame's telemetry, then the
        lockstep request): one wake-up of the reader instead of one per message.
        """
        links = self.hub.links
        tlog = self.tlog
        stamp = self.epoch_unix_s + self.world.time_s
        reached: set[int] = set()
        batches: dict[int, bytearray] = {}
        for item in out:
            first: bytes | None = None
            failed = False
            targets = list(links.items()) if item.link is None else \
                [(item.link, links[item.link])] if item.link in links else []
            for link_id, link in targets:
                data = link.codec.try_encode(item.msg)
                if data is None:
                    failed = True
                    break
                if isinstance(link, TcpLink):
                    batches.setdefault(link_id, bytearray()).extend(data)
                else:
                    link.send(data)
                reached.add(link_id)
                if first is None:
                    first = data
            if not failed and first is None and tlog is not None:
                first = self._tlog_codec.try_encode(item.msg)
                failed = first is None
            if failed:
                self._encode_failed(item.msg)
                continue
            if tlog is not None and first is not None:
                tlog.write(stamp, first)
        if self.lockstep is not None:
            self._request_answers(reached, stamp, batches)
        for link_id, buf in batches.items():
            link = links.get(link_id)
            if link is not None:
                link.send(bytes(buf))

    def _request_answers(self, reached: set[int], stamp: float,
                         batches: dict[int, bytearray]) -> None:
        """End what each joined client was just sent with a TIMESYNC request to answer."""
        ls = self.lockstep
        assert ls is not None
        for link_id in sorted(reached):
            link = self.hub.links.get(link_id)
            if link is None or link_id not in ls.clients:
                continue
            token = ls.token(self.autopilot.now_s)
            data = link.codec.try_encode(mavlink.MAVLink_timesync_message(0, token))
            if data is None:
                continue
            if link_id in batches:
                batches[link_id].extend(data)
            else:
                link.send(data)
            ls.sent(link_id, token, time.monotonic())
            if self.tlog is not None:
                self.tlog.write(stamp, data)

    def _encode_failed(self, msg: Any) -> None:
        """Count a message that could not be packed; say so once per message type."""
        counters = self.autopilot.counters
        counters.encode_failed += 1
        name = msg.get_type()
        if name not in self._encode_warned:
            self._encode_warned.add(name)
            print(f"sitl-boat: warning: dropped a {name} that could not be packed "
                  f"(counted in counters.encode_failed)", file=sys.stderr, flush=True)
