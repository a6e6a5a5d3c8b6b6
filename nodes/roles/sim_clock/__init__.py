"""The simulation clock driver: publishes ``/clock`` and paces the run."""
