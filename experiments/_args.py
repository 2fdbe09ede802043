"""Parse a dataclass of arguments from the command line (``--field value``), CleanRL-style."""

from __future__ import annotations

import argparse
import dataclasses
import typing


def parse(cls, argv=None):
    """Build ``cls`` from ``--name value`` options; field comments are the help texts."""
    parser = argparse.ArgumentParser(description=cls.__doc__)
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        kind = hints[f.name]
        default = f.default
        name = "--" + f.name.replace("_", "-")
        if kind is bool:
            parser.add_argument(name, action=argparse.BooleanOptionalAction, default=default)
        else:
            base = typing.get_args(kind)[0] if typing.get_origin(kind) is typing.Union else kind
            parser.add_argument(name, type=base, default=default, help=f.metadata.get("help"))
    return cls(**vars(parser.parse_args(argv)))
