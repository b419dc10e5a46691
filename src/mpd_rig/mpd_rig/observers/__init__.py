"""The ROS observers of a run (monitor, recorder): their start-up gate and the run's assembly
into time-series columns."""
