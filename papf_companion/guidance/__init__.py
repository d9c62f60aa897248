"""Guidance: goals, the engagement policy and the safety layer (pure state machines)."""
