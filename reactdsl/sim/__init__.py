"""Simulation of a compiled task: integration at the controller rate and mode tracking."""
