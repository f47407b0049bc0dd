"""What both commands (``rigscope`` and ``rigscope lint``) say about bad usage."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import NoReturn, TypeVar

Number = TypeVar("Number", int, float)


class UsageError(Exception):
    """Bad flags or a bad file: reported as one line on stderr, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors raise UsageError: one clear line, not the usage block."""

    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def number(
    convert: Callable[[str], Number],
    accept: Callable[[Number], bool],
    not_a_number: str,
    refused: str,
) -> Callable[[str], Number]:
    """An argparse ``type``: ``convert(text)`` if ``accept`` takes it. The messages may
    name ``{text}`` (as typed) and, for ``refused``, ``{value}`` (as converted)."""

    def parse(text: str) -> Number:
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(not_a_number.format(text=text)) from None
        if not accept(value):
            raise argparse.ArgumentTypeError(refused.format(text=text, value=value))
        return value

    return parse
