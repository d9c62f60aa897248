"""The service replayed in process: a recorded tlog in, the same decisions out, no sockets.

A lockstep voyage is recorded first (the real `papf-companion run` against sitl-boat). Its
companion.tlog holds both directions in the order the service saw and sent them. The vehicle's
messages are then fed, one by one, to a fresh CompanionService with no transport (a sink takes
what it sends) and a wall clock that barely moves: after each message it must send exactly
what the live service sent after that message (same types, same fields: targets, commands,
heartbeats, lockstep answers). In lockstep every decision is a function of the vehicle's
messages, so anything else is a change of behaviour.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from support.loop import run_loop, tlog_messages

from papf_companion.mavlink.codec import MavCodec
from papf_companion.service.app import CompanionService
from papf_companion.service.config import load_service_config

pytestmark = pytest.mark.sitl

TARGET_TYPES = ("SET_ATTITUDE_TARGET", "SET_POSITION_TARGET_GLOBAL_INT")


class Sink:
    """A transport that keeps what is sent."""

    peer = "replay"

    def __init__(self) -> None:
        self.data: list[bytes] = []

    def send(self, data: bytes) -> None:
        self.data.append(data)


def decisions(msgs: list[Any]) -> list[dict[str, Any]]:
    return [m.to_dict() for m in msgs]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> Path:
    res = run_loop(tmp_path_factory.mktemp("replay"), "crossing_starboard.yaml")
    assert res.service_rc == 0, res.service_stderr[-2000:]
    assert res.events_of("finished"), "the recorded voyage did not reach its goal"
    return res.out


def test_replayed_tlog_makes_the_same_decisions(recorded: Path, tmp_path: Path) -> None:
    assert replay_and_compare(recorded, tmp_path) > 100


def replay_and_compare(recorded: Path, tmp_path: Path) -> int:
    """Replay `recorded`/companion.tlog through a fresh service; returns the targets sent
    (the same number as the live run's, each after the same vehicle message)."""
    cfg = load_service_config(recorded / "service.yaml")
    ours = (cfg.connection.source_system, cfg.connection.source_component)
    log = tlog_messages(recorded / "companion.tlog")
    # the recording as (vehicle message, what the live service sent after it)
    steps: list[tuple[Any, list[Any]]] = []
    for msg in log:
        if (msg.get_srcSystem(), msg.get_srcComponent()) == ours:
            if steps:
                steps[-1][1].append(msg)
            else:  # before any vehicle message: only the lockstep join request
                assert msg.get_type() == "TIMESYNC" and msg.tc1 == 0
        else:
            steps.append((msg, []))
    live_targets = sum(m.get_type() in TARGET_TYPES for _, sent in steps for m in sent)
    assert live_targets > 100, "the recording has too few targets to judge by"

    wall = [1000.0]

    def tick_wall() -> float:
        wall[0] += 1e-6
        return wall[0]

    svc = CompanionService(cfg, log_dir=tmp_path / "logs", wall=tick_wall, exit_when_done=True)
    sink = Sink()
    svc.transport = sink  # type: ignore[assignment]
    parse = MavCodec(255, 190)
    replay_targets = 0
    for i, (msg, live_sent) in enumerate(steps):
        sink.data.clear()
        svc.on_bytes(msg.get_msgbuf())
        sent = [m for chunk in sink.data for m in parse.feed(chunk)]
        replay_targets += sum(m.get_type() in TARGET_TYPES for m in sent)
        got, want = decisions(sent), decisions(live_sent)
        if got != want:
            first = next((g, w) for g, w in zip(got + [{}] * len(want), want + [{}] * len(got),
                                                 strict=False) if g != w)
            raise AssertionError(f"after vehicle message {i} ({msg.get_type()}) the replay "
                                 f"sent {first[0]}, the live run {first[1]}")
    svc.close_logs()
    assert replay_targets == live_targets
    assert svc.status.finished and svc.done.is_set()
    return replay_targets
