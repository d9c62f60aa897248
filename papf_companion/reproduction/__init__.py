"""The paper's reproduction: the kinematic loop, the three experiments and their figures."""
