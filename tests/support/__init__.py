"""Helpers shared by the tests (on the path via pytest's `pythonpath`)."""
