"""The real-time server: pacing, the Zenoh bus, command intake and session recording."""
