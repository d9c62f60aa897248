"""`papf-companion demo`: the simulator and the service end to end, its summary and figure."""
