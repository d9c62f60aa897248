"""What the operator at the ground station sees of the service: intent texts (STATUSTEXT),
live figures (NAMED_VALUE_FLOAT) and the mission-change watch. Pure: no I/O, no clock."""
