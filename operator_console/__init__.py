"""Operator console: scripted, keyboard and joystick command input."""
