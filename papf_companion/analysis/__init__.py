"""Offline analysis of MAVLink telemetry logs (.tlog) from any ArduPilot vehicle.

`tlog.read_tlog` scans a log (counting everything, decoding only what is needed);
`summary.analyze` turns the scan, an optional chart and the service's event log into the
summary.json document and the series behind the figures; `command` is `papf-companion analyze`.
The package imports nothing itself, so the command line starts quickly for other commands.
"""
