"""Instrument panel (rerun): h-V corridor, footprint, attitude."""
