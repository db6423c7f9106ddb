"""The ``pkm-ked`` command line. It prints; the library does not.

Commands live in :mod:`pkm_ked.commands` (one module per area, each with
``register(app)``). Every command turns a :class:`pkm_ked.errors.PkmKedError` into a message
on stderr and exit code 2: no traceback reaches the user for an error the user caused.
"""

from __future__ import annotations

import importlib
import sys

import typer

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Kineto-elastodynamics of parallel kinematic machines.")

#: command modules, in the order their commands appear in --help
COMMAND_MODULES = ("core", "robot", "validate", "export", "sweep")


def _register_all() -> None:
    for name in COMMAND_MODULES:
        try:
            module = importlib.import_module(f"pkm_ked.commands.{name}")
        except ModuleNotFoundError as err:  # a module still being written: skip its commands
            if err.name and err.name.startswith("pkm_ked.commands"):
                continue
            raise
        module.register(app)


_register_all()


def main() -> None:  # pragma: no cover - console entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
