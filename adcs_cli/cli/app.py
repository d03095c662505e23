"""The ``adcs`` application: one small module per step, composed here.

Each module in :data:`STEP_MODULES` has a ``register(app)`` function that adds its command (or
its sub-app, the typer way, with ``app.add_typer``). Modules import only typer at the top; the
core and its heavy dependencies (sgp4, viser) are imported inside the commands, so that
``adcs --help`` and ``adcs julian`` start fast.
"""

import importlib
import re

import typer
from typer.core import TyperGroup

# The order of `adcs --help`: the thesis' Figure 12 chain (julian to determine), then the tools
# around it. Each name is a module of adcs_cli.cli and the command it registers.
STEP_MODULES = (
    "julian",
    "sun",
    "sunsensor",
    "tle",
    "eclipse",
    "igrf",
    "svd",
    "determine",
    "rotate",
    "attitude",
    "albedo",
    "budget",
    "filter",
    "vectors",
    "float32",
    "validate",
    "viz",
    "tutorial",
)


class ChainOrderGroup(TyperGroup):
    """Lists the commands in :data:`STEP_MODULES` order.

    typer lists single commands first and sub-apps (``tle``, ``validate``) after them, each in
    the order they were added; the chain's order mixes the two.
    """

    def list_commands(self, ctx):
        rank = {name: i for i, name in enumerate(STEP_MODULES)}
        return sorted(super().list_commands(ctx), key=lambda name: rank.get(name, len(rank)))


app = typer.Typer(
    name="adcs",
    help="CubeSat attitude determination, step by step (Sun + magnetic field, SVD).\n\n"
    "Every command teaches: without --json it prints the formula, the inputs, the intermediate "
    "values with units and what the result means. With --json it prints one JSON object.",
    cls=ChainOrderGroup,
    # -h as well as --help, here and (inherited by their contexts) in every subcommand.
    context_settings={"help_option_names": ["-h", "--help"]},
    # --install-completion / --show-completion: typer builds the two options at every start,
    # which tests/benchmarks/bench_startup.py measures (it is within the noise, about 1 ms).
    add_completion=True,
    pretty_exceptions_enable=False,
    rich_markup_mode="markdown",
)


def _print_version(value):
    if value:
        from adcs_cli import __version__

        typer.echo(f"adcs {__version__}")
        raise typer.Exit()


@app.callback(invoke_without_command=True)
def _main(
    ctx: typer.Context,
    version: bool = typer.Option(
        False,
        "--version",
        is_eager=True,
        callback=_print_version,
        help="Print the package version and exit.",
    ),
):
    # Bare `adcs`: the help, with exit status 0 (as `adcs --help` does), not a usage error.
    if ctx.invoked_subcommand is None:
        typer.echo(ctx.get_help())
        raise typer.Exit()


def _examples_last(typer_app):
    """Move each command's "Examples:" paragraph into its epilog, so --help ends with it.

    Commands keep their examples at the end of their docstring (one place to edit); typer
    would print the docstring above the options, the epilog below them.
    """
    for info in typer_app.registered_commands:
        doc = info.help or (info.callback.__doc__ if info.callback else None) or ""
        head, marker, examples = doc.partition("Examples:")
        if marker and info.epilog is None:
            info.help = head.rstrip()
            # One example per line: they are separated by " ; " or each starts with "adcs "
            # (but not after a pipe, as in "cat my.tle | adcs tle parse -").
            flat = " ".join(examples.split())
            lines = [e for e in re.split(r" ; |(?<=[^|\s]) (?=adcs )", flat) if e.strip()]
            info.epilog = "Examples:\n\n" + "\n\n".join(f"  {line}" for line in lines)
    for group in typer_app.registered_groups:
        _examples_last(group.typer_instance)


for _name in STEP_MODULES:
    importlib.import_module(f"adcs_cli.cli.{_name}").register(app)
_examples_last(app)


def main():
    """Console-script entry point."""
    app(prog_name="adcs")
