"""AIS from NMEA 0183 (AIVDM/AIVDO): `decode` (sentences -> AisSample), `source` (the
`contacts.nmea` URL) and `reader` (the asyncio UDP/serial reader).

Nothing is imported here: pyais takes about 0.3 s to import, which only a service with an
NMEA feed should pay.
"""
