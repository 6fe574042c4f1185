"""Render krlopt's KRL templates (``templates/*.src.j2``, ``*.dat.j2``) in a file's own style."""

from __future__ import annotations

from functools import cache

import jinja2

from krlopt.resources import template_dir


@cache
def environment() -> jinja2.Environment:
    """The Jinja environment for KRL text: strict, no autoescape, block tags on their own lines."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        autoescape=False,
    )


def render(template: str, newline: str = "\n", **context) -> str:
    """Template ``template`` rendered with ``context``; every line ends in ``newline``."""
    text = environment().get_template(template).render(**context)
    lines = text.replace("\r\n", "\n").split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    return "".join(line + newline for line in lines)
