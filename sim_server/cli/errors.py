"""The CLI's one exception type for problems the user can fix."""


class UserError(Exception):
    """Printed as one line, with an exit code (2 bad input, 3 runtime failure)."""

    def __init__(self, message: str, code: int = 2):
        super().__init__(message)
        self.code = code
