"""The bench over CAN: the protocol (a .dbc file), the bus factory, the loopback hub, the twin."""
