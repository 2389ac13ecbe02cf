"""pygame set-up for the console (docs/design.md 9.3): headless SDL drivers when there is no
display, joystick events in the background, no audio; and a virtual joystick through the SDL
inside the pygame wheel (ctypes), for trying a mapping without hardware and for tests.
"""
from __future__ import annotations

import ctypes
import glob
import os


def display_available() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class PygameMissing(ImportError):
    """pygame is an optional extra: only the keyboard window and the joystick need it."""


def import_pygame(headless: bool | None = None):
    """Import pygame with the console's SDL settings (they must be set before the import)."""
    if headless is None:
        headless = not display_available()
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    if headless:
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    try:
        import pygame
    except ImportError:
        raise PygameMissing("the keyboard window and the joystick need pygame, which is not "
                            "installed: pip install 'udoftt[console]' (scripts and the "
                            "terminal keyboard work without it)") from None

    if not pygame.display.get_init():
        pygame.display.init()          # the event queue lives in the video subsystem
    return pygame


class VirtualJoystick:
    """A virtual SDL joystick: attach, move axes, press buttons, detach.

    Axis positions are -1..1 (SDL's -32768..32767); pygame sees the changes as JOYAXISMOTION /
    JOYBUTTONDOWN events when it pumps its event queue.
    """

    def __init__(self, axes: int = 4, buttons: int = 8, hats: int = 1):
        pygame = import_pygame()
        libs = os.path.join(os.path.dirname(pygame.__file__), os.pardir, "pygame.libs")
        found = sorted(glob.glob(os.path.join(libs, "libSDL2-2*.so*")))
        if not found:
            raise RuntimeError(f"no libSDL2 in {os.path.normpath(libs)} (not a pygame wheel?)")
        sdl = ctypes.CDLL(found[0])
        sdl.SDL_JoystickAttachVirtual.restype = ctypes.c_int
        sdl.SDL_JoystickAttachVirtual.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int, ctypes.c_int]
        sdl.SDL_JoystickOpen.restype = ctypes.c_void_p
        sdl.SDL_JoystickOpen.argtypes = [ctypes.c_int]
        sdl.SDL_JoystickClose.argtypes = [ctypes.c_void_p]
        sdl.SDL_JoystickDetachVirtual.argtypes = [ctypes.c_int]
        sdl.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
        sdl.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
        self._sdl = sdl
        self._pygame = pygame
        pygame.joystick.init()
        self.device_index = sdl.SDL_JoystickAttachVirtual(1, axes, buttons, hats)
        if self.device_index < 0:
            raise RuntimeError("SDL_JoystickAttachVirtual failed")
        self._handle = sdl.SDL_JoystickOpen(self.device_index)

    def set_axis(self, axis: int, value: float) -> None:
        raw = int(round(max(-1.0, min(1.0, value)) * 32767))
        self._sdl.SDL_JoystickSetVirtualAxis(self._handle, axis, raw)

    def set_button(self, button: int, pressed: bool) -> None:
        self._sdl.SDL_JoystickSetVirtualButton(self._handle, button, 1 if pressed else 0)

    def detach(self) -> None:
        if self._handle:
            self._sdl.SDL_JoystickClose(self._handle)
            self._handle = None
            self._sdl.SDL_JoystickDetachVirtual(self.device_index)
