"""The companion service: MAVLink in, estimation, planning, guided targets out (asyncio)."""
