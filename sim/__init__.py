"""Simulated world and experiment runner."""
