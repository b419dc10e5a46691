"""Simulated MPD rig: Kaasa's simplified hydraulics (Li, Hovakimyan, Kaasa, eq. 1)."""
