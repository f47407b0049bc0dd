"""Hypothesis strategies for the spellings of a number the text formats (.obj, .attach)
must read as Python's float() does."""

from __future__ import annotations

from hypothesis import strategies as st


@st.composite
def float_tokens(draw, simple: bool) -> str:
    """A float in one of many spellings Python's float() accepts."""
    sign = draw(st.sampled_from(["", "-", "+"]))
    digits = st.text("0123456789", min_size=1, max_size=6 if simple else 25)
    kinds = ["int", "dot_first", "dot_last", "decimal", "exponent"]
    if not simple:
        kinds += ["repr", "long", "big_exponent"]
    kind = draw(st.sampled_from(kinds))
    if kind == "int":
        return sign + draw(digits)
    if kind == "dot_first":
        return sign + "." + draw(digits)
    if kind == "dot_last":
        return sign + draw(digits) + "."
    if kind == "decimal":
        return sign + draw(digits) + "." + draw(digits)
    if kind == "exponent":
        e = draw(st.sampled_from(["e", "E"])) + draw(st.sampled_from(["", "-", "+"]))
        exponent = draw(st.integers(0, 5 if simple else 40))
        return sign + draw(digits) + "." + draw(digits) + e + str(exponent)
    if kind == "repr":
        return repr(draw(st.floats(allow_nan=False, allow_infinity=False)))
    if kind == "long":
        return sign + draw(st.text("0123456789", min_size=16, max_size=30)) + "." + draw(digits)
    exponent = draw(st.integers(-340, 280))  # at most 25 digits: stays below 1e306
    return f"{sign}{draw(digits)}e{exponent}"
