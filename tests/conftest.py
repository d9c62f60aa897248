"""Settings for the whole test suite.

Hypothesis's per-example deadline (200 ms by default) is a wall-clock bound: on a machine whose
cores are busy with other work a correct property test ran past it and failed. The suite's
outcome must not depend on the load, so no property test has a deadline; speed is measured in
bench/.
"""

from hypothesis import settings

settings.register_profile("papf", deadline=None)
settings.load_profile("papf")
