"""The controller designs' numbers: the plant across the envelope, the adaptation's reach, the
design front."""
