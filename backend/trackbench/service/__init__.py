"""What the API runs besides HTTP: the run manager, the live hub, the bench monitor."""
