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
                  context_settings={"help_option_names": ["-h", "--help"]},
                  help="Kineto-elastodynamics of parallel kinematic machines.")


def _version(value: bool) -> None:
    if value:
        from . import __version__

        typer.echo(f"pkm-ked {__version__}")
        raise typer.Exit()


@app.callback()
def _root(version: bool = typer.Option(False, "--version", "-V", is_eager=True, callback=_version,
                                       help="print the version and exit")) -> None:
    """Kineto-elastodynamics of parallel kinematic machines."""

#: command modules, in the order their commands appear in --help
COMMAND_MODULES = ("core", "robot", "validate", "export", "sweep", "simulate", "monte_carlo")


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
    """Run the command. SIGINT raises :class:`pkm_ked.commands.Interrupted` (not a
    KeyboardInterrupt, which click would turn into "Aborted!" and exit 1 outside a command),
    so an interrupt anywhere ends with 130 and SIGTERM with 143: never swallowed."""
    import os
    import signal

    from .commands import EXIT_SIGINT, EXIT_SIGTERM, Interrupted, Terminated, on_sigint

    def hard_exit(code):
        def handler(signum, frame):
            os._exit(code)
        return handler

    signal.signal(signal.SIGINT, on_sigint)
    try:
        app()
    except (KeyboardInterrupt, Interrupted):
        sys.stderr.write("interrupted (SIGINT)\n")
        raise SystemExit(EXIT_SIGINT)
    except Terminated:
        raise SystemExit(EXIT_SIGTERM)
    finally:  # from here on only the interpreter's shutdown runs: a signal ends it at once
        signal.signal(signal.SIGINT, hard_exit(EXIT_SIGINT))
        signal.signal(signal.SIGTERM, hard_exit(EXIT_SIGTERM))


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
