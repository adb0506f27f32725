"""Command line of rockfill: ``rockfill lab …``, ``rockfill crush …``, ``rockfill oedometer …``,
``rockfill multicrush …``, ``rockfill density …``, ``rockfill triaxial …``, ``rockfill example``.

A thin layer: each command reads its input through the same readers the Python API uses, calls
one public analysis function and writes its result. Bad input ends with one line on stderr and
exit status 2, never a traceback.
"""

from __future__ import annotations

import sys

import typer

from rockfill.errors import InputError, SimulationError

# typer >= 0.2x vendors its own copy of click (typer._click), raises that copy's exceptions and
# no longer depends on click; older typer raises click's. Catch both kinds, or a mistyped
# command ends in a traceback instead of click's one-line usage error.
_ABORT: tuple = (typer.Abort,)
_EXIT: tuple = (typer.Exit,)
_USAGE: tuple = (typer.TyperException,) if hasattr(typer, "TyperException") else ()
try:
    import click
except ImportError:  # typer without click, and nothing else brought it in
    pass
else:
    _ABORT += (click.exceptions.Abort,)
    _EXIT += (click.exceptions.Exit,)
    _USAGE += (click.exceptions.ClickException,)

_INTERRUPTED = ("rockfill: interrupted; a run's last checkpoint is kept (`run ... --resume` carries it on, "
                "a study run again goes on where it stopped)")

app = typer.Typer(
    name="rockfill",
    help="Crushing and particle-size effects of rockfill: laboratory analysis and DEM simulation.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def _register() -> None:
    from rockfill.cli import crush, density, example, lab, multicrush, oedometer, triaxial

    app.add_typer(lab.app, name="lab")
    app.add_typer(crush.app, name="crush")
    app.add_typer(multicrush.app, name="multicrush")
    app.command("example")(example.example)
    app.add_typer(oedometer.app, name="oedometer")
    app.add_typer(density.app, name="density")
    app.add_typer(triaxial.app, name="triaxial")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``rockfill`` console script."""
    _register()
    try:
        from rockfill.report.output import figure_formats

        figure_formats()  # a bad ROCKFILL_FIGURE_FORMATS stops here, not after a run
        rv = app(args=argv, standalone_mode=False, prog_name="rockfill")
    except InputError as exc:
        print(f"rockfill: error: {exc}", file=sys.stderr)
        return 2
    except SimulationError as exc:
        print(f"rockfill: simulation stopped: {exc}", file=sys.stderr)
        return 3
    except _ABORT:
        print(_INTERRUPTED, file=sys.stderr)
        return 130
    except _USAGE as exc:
        if hasattr(exc, "show"):
            exc.show()
        else:
            print(f"rockfill: error: {exc}", file=sys.stderr)
        return int(getattr(exc, "exit_code", 2))
    except _EXIT as exc:
        return exc.exit_code
    if rv == 130:
        # typer >= 0.2x turns Ctrl-C into a silent exit status 130 (older typer into Abort)
        print(_INTERRUPTED, file=sys.stderr)
    return rv if isinstance(rv, int) else 0


def run() -> None:
    """Console-script wrapper: exit with :func:`main`'s status."""
    sys.exit(main())


if __name__ == "__main__":
    run()
