"""Keyboard mode in a pygame window: KEYDOWN events to pilot actions; the window shows the
status line and the key help. Without a display (SDL dummy driver) the same code runs on
posted events, which is how the tests drive it.
"""
from __future__ import annotations

KEY_NAMES = {"alpha_up": "Up", "alpha_down": "Down", "bank_left": "Left",
             "bank_right": "Right", "beta_left": "[", "beta_right": "]", "wings_level": "space",
             "mode": "m", "abort": "X (shift)", "burn": "b", "pause": "p", "faster": "+", "slower": "-",
             "reset": "r", "quit": "q / Esc", "help": "?"}


def key_actions(pygame) -> dict:
    k = pygame
    return {k.K_UP: "alpha_up", k.K_DOWN: "alpha_down", k.K_LEFT: "bank_left",
            k.K_RIGHT: "bank_right", k.K_LEFTBRACKET: "beta_left",
            k.K_RIGHTBRACKET: "beta_right", k.K_SPACE: "wings_level", k.K_m: "mode",
            k.K_b: "burn", k.K_p: "pause",
            k.K_PLUS: "faster", k.K_EQUALS: "faster", k.K_KP_PLUS: "faster",
            k.K_MINUS: "slower", k.K_KP_MINUS: "slower", k.K_r: "reset", k.K_q: "quit",
            k.K_ESCAPE: "quit", k.K_QUESTION: "help", k.K_h: "help"}


def action_for(pygame, event, table: dict) -> str | None:
    """The action of one KEYDOWN event (by key code, else by the typed character)."""
    if (getattr(event, "unicode", "") == "X" or (getattr(event, "key", None) == pygame.K_x
                                                  and getattr(event, "mod", 0) & pygame.KMOD_SHIFT)):
        return "abort"                  # shift-x only: an abort is not one stray key away
    a = table.get(getattr(event, "key", None))
    if a is None:
        ch = getattr(event, "unicode", "") or ""
        a = {"?": "help", "+": "faster", "-": "slower", "[": "beta_left",
             "]": "beta_right"}.get(ch)
    return a


class PygameKeyboard:
    """Handles KEYDOWN and QUIT events; draws the status into a small window."""

    def __init__(self, pygame, window: bool = True, size=(900, 90)):
        self.pg = pygame
        self.table = key_actions(pygame)
        self.key_names = KEY_NAMES
        self.surface = None
        self.font = None
        if window:
            self.surface = pygame.display.set_mode(size)
            pygame.display.set_caption("udoftt console")
            try:
                pygame.font.init()
                self.font = pygame.font.Font(None, 20)
            except Exception:          # no font support: the window stays blank
                self.font = None

    def handle(self, event) -> str | None:
        pg = self.pg
        if event.type == pg.QUIT:
            return "quit"
        if event.type == pg.KEYDOWN:
            return action_for(pg, event, self.table)
        return None

    def draw(self, lines: list[str]) -> None:
        if self.surface is None or self.font is None:
            return
        self.surface.fill((10, 14, 20))
        y = 6
        for text in lines:
            self.surface.blit(self.font.render(text[:160], True, (220, 230, 220)), (8, y))
            y += 20
        self.pg.display.flip()
