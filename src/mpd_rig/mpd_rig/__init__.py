"""The rig: the three cores composed, in sub-packages by job (docs/architecture.md, "Packages").

``offline`` (the offline run), ``analysis`` (KPIs, linearised loop, margins, the benchmark's
tests, the paper's claims), ``montecarlo``, ``design``, ``bags``, ``observers`` (monitor,
recorder), ``processes`` (starting the rig) and ``cli``; ``scenarios`` and ``timeseries`` (the
run's columns and their CSV) under them all.
"""
