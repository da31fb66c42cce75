"""The parser of every command, and the one place that turns errors into exit codes.

The command modules import what their command needs when it runs, and ``main`` adds the arguments of
the command asked for only, so that ``shoal --help``, ``shoal --version`` and the listings start in a
fraction of a second (the engine, pydantic, NumPy and matplotlib are not imported for them).
"""

from __future__ import annotations

import argparse
import sys

from shoal.cli import animate, bench, compare, export, new, run, scenarios, sweep, view
from shoal.cli.exits import BAD_INPUT, DIVERGED, INTERNAL, INTERRUPTED, RUN_FAILED, ignore_further_interrupts
from shoal.cli.output import console_for
from shoal.errors import RunDiverged, ScenarioError
from shoal.extras import MissingExtra

#: The command modules: each has COMMANDS, {name: (help, add_arguments, run)}.
MODULES = (run, scenarios, new, view, animate, export, sweep, compare, bench)


class _Version(argparse.Action):
    """``--version``: the installed package's version, read when asked for."""

    def __call__(self, parser, namespace, values, option_string=None):
        from importlib.metadata import PackageNotFoundError, version

        try:
            text = version("shoal")
        except PackageNotFoundError:  # run from a source tree that is not installed
            text = "unknown (not installed)"
        print(f"shoal {text}")
        parser.exit()


def parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every command with all its arguments; with ``only``, the arguments of that command
    alone (the others are listed by name and help, which is all ``shoal --help`` shows)."""
    p = argparse.ArgumentParser(prog="shoal", description="Plan and simulate swarms of AUVs.")
    p.add_argument("--version", action=_Version, nargs=0, help="print Shoal's version and exit")
    sub = p.add_subparsers(dest="command", required=True)
    for module in MODULES:
        for name, (help_text, add_arguments, command) in module.COMMANDS.items():
            parsed = sub.add_parser(name, help=help_text, description=help_text)
            if only is None or name == only:
                add_arguments(parsed)
            parsed.set_defaults(func=command)
    return p


def main(argv: list[str] | None = None) -> int:
    """Runs the command ``argv`` (default: the program's own arguments) and returns its exit code."""
    as_program = argv is None
    argv = sys.argv[1:] if argv is None else list(argv)
    err = console_for(sys.stderr)

    def fail(message: str, code: int) -> int:
        from rich.text import Text

        err.print(Text("error: ", style="bold red") + Text(message), highlight=False)
        return code

    try:
        command = next((a for a in argv if not a.startswith("-")), "")  # "": none (`shoal --help`)
        args = parser(only=command).parse_args(argv)
        from shoal.progress import showing

        with showing(err, plain=True):  # progress of long work: bars on a terminal, a plain line every 10 s in a log
            return args.func(args, console_for(sys.stdout))
    except (ScenarioError, MissingExtra) as e:
        return fail(str(e), BAD_INPUT)
    except RunDiverged as e:
        return fail(str(e), DIVERGED)
    except MemoryError:
        return fail("out of memory", RUN_FAILED)
    except OSError as e:
        return fail(f"could not write the output: {e}", RUN_FAILED)
    except KeyboardInterrupt:
        if as_program:
            ignore_further_interrupts()
        err.print("interrupted")
        return INTERRUPTED
    except Exception as e:  # noqa: BLE001 - never a traceback: a bug is said plainly, with its code
        return fail(f"internal error in Shoal (please report it with the command that gave it): "
                    f"{type(e).__name__}: {e}", INTERNAL)


if __name__ == "__main__":
    sys.exit(main())
