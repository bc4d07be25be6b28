"""What the layers hand each other, in one place each: the recorded channels, plans and steps,
events and their causes, the worker's messages to the service, a run's verdict.

A leaf package: it imports the physics types a step carries and nothing of the worker, the
service, the store or the API, so that every one of them can depend on it.
"""
