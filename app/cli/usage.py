"""What both commands (``rigscope`` and ``rigscope lint``) say about bad usage."""

from __future__ import annotations

import argparse
from typing import NoReturn


class UsageError(Exception):
    """Bad flags or a bad file: reported as one line on stderr, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise UsageError: one clear line, not the usage block."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)
