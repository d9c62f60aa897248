"""The service's MAVLink layer: a sans-IO core under a thin asyncio transport.

``codec`` turns bytes into messages and back, ``messages`` builds what the companion sends
(SI in, MAVLink units out), ``vehicle`` (with its parts ``commands``, ``param_reads``,
``statustext``, ``readiness``) and ``mission`` are state machines fed ``(message, now_s)``,
``events`` are what they report. Only ``transport`` does I/O on links;
``tlog`` writes telemetry logs.
"""
