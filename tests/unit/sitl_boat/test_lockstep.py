"""The TIMESYNC lockstep: the books (join, tokens, owing, late), the autopilot's answers, and
the Simulation's handshake with a link that joined, all without sockets."""

from __future__ import annotations

import itertools
import json
import time
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink
from support.fakelink import FakeLink as _FakeLink

from sitl_boat.autopilot import Outgoing
from sitl_boat.cli import make_simulation
from sitl_boat.link import LinkEvent
from sitl_boat.lockstep import DEFAULT_TIMEOUT_S, Lockstep
from sitl_boat.scenario import default_scenario
from sitl_boat.sim import SimOptions, Simulation

# -- the books ---------------------------------------------------------------------------


def test_join_is_once_per_link_and_leaving_all_holds_time() -> None:
    ls = Lockstep()
    assert ls.timeout_s == DEFAULT_TIMEOUT_S
    assert not ls.holding  # nobody ever joined: nothing to wait for, time runs
    assert ls.join(3) is True
    assert ls.join(3) is False
    assert ls.join(4) is True
    assert set(ls.clients) == {3, 4}
    ls.leave(3)
    assert not ls.holding
    ls.leave(99)  # never joined: nothing happens
    ls.leave(4)
    assert ls.holding
    assert ls.join(5) is True
    assert not ls.holding


@pytest.mark.parametrize("timeout_s", [0.0, -1.0, float("nan")])
def test_a_timeout_that_is_not_positive_is_refused(timeout_s: float) -> None:
    with pytest.raises(ValueError, match="timeout"):
        Lockstep(timeout_s)


def test_tokens_increase_strictly_and_read_as_boot_time_in_ns() -> None:
    ls = Lockstep()
    times = [0.0, 0.0, 0.0, 0.02, 0.02, 1.5, 1.5, 1.5, 1.52, 3600.0]
    tokens = [ls.token(t) for t in times]
    assert all(b > a for a, b in itertools.pairwise(tokens))
    for t, tok, prev in zip(times, tokens, [None, *times], strict=False):
        if prev is None or t > prev:  # time advanced: the token is the boot time in ns
            assert tok == round(t * 1e9)
        else:  # the same frame: a count on top, still within a microsecond of it
            assert 0 < tok - round(t * 1e9) < 1000


def test_sent_only_books_joined_links_and_the_budget_starts_at_the_first_unanswered() -> None:
    ls = Lockstep(timeout_s=2.0)
    ls.sent(1, 10, wall_s=5.0)  # not joined: a watcher owes nothing
    assert ls.owing() == []
    ls.join(1)
    ls.sent(1, 10, wall_s=5.0)
    ls.sent(1, 11, wall_s=6.0)  # still owing: the budget runs from the first request
    (client,) = ls.owing()
    assert client.owed_token == 11
    assert ls.wait_s(6.5) == pytest.approx(5.0 + 2.0 - 6.5)
    assert ls.wait_s(9.0) == 0.0


def test_an_answer_to_the_newest_clears_an_older_one_does_not() -> None:
    ls = Lockstep(timeout_s=2.0)
    ls.join(1)
    ls.sent(1, 100, 0.0)
    ls.sent(1, 200, 0.1)
    ls.answer(1, 100, 0.2)  # the first request's answer: the second is still owed
    assert [c.link for c in ls.owing()] == [1]
    assert ls.clients[1].answered == 1
    ls.answer(1, 200, 0.3)
    assert ls.owing() == []
    assert ls.clients[1].answered == 2
    assert ls.wait_s(0.3) == 0.0
    ls.answer(1, 200, 0.4)  # nothing owed: not counted
    ls.answer(7, 200, 0.4)  # not joined: ignored
    assert ls.clients[1].answered == 2


def test_wait_is_for_the_client_whose_budget_runs_out_first() -> None:
    ls = Lockstep(timeout_s=1.0)
    for link in (1, 2, 3):
        ls.join(link)
    ls.sent(1, 1, wall_s=10.4)
    ls.sent(2, 2, wall_s=10.1)
    # link 3 owes nothing and does not count
    assert ls.wait_s(10.5) == pytest.approx(10.1 + 1.0 - 10.5)
    ls.answer(2, 2, 10.6)
    assert ls.wait_s(10.6) == pytest.approx(10.4 + 1.0 - 10.6)


def test_expire_marks_late_once_and_records_sim_time_and_wall_wait() -> None:
    ls = Lockstep(timeout_s=1.0)
    ls.join(1)
    ls.join(2)
    ls.sent(1, 5, wall_s=100.0)
    ls.sent(2, 6, wall_s=100.5)
    assert ls.expire(100.9, sim_time_s=7.0) == []
    late = ls.expire(101.25, sim_time_s=7.25)
    assert [c.link for c in late] == [1]
    assert ls.clients[1].late and ls.clients[1].late_count == 1
    assert [c.link for c in ls.owing()] == [2]  # a late client is not waited for
    assert ls.late_events == [{"t_s": 7.25, "link": 1, "waited_wall_s": 1.25}]
    assert ls.wait_s(101.25) == pytest.approx(100.5 + 1.0 - 101.25)
    # later: only link 2 runs out; link 1 is not marked (nor recorded) again
    late = ls.expire(104.0, sim_time_s=7.3)
    assert [c.link for c in late] == [2]
    assert ls.clients[1].late_count == 1
    assert [e["link"] for e in ls.late_events] == [1, 2]
    assert ls.late_events[1]["waited_wall_s"] == pytest.approx(3.5)
    assert ls.owing() == [] and ls.wait_s(104.0) == 0.0


def test_a_late_client_answering_an_older_request_is_waited_for_again_with_a_fresh_budget(
) -> None:
    ls = Lockstep(timeout_s=1.0)
    ls.join(1)
    ls.sent(1, 10, wall_s=0.0)
    ls.expire(1.0, sim_time_s=0.0)
    ls.sent(1, 20, wall_s=1.5)  # the sim went on without it and asked again
    assert ls.owing() == []
    ls.answer(1, 10, wall_s=4.0)  # alive: it answers the old request
    assert [c.link for c in ls.owing()] == [1]
    assert not ls.clients[1].late
    assert ls.clients[1].owed_token == 20
    assert ls.wait_s(4.0) == pytest.approx(1.0)  # the budget starts at the answer
    assert ls.expire(4.9, 0.1) == []
    ls.answer(1, 20, wall_s=4.95)
    assert ls.owing() == [] and not ls.clients[1].late


def test_a_late_client_answering_the_newest_is_caught_up() -> None:
    ls = Lockstep(timeout_s=1.0)
    ls.join(1)
    ls.sent(1, 10, 0.0)
    ls.expire(2.0, 0.5)
    ls.answer(1, 10, 2.5)
    assert not ls.clients[1].late and ls.clients[1].owed_token is None
    ls.sent(1, 11, 3.0)  # owed again: the budget starts at this request
    assert ls.wait_s(3.0) == pytest.approx(1.0)


def test_summary_lists_the_late_replies() -> None:
    ls = Lockstep(timeout_s=0.5)
    assert ls.summary() == {"timeout_s": 0.5, "late_replies": 0, "late": []}
    ls.join(2)
    ls.sent(2, 1, 0.0)
    ls.expire(0.75, 12.5)
    s = ls.summary()
    assert s["timeout_s"] == 0.5 and s["late_replies"] == 1
    assert s["late"] == [{"t_s": 12.5, "link": 2, "waited_wall_s": 0.75}]
    s["late"].clear()  # a copy: the books are not changed through it
    assert len(ls.late_events) == 1


# -- the autopilot answers TIMESYNC requests ------------------------------------------------


def _timesyncs(h: Any) -> list[tuple[int | None, Any]]:
    return [(link, m) for link, m in h.out if m.get_type() == "TIMESYNC"]


def test_the_autopilot_answers_a_request_on_its_link_with_boot_time_and_ts1_echoed(
        harness) -> None:
    h = harness
    h.run(1.24)
    h.clear()
    h.send(h.gcs.timesync_encode(0, 987_654_321_012), link=2)
    ((link, answer),) = _timesyncs(h)
    assert link == 2
    assert answer.ts1 == 987_654_321_012
    assert abs(answer.tc1 - h.now * 1e9) <= 1.0


def test_the_autopilot_answer_at_boot_time_zero_is_not_a_request(harness) -> None:
    h = harness
    assert h.now == 0.0
    h.send(h.gcs.timesync_encode(0, 5))
    ((_, answer),) = _timesyncs(h)
    assert answer.tc1 != 0  # tc1 0 would read as a request
    assert 0 < answer.tc1 < 1_000_000  # and it still says (about) boot time 0
    assert answer.ts1 == 5


def test_the_autopilot_does_not_answer_a_response(harness) -> None:
    h = harness
    h.run(0.5)
    h.clear()
    h.send(h.gcs.timesync_encode(123, 456))
    h.send(h.gcs.timesync_encode(-1, 0))
    assert _timesyncs(h) == []
    assert h.ap.counters.malformed == 0


# -- the Simulation's handshake --------------------------------------------------------------




def _decode(data: list[bytes]) -> list[Any]:
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    out = []
    for chunk in data:
        out.extend(parser.parse_buffer(chunk) or [])
    return out


def _is_request(m: Any) -> bool:
    return m.get_type() == "TIMESYNC" and m.tc1 == 0


@pytest.fixture
def sim() -> Simulation:
    return Simulation(default_scenario(), SimOptions(listens=[], speedup=None,
                                                     lockstep_timeout_s=0.05))


def _client() -> Any:
    return mavlink.MAVLink(None, srcSystem=255, srcComponent=190)


def _join(sim: Simulation, link_id: int, gcs: Any, ts1: int = 42) -> _FakeLink:
    link = _FakeLink()
    sim.hub.links[link_id] = link  # type: ignore[assignment]
    sim._handle([LinkEvent("open", link_id)])
    sim._handle([LinkEvent("data", link_id, gcs.timesync_encode(0, ts1).pack(gcs))])
    return link


def test_a_request_joins_and_the_reply_is_followed_by_our_request(sim: Simulation) -> None:
    assert sim.lockstep is not None
    link = _join(sim, 7, _client())
    assert 7 in sim.lockstep.clients
    msgs = _decode(link.sent)
    assert [m.get_type() for m in msgs] == ["TIMESYNC", "TIMESYNC"]
    answer, request = msgs
    assert answer.tc1 != 0 and answer.ts1 == 42  # the autopilot's answer
    assert _is_request(request)  # and the request that ends what the link was sent
    (client,) = sim.lockstep.owing()
    assert client.link == 7 and client.owed_token == request.ts1


def test_a_broadcast_to_a_joined_link_ends_with_a_request_and_the_answer_clears_it(
        sim: Simulation) -> None:
    ls = sim.lockstep
    assert ls is not None
    gcs = _client()
    link = _join(sim, 7, gcs)
    watcher = _FakeLink()
    sim.hub.links[8] = watcher  # type: ignore[assignment]
    first_token = ls.clients[7].owed_token
    assert first_token is not None
    link.sent.clear()
    hb = mavlink.MAVLink_heartbeat_message(11, 3, 1, 0, 4, 3)
    sim._send([Outgoing(None, hb), Outgoing(None, hb)])
    msgs = _decode(link.sent)
    assert [m.get_type() for m in msgs] == ["HEARTBEAT", "HEARTBEAT", "TIMESYNC"]
    request = msgs[-1]
    assert _is_request(request) and request.ts1 > first_token
    assert [m.get_type() for m in _decode(watcher.sent)] == ["HEARTBEAT", "HEARTBEAT"]
    assert [c.link for c in ls.owing()] == [7]
    assert ls.clients[7].owed_token == request.ts1
    # the answer to the older request does not clear the newer one
    link.sent.clear()
    sim._handle([LinkEvent("data", 7, gcs.timesync_encode(1, first_token).pack(gcs))])
    assert [c.link for c in ls.owing()] == [7]
    sim._handle([LinkEvent("data", 7, gcs.timesync_encode(1, request.ts1).pack(gcs))])
    assert ls.owing() == []
    assert link.sent == []  # a response is not answered, so nothing new is owed either


def test_frame_tokens_are_the_frames_boot_time_in_ns(sim: Simulation) -> None:
    link = _join(sim, 7, _client())
    gcs = _client()
    tokens: list[tuple[float, int]] = []
    for _ in range(160):  # 3.2 s: the 1 Hz heartbeat at least
        link.sent.clear()
        t = sim.world.time_s
        sim.frame()
        requests = [m for m in _decode(link.sent) if _is_request(m)]
        assert len(requests) <= 1  # one request ends a frame's telemetry
        if requests:
            tokens.append((t, requests[0].ts1))
            sim._handle([LinkEvent("data", 7, gcs.timesync_encode(1, requests[0].ts1)
                                   .pack(gcs))])
    assert len(tokens) >= 3, "the frames sent the joined link nothing"
    values = [tok for _, tok in tokens]
    assert all(b > a for a, b in itertools.pairwise(values))
    for t, tok in tokens[1:]:
        assert tok == round(t * 1e9)


def test_closing_a_joined_link_holds_time(sim: Simulation) -> None:
    ls = sim.lockstep
    assert ls is not None
    _join(sim, 7, _client())
    assert not ls.holding
    sim._handle([LinkEvent("close", 7)])
    del sim.hub.links[7]
    assert ls.holding
    assert sim._lockstep_wait() is False  # time stands still


def test_lockstep_wait_goes_on_at_once_when_the_answer_is_in(sim: Simulation) -> None:
    ls = sim.lockstep
    assert ls is not None
    gcs = _client()
    _join(sim, 7, gcs)
    token = ls.clients[7].owed_token
    assert token is not None
    sim.hub._pending.append(LinkEvent("data", 7, gcs.timesync_encode(1, token).pack(gcs)))
    ls.timeout_s = 60.0  # a wait for the budget would show as a late event or a hang
    assert sim._lockstep_wait() is True
    assert ls.late_events == [] and ls.clients[7].owed_token is None


def test_lockstep_wait_goes_on_without_a_silent_client_after_the_budget(
        sim: Simulation) -> None:
    ls = sim.lockstep
    assert ls is not None
    _join(sim, 7, _client())
    t0 = time.monotonic()
    assert sim._lockstep_wait() is True
    assert time.monotonic() - t0 >= ls.timeout_s
    assert ls.clients[7].late and len(ls.late_events) == 1
    assert ls.late_events[0]["t_s"] == pytest.approx(sim.world.time_s)
    assert ls.late_events[0]["waited_wall_s"] >= ls.timeout_s


def test_may_start_waits_for_a_join_or_the_budget(sim: Simulation) -> None:
    ls = sim.lockstep
    assert ls is not None
    assert sim._may_start() is False  # no link at all
    sim.hub.links[3] = _FakeLink()  # type: ignore[assignment]
    assert sim._may_start() is False  # a link, not joined, budget not spent
    time.sleep(ls.timeout_s + 0.01)
    assert sim._may_start() is True  # a watcher alone starts it after the budget
    other = Simulation(default_scenario(), SimOptions(listens=[], speedup=None))
    _join(other, 4, _client())
    assert other._may_start() is True  # a join starts it at once


def test_while_every_client_is_late_time_runs_at_the_real_rate(sim: Simulation) -> None:
    ls = sim.lockstep
    assert ls is not None
    gcs = _client()
    _join(sim, 7, gcs)
    token = ls.clients[7].owed_token
    assert token is not None
    assert sim._lockstep_wait() is True  # the budget spent: link 7 is late
    t0 = time.monotonic()
    for _ in range(6):
        assert sim._lockstep_wait() is True
    assert time.monotonic() - t0 >= 5 * sim.dt_s  # a frame per dt of wall time
    # it answers: waited for again, and frames run back to back
    sim.hub._pending.append(LinkEvent("data", 7, gcs.timesync_encode(1, token).pack(gcs)))
    for _ in range(6):
        assert sim._lockstep_wait() is True
        assert sim._late_clock is None  # not paced: back to back
    assert not ls.clients[7].late and len(ls.late_events) == 1


def test_the_truth_log_summary_counts_the_late_replies(tmp_path: Path) -> None:
    truth = tmp_path / "truth.jsonl"
    sim = Simulation(default_scenario(), SimOptions(listens=[], speedup=None,
                                                    lockstep_timeout_s=0.05,
                                                    truth_path=truth))
    ls = sim.lockstep
    assert ls is not None
    _join(sim, 7, _client())
    assert sim._lockstep_wait() is True  # link 7 never answers
    sim._handle([LinkEvent("close", 7)])
    del sim.hub.links[7]
    sim.shutdown()
    last = json.loads(truth.read_text().splitlines()[-1])
    assert last["summary"]["lockstep"] == ls.summary()
    assert last["summary"]["lockstep"]["late_replies"] == 1


def test_cli_lockstep_flags() -> None:
    sim = make_simulation(["--lockstep", "--lockstep-timeout-s", "0.5"])
    assert sim.clock.lockstep
    assert sim.lockstep is not None and sim.lockstep.timeout_s == 0.5
    assert make_simulation(["--speedup", "2"]).lockstep is None  # no handshake when paced


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf"])
def test_cli_refuses_a_bad_lockstep_timeout(value: str,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        make_simulation(["--lockstep", "--lockstep-timeout-s", value])
    assert exc.value.code == 2
    assert "--lockstep-timeout-s" in capsys.readouterr().err


def test_cli_lockstep_and_speedup_exclude_each_other(
        capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        make_simulation(["--lockstep", "--speedup", "2"])
    assert exc.value.code == 2
    assert "--lockstep" in capsys.readouterr().err
