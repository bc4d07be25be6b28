"""The worker: the real-time loop, plans, safety, and the run in its own process."""
