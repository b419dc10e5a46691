"""The Monte Carlo study: a scenario over random plants, its chunks' store and workers."""
