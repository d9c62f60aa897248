"""The emulated vehicle's MAVLink identity, and the addresses and severities of what it sends.

Shared by the autopilot's parts (core, mode entry and run, AUTO, arming) so none of them
imports another for a constant.
"""

SYSID = 1
COMPID = 1
BROADCAST: None = None
"""The ``link`` of an `Outgoing` that goes to every link."""

# MAV_SEVERITY
SEV_CRITICAL = 2
SEV_WARNING = 4
SEV_NOTICE = 5
SEV_INFO = 6
