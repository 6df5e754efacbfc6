"""``coohoi``: one command line with subcommands (demo, render, motions, train, evaluate, ...).

Each subcommand lives in its own module and registers itself with ``add_parser(subparsers)``;
this file only lists them, so adding a command never touches the others.

User errors have one path: argparse errors (through ``OneLineParser``) and ``UsageError``
(raised by a command, or made by ``user_input`` from the ValueError of a value the user gave)
print one line naming the flag and the fix, and exit with status 2. ``--debug`` (anywhere on
the line) shows the traceback instead.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import shlex
import sys
from typing import Callable, Iterator, NoReturn, Optional, Sequence

# command → "module:function" that adds its parser (imported lazily: torch stays out of env commands)
COMMANDS: dict[str, str] = {
    "demo": "coohoi_envs.demo:add_parser",
    "render": "coohoi_envs.rendering.render_cli:add_parser",
    "motions": "coohoi_envs.motions.cli:add_motions_subparser",
    "train": "coohoi_baselines.cli:add_train_parser",
    "evaluate": "coohoi_baselines.cli:add_evaluate_parser",
    "reproduce": "coohoi_baselines.reproduce:add_parser",
    "export": "coohoi_baselines.pretrained.export_cli:add_parser",
    "plot": "coohoi_baselines.plot_cli:add_parser",
}
# top-level module → the extra that installs it (setup.cfg [options.extras_require]); a command whose
# import misses one of these is listed with the install line; any other import failure is a bug and raises
EXTRA_MODULES: dict[str, str] = {
    "torch": "baselines", "torchrl": "baselines", "tensordict": "baselines", "tensorboard": "baselines",
    "matplotlib": "baselines",
}
DEBUG_FLAG = "--debug"


class UsageError(Exception):
    """A mistake on the command line: shown as one line (flag, bad value, fix), exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """argparse with a one-line error (``prog: error: message``) instead of usage + error; exit 2."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


@contextlib.contextmanager
def user_input(flag: str, *errors: type[BaseException]) -> Iterator[None]:
    """Turn the ValueError (and ``errors``) of a value the user gave through ``flag`` into a UsageError."""
    try:
        yield
    except (ValueError, FileNotFoundError, FileExistsError, *errors) as err:
        raise UsageError(f"{flag}: {err}") from err


def _bounded(kind: type, low: float, strict: bool) -> Callable[[str], float]:
    what = f"{'> ' if strict else '>= '}{low:g}"

    def parse(text: str):
        try:
            v = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {'an integer' if kind is int else 'a number'} {what}, "
                                             f"got {text!r}") from None
        if not (v > low if strict else v >= low) or v != v:  # v != v: NaN
            raise argparse.ArgumentTypeError(f"must be {what}, got {text}")
        return v

    parse.__name__ = f"{kind.__name__}{what}"
    return parse


positive_int = _bounded(int, 0, strict=True)
nonnegative_int = _bounded(int, 0, strict=False)
positive_float = _bounded(float, 0.0, strict=True)
nonnegative_float = _bounded(float, 0.0, strict=False)


def _loader(spec: str) -> Callable[[argparse._SubParsersAction], None]:
    module, func = spec.split(":")
    return getattr(importlib.import_module(module), func)


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def missing_extra(err: ModuleNotFoundError) -> Optional[str]:
    """The install line for a module of an optional extra, or None if ``err`` is about anything else."""
    top = (err.name or "").split(".")[0]
    extra = EXTRA_MODULES.get(top)
    if extra is None or _installed(top):  # installed but failing to import: a broken install, shown as is
        return None
    return (f"needs the {extra!r} extra (module {err.name!r} is not installed): "
            f"pip install -e \".[{extra}]\" in the repository, or pip install \"coohoi[{extra}]\"")


def register(sub: argparse._SubParsersAction, name: str, spec: str) -> None:
    """Add command ``name`` from ``spec``; if an optional extra is not installed, add a command
    that says which extra to install. A failing import of anything else raises: it is a bug."""
    try:
        _loader(spec)(sub)
    except ModuleNotFoundError as err:
        msg = missing_extra(err)
        if msg is None:
            raise
        p = sub.add_parser(name, help=f"(unavailable: {msg})", add_help=False)
        p.set_defaults(func=lambda args: _raise(UsageError(msg)), accepts_any=True)


def _raise(err: Exception) -> NoReturn:
    raise err


def build_parser(commands: Optional[dict[str, str]] = None) -> argparse.ArgumentParser:
    parser = OneLineParser(prog="coohoi", description="coohoi: cooperative humanoid–object interaction on MuJoCo")
    parser.add_argument(DEBUG_FLAG, action="store_true", help="show the traceback of an error (anywhere on the line)")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name, spec in (commands or COMMANDS).items():
        register(sub, name, spec)
    return parser


def main(argv: Optional[Sequence[str]] = None, commands: Optional[dict[str, str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = DEBUG_FLAG in argv
    argv = [a for a in argv if a != DEBUG_FLAG]
    parser = build_parser(commands)
    args, extra = parser.parse_known_args(argv)  # known: a stub for a missing extra takes any arguments
    args.command_line = "coohoi " + shlex.join(argv)  # provenance: training runs record it
    prog = " ".join(["coohoi", args.command] + [getattr(args, k) for k in ("algo", "render_cmd", "motions_cmd")
                                                if isinstance(getattr(args, k, None), str)])
    if extra and not getattr(args, "accepts_any", False):
        print(f"{prog}: error: unrecognized arguments: {' '.join(extra)} (see {prog} --help)", file=sys.stderr)
        return 2
    try:
        return int(args.func(args) or 0)
    except ModuleNotFoundError as err:  # a command's deferred import of an extra that is not installed
        msg = missing_extra(err)
        if msg is None or debug:
            raise
        print(f"{prog}: error: {msg}", file=sys.stderr)
        return 2
    except (UsageError, ValueError) as err:
        # a ValueError that reaches here is bad input by the project's rule (values are checked
        # where they enter and raise ValueError naming them); --debug shows where it came from
        if debug:
            raise
        hint = "" if isinstance(err, UsageError) else f" ({DEBUG_FLAG} shows the traceback)"
        print(f"{prog}: error: {err}{hint}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # python -m coohoi_envs.cli: run the imported module's main, so that the
    from coohoi_envs.cli import main as _main  # UsageError commands raise is the class it catches

    sys.exit(_main())
