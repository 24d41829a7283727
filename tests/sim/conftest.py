"""Shared fixtures of the Drake tests: scenes are built once per module."""
