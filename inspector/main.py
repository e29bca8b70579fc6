"""The command line: ``ssao-inspector [gui|render|bench|compare|check] ...``.

Bad input (a scene or mesh that cannot be read, a parameter out of range, no OpenGL)
gets one line on stderr and exit status 2, and no file in the output folder is touched; a
shader that does not build gets one line per compiler error (file, line, message).
``render`` and ``bench`` never load Qt: the window's modules are imported only when the
``gui`` command runs (inspector/app/launch.py keeps its own imports of Qt inside ``run``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import moderngl

from gl.context import GLUnavailableError
from gl.programs import ShaderError
from gl.scene.assets import MEMORY_VARIABLE
from gl.scene.loading import SceneError

from .app import launch
from .commands import bench, check, compare, render
from .commands.args import EXIT_BAD_INPUT, Parser, UsageError, one_line

COMMANDS = {"render": render, "bench": bench, "compare": compare, "check": check,
            "gui": launch}
# flags whose value may start with a minus (--eye -1,0.5,2; a mistyped --size -1x5):
# argparse would take the value for an option ("expected one argument"), so it is joined
# to its flag (--eye=-1,0.5,2) first, and the flag's own check says what is wrong with it
VECTOR_FLAGS = ("--eye", "--target", "--size", "--window-size")


def join_vector_values(argv: list[str]) -> list[str]:
    out, i = [], 0
    while i < len(argv):
        value = argv[i + 1] if i + 1 < len(argv) else ""
        if argv[i] in VECTOR_FLAGS and value[:1] == "-" and value[1:2] in "0123456789.":
            out.append(f"{argv[i]}={value}")
            i += 2
        else:
            out.append(argv[i])
            i += 1
    return out


def build_parser() -> Parser:
    parser = Parser(prog="ssao-inspector", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", parser_class=Parser)
    for command in COMMANDS.values():
        command.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = join_vector_values(sys.argv[1:] if argv is None else list(argv))
    if argv and argv[0].startswith("-") and argv[0] not in ("-h", "--help"):
        argv = ["gui", *argv]  # the window's flags with no command: the window
    elif argv and argv[0] not in COMMANDS and Path(argv[0]).exists():
        argv = ["gui", *argv]  # a scene, mesh, frame or folder with no command: the window
    parser = build_parser()
    try:
        argv = argv or ["gui"]  # no command at all: the window
        args = parser.parse_args(argv)
        args.argv = list(argv)  # which flags were given (a replayed frame's radius)
        if args.command is None:
            parser.print_help()
            return 0
        return COMMANDS[args.command].run(args)
    except (UsageError, SceneError, GLUnavailableError, ValueError, OSError) as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except ShaderError as exc:  # the file, the line and the compiler's words, per error
        for line in exc.error_lines():
            print(f"error: {line}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError as exc:  # numpy's or a list's allocation, anywhere
        print(f"error: out of memory ({one_line(exc) or type(exc).__name__}): a smaller "
              f"--size, or a higher {MEMORY_VARIABLE} where the machine has the room",
              file=sys.stderr)
        return EXIT_BAD_INPUT
    except moderngl.Error as exc:  # a GL allocation (a framebuffer that is not complete)
        print(f"error: the GL driver refused: {one_line(exc)} (a smaller --size?)",
              file=sys.stderr)
        return EXIT_BAD_INPUT
