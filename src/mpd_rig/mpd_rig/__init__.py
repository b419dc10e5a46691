"""Composition of the three cores: offline simulation, scenarios, the rig's command-line tools."""
