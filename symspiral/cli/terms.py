"""Messages in the terms the user typed: the library's errors name keywords (``end_tangents=(a0, a1)``,
``max_spans``, :func:`symspiral.interpolate`); on the command line they are said in flags
(``--end-tangents A0,A1``, ``--max-spans``, ``symspiral solve``)."""

from __future__ import annotations

import argparse
import re

__all__ = ["flag_names", "in_flags"]

#: keywords of the API whose command-line flag is not the keyword with ``-`` for ``_``
_ALIASES = {"tangents": "tangent", "radii": "radius", "curvatures": "curvature", "constraints": "constraint",
            "span_kinds": "span_kind", "point_types": "point_type", "lines": "line", "corners": "corner",
            "releases": "release"}
#: plain-word keywords that are no English word, so safe to replace where they stand alone
_BARE = {"tol", "maxiter", "dps", "backend", "min_digits"}
#: the functions behind the subcommands
_FUNCTIONS = {"interpolate": "solve", "fit": "fit", "verify": "verify", "export": "export", "from_spiro": "solve"}


def flag_names(parser: argparse.ArgumentParser) -> dict:
    """``{keyword: --flag}`` of one subcommand's options (its dests and the API's aliases)."""
    out = {}
    for action in parser._actions:
        longs = [o for o in action.option_strings if o.startswith("--")]
        if longs and action.dest not in ("help", "version"):
            out[action.dest] = _Flag(longs[0]) if isinstance(action, argparse._AppendAction) else longs[0]
    for kw, dest in _ALIASES.items():
        if dest in out:
            out[kw] = out[dest]
    return out


class _Flag(str):
    """A repeatable flag (``--line 2 --line 3``)."""


_VALUE = r"""('[^']*'|"[^"]*"|\([^()]*\)|\{[^{}]*\}|\[[^\[\]]*\]|[-+\w.]+)"""


def _value(text: str) -> str:
    """A Python literal as typed after a flag: quotes dropped, ``(a, b)`` as ``A,B``, ``{i: v}`` as ``I=V``."""
    if text[:1] in "'\"":
        return text[1:-1]
    if text[:1] in "([{":
        body = text[1:-1]
        body = re.sub(r"\s*:\s*", "=", body)
        parts = [re.sub(r"['\"]", "", p).strip() for p in body.split(",") if p.strip()]
        parts = [p.upper() if re.fullmatch(r"[a-z]\w*", p) else p for p in parts]
        return ",".join(parts)
    return text


def in_flags(message: str, flags: dict, command: str | None = None) -> str:
    """``message`` with keyword arguments said as the flags ``flags`` maps them to."""
    msg = re.sub(r"(?:symspiral\.|:func:`)?\b(interpolate|from_spiro|fit|verify|export)\(\)?`?",
                 lambda m: f"symspiral {_FUNCTIONS[m.group(1)]}" if m.group(0) != m.group(1) else m.group(0),
                 message)
    msg = re.sub(r"\bsymspiral\.(interpolate|from_spiro|fit|verify|export)\b",
                 lambda m: f"symspiral {_FUNCTIONS[m.group(1)]}", msg)
    if not flags:
        return msg
    words = "|".join(sorted(map(re.escape, flags), key=len, reverse=True))

    def assign(m):
        value = _value(m.group(2))
        if value in ("True", "False"):  # a switch: given or left out
            return flags[m.group(1)] if value == "True" else f"no {flags[m.group(1)]}"
        flag = flags[m.group(1)]
        if isinstance(flag, _Flag) and m.group(2)[:1] in "([{":  # a list or dict: the flag once per entry
            return " ".join(f"{flag} {v}" for v in value.split(","))
        return f"{flag} {value}"

    msg = re.sub(rf"(?<![-\w.])({words})\s?=\s?{_VALUE}", assign, msg)

    def bare(m):
        kw = m.group(1)
        return flags[kw] if ("_" in kw or kw in _BARE) else kw

    return re.sub(rf"(?<![-\w.'\"])({words})(?![\w(=])", bare, msg)
