"""NMEA AIVDM/AIVDO -> AisSample: the conversions, checksums, multi-part, static merge, own ship."""

from __future__ import annotations

import math

import pytest
from pyais.encode import encode_dict

from papf_companion.estimation.samples import AisSample, Rejected
from papf_companion.nmea.decode import KNOT_MPS, NmeaAisDecoder

MMSI = 235000001


def _sentences(fields: dict, kind: str = "VDM", seq_id: int | None = None) -> list[str]:
    return encode_dict(fields, talker_id="AI", sentence_type=kind, seq_id=seq_id)


def _position(**over) -> dict:
    fields = {"type": 1, "mmsi": MMSI, "status": 0, "turn": 0.0, "speed": 10.0,
              "accuracy": 1, "lat": 50.78, "lon": -1.2, "course": 90.0, "heading": 92}
    fields.update(over)
    return fields


def _static(**over) -> dict:
    fields = {"type": 5, "mmsi": MMSI, "shipname": "RED FUNNEL", "callsign": "MRFA1",
              "ship_type": 60, "to_bow": 60, "to_stern": 30, "to_port": 8, "to_starboard": 9}
    fields.update(over)
    return fields


def _feed(dec: NmeaAisDecoder, sentences: list[str], now_s: float = 0.0) -> list:
    out = []
    for s in sentences:
        out += dec.feed_line(s, now_s)
    return out


def test_class_a_position_report_in_si_and_enu():
    dec = NmeaAisDecoder()
    [sample] = _feed(dec, _sentences(_position(turn=20.0)))
    assert isinstance(sample, AisSample)
    assert sample.mmsi == MMSI
    assert sample.lat_deg == pytest.approx(50.78, abs=1e-6)
    assert sample.lon_deg == pytest.approx(-1.2, abs=1e-6)
    assert sample.speed_mps == pytest.approx(10.0 * KNOT_MPS)
    assert sample.cog_enu_rad == pytest.approx(0.0, abs=1e-9)  # 090 compass = east
    assert sample.heading_enu_rad == pytest.approx(math.radians(-2.0))
    # ROT code round(4.733 * sqrt(20)) = 21 -> (21 / 4.733)^2 = 19.7 -> pyais rounds to 20
    # deg/min to starboard: ENU negative (clockwise)
    assert sample.turn_rate_radps == pytest.approx(math.radians(-20.0 / 60.0))
    assert sample.position_accurate is True
    assert sample.tslc_s == 0.0
    assert sample.length_m is None and sample.name == ""
    assert dec.counters["position_reports"] == 1


@pytest.mark.parametrize("kind", [2, 3])
def test_types_2_and_3_are_position_reports_too(kind):
    [sample] = _feed(NmeaAisDecoder(), _sentences(_position(type=kind, status=5)))
    assert isinstance(sample, AisSample) and sample.nav_status == 5


def test_not_available_values_become_none():
    dec = NmeaAisDecoder()
    [sample] = _feed(dec, _sentences(_position(speed=102.3, course=360.0, heading=511,
                                               turn=-128)))
    assert isinstance(sample, AisSample)
    assert sample.speed_mps is None and sample.cog_enu_rad is None
    assert sample.heading_enu_rad is None and sample.turn_rate_radps is None


def test_sign_only_turn_rate_is_no_rate():
    [sample] = _feed(NmeaAisDecoder(), _sentences(_position(turn=127)))
    assert isinstance(sample, AisSample) and sample.turn_rate_radps is None


def test_position_not_available_and_implausible_speed_are_rejected_not_raised():
    dec = NmeaAisDecoder()
    [bad] = _feed(dec, _sentences(_position(lat=91.0, lon=181.0)))
    assert isinstance(bad, Rejected) and bad.field == "lat"
    [fast] = _feed(dec, _sentences(_position(speed=90.0)))  # 46 m/s
    assert isinstance(fast, Rejected) and fast.field == "speed" and "plausible" in fast.reason
    [high] = _feed(dec, _sentences(_position(speed=102.2)))
    assert isinstance(high, Rejected) and "102.2" in high.reason
    assert dec.counters["rejected"] == 3


def test_type_5_is_two_sentences_and_its_static_data_joins_later_position_reports():
    dec = NmeaAisDecoder()
    static = _sentences(_static(), seq_id=3)
    assert len(static) == 2
    assert _feed(dec, static) == []  # static data alone is no contact
    [sample] = _feed(dec, _sentences(_position()))
    assert isinstance(sample, AisSample)
    assert sample.name == "RED FUNNEL" and sample.callsign == "MRFA1"
    assert sample.length_m == 90.0 and sample.beam_m == 17.0
    assert sample.vessel_type == 60
    assert dec.counters["static_reports"] == 1


def test_a_missing_second_fragment_drops_the_group_and_later_messages_still_decode():
    dec = NmeaAisDecoder()
    first, second = _sentences(_static(), seq_id=1)
    dec.feed_line(first, 0.0)
    dec.feed_line(first, 0.1)  # a new first part before the second: the old group is lost
    assert dec.counters["fragments_dropped"] == 1
    dec.feed_line(second, 0.2)
    assert dec.static[MMSI].length_m == 90.0
    dec.feed_line(second, 0.3)  # a second part with no first
    assert dec.counters["fragments_dropped"] == 2


def test_a_group_older_than_the_timeout_is_dropped():
    dec = NmeaAisDecoder(fragment_timeout_s=2.0)
    first, second = _sentences(_static(), seq_id=2)
    dec.feed_line(first, 0.0)
    dec.feed_line(second, 5.0)
    assert MMSI not in dec.static
    assert dec.counters["fragments_dropped"] == 2  # the stale group, then the orphan part


def test_bad_checksum_and_garbage_are_counted_not_raised():
    dec = NmeaAisDecoder()
    [good] = _sentences(_position())
    body, checksum = good.rsplit("*", 1)
    wrong = f"{body}*{(int(checksum, 16) ^ 0x55):02X}"
    assert dec.feed_line(wrong, 0.0) == []
    assert dec.counters["bad_checksum"] == 1
    for junk in ("!AIVDM,1,1,,A,,0*00", "!AIVDM,x,y", "$GPGGA,123519,4807.038,N*47",
                 "\xff\xfe", "!AIVDM,1,1,,A,13P7@h@41WwrPL0M3WrbV8L1P000"):
        assert dec.feed_line(junk, 0.0) == []
    assert dec.counters["malformed"] + dec.counters["not_ais"] >= 4
    [sample] = dec.feed_line(good, 0.0)
    assert isinstance(sample, AisSample)


def test_class_b_18_with_24_parts_a_and_b():
    dec = NmeaAisDecoder()
    mmsi = 235900002
    _feed(dec, _sentences({"type": 24, "mmsi": mmsi, "partno": 0, "shipname": "SEA WITCH"}))
    _feed(dec, _sentences({"type": 24, "mmsi": mmsi, "partno": 1, "ship_type": 37,
                           "callsign": "2ABC3", "to_bow": 6, "to_stern": 4, "to_port": 2,
                           "to_starboard": 1}))
    [sample] = _feed(dec, _sentences({"type": 18, "mmsi": mmsi, "speed": 5.0, "accuracy": 0,
                                      "lat": 50.7, "lon": -1.3, "course": 180.0,
                                      "heading": 511}))
    assert isinstance(sample, AisSample)
    assert sample.name == "SEA WITCH" and sample.callsign == "2ABC3"
    assert sample.length_m == 10.0 and sample.beam_m == 3.0 and sample.vessel_type == 37
    assert sample.cog_enu_rad == pytest.approx(-math.pi / 2)
    assert sample.turn_rate_radps is None and sample.nav_status == 15
    assert sample.position_accurate is False


def test_class_b_19_carries_position_and_static_data_at_once():
    dec = NmeaAisDecoder()
    [sample] = _feed(dec, _sentences({"type": 19, "mmsi": 235900003, "speed": 3.0,
                                      "lat": 50.71, "lon": -1.31, "course": 0.0,
                                      "heading": 0, "shipname": "OLD GAFFER", "ship_type": 36,
                                      "to_bow": 8, "to_stern": 4, "to_port": 2,
                                      "to_starboard": 2}))
    assert isinstance(sample, AisSample)
    assert sample.name == "OLD GAFFER" and sample.length_m == 12.0 and sample.beam_m == 4.0
    assert sample.cog_enu_rad == pytest.approx(math.pi / 2)


def test_own_ship_from_aivdo_is_learned_and_ignored_in_aivdm():
    dec = NmeaAisDecoder()
    own = 235111111
    assert _feed(dec, _sentences(_position(mmsi=own), kind="VDO")) == []
    assert dec.own_mmsi == own
    assert _feed(dec, _sentences(_position(mmsi=own))) == []  # our own echo as AIVDM
    assert dec.counters["own_ship"] == 2
    [other] = _feed(dec, _sentences(_position()))
    assert isinstance(other, AisSample) and other.mmsi == MMSI


def test_configured_own_mmsi_is_ignored_from_the_start():
    dec = NmeaAisDecoder(own_mmsi=MMSI)
    assert _feed(dec, _sentences(_position())) == []
    assert dec.counters["own_ship"] == 1
    with pytest.raises(ValueError, match="own_mmsi"):
        NmeaAisDecoder(own_mmsi=0)


def test_feed_splits_lines_across_reads_like_a_serial_port():
    dec = NmeaAisDecoder()
    text = "".join(s + "\r\n" for s in _sentences(_static()) + _sentences(_position()))
    data = text.encode()
    out = []
    for i in range(0, len(data), 7):
        out += dec.feed(data[i:i + 7], 0.0)
    [sample] = out
    assert isinstance(sample, AisSample) and sample.length_m == 90.0
    [good] = _sentences(_position(mmsi=MMSI + 1))
    assert dec.feed(good.encode(), 0.0) == []  # no line end yet
    [late] = dec.flush(0.0)
    assert isinstance(late, AisSample) and late.mmsi == MMSI + 1


def test_unsupported_types_are_counted():
    dec = NmeaAisDecoder()
    assert _feed(dec, _sentences({"type": 4, "mmsi": 2320001, "lat": 50.0, "lon": -1.0})) == []
    assert dec.counters["unsupported_type"] == 1


def test_same_sample_as_the_mavlink_path_for_the_same_report():
    """The tracker must not care which way a report came: NMEA and AIS_VESSEL agree."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from papf_companion.estimation.decode import decode_ais_vessel

    dec = NmeaAisDecoder()
    _feed(dec, _sentences(_static()))
    [nmea] = _feed(dec, _sentences(_position(speed=12.3, course=271.4, heading=270)))
    flags = 1 | 2 | 4 | 64 | 2048 | 4096
    velocity = int(12.3 * KNOT_MPS * 100)
    def ap_ais_e7(deg: float) -> int:  # AP_AIS: 1/10000 minute -> degE7, truncated
        return int(round(deg * 600000) * (1e7 / 600000))

    msg = mavlink.MAVLink_ais_vessel_message(
        MMSI, ap_ais_e7(50.78), ap_ais_e7(-1.2), 27140, 27000, velocity, 0, 0, 60, 60, 30,
        8, 9, b"MRFA1", b"RED FUNNEL", 0, flags)
    mav = decode_ais_vessel(msg)
    assert isinstance(mav, AisSample) and isinstance(nmea, AisSample)
    # exactly equal: a report heard both ways is one repeat to the tracker, not two fixes
    assert (nmea.lat_deg, nmea.lon_deg) == (mav.lat_deg, mav.lon_deg)
    assert nmea.speed_mps == pytest.approx(mav.speed_mps, abs=0.01)
    assert nmea.cog_enu_rad == pytest.approx(mav.cog_enu_rad, abs=1e-6)
    assert nmea.heading_enu_rad == pytest.approx(mav.heading_enu_rad, abs=1e-6)
    assert (nmea.length_m, nmea.beam_m, nmea.name, nmea.callsign) == \
        (mav.length_m, mav.beam_m, mav.name, mav.callsign)


def test_a_report_heard_by_both_paths_is_fused_once():
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    from papf_companion.estimation.contacts import ContactParams, ContactTracker
    from papf_companion.estimation.decode import decode_ais_vessel
    from papf_companion.geodesy import LocalFrame

    dec = NmeaAisDecoder()
    [nmea] = _feed(dec, _sentences(_position(lat=50.781234, lon=-1.203456)))
    e7 = [int(round(d * 600000) * (1e7 / 600000)) for d in (50.781234, -1.203456)]
    mav = decode_ais_vessel(mavlink.MAVLink_ais_vessel_message(
        MMSI, e7[0], e7[1], 9000, 9200, int(10.0 * KNOT_MPS * 100), 0, 0, 0, 0, 0, 0, 0,
        b"", b"", 0, 1 | 2 | 4))
    tracker = ContactTracker(ContactParams(), LocalFrame(50.78, -1.2))
    assert tracker.update(nmea, 100.0).accepted
    again = tracker.update(mav, 100.2)
    assert again.ignored and "repeat" in again.reason
