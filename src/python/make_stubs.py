"""Writes seegrasp/_pipeline_api.pyi from the CLI's own options (run by the build).

Each command's options become keyword arguments with the option's help text in the docstring,
so the stubs of generate/train/evaluate list what the commands take, with the CLI's words.
Usage: make_stubs.py OUT.pyi (with the built package on PYTHONPATH).
"""

import sys
import textwrap

# This script's folder holds the package's sources, not the built package: import from PYTHONPATH.
sys.path.pop(0)

from seegrasp import _pipeline  # noqa: E402
from seegrasp._pipeline_api import _COMMANDS  # noqa: E402

# CLI11's type names -> the Python types the keyword accepts (_pipeline_api._argument).
PATH = "str | os.PathLike[str]"
TYPES = {"INT": "int", "UINT": "int", "FLOAT": "float", "NUMBER": "float",
         "TEXT": "str | float | Sequence[str | float]", "FILE": PATH, "DIR": PATH,
         "PATH(existing)": PATH, "PATH(non-existing)": PATH}

SUMMARY = {
    "generate": "Expert demonstrations in simulation -> a dataset (``seegrasp generate``).",
    "train": "Trains the network on a dataset (``seegrasp train``).",
    "evaluate": "Closed-loop evaluation on the simulated Panda (``seegrasp eval``).",
}


# Options that name a file or folder (CLI11 calls a std::filesystem::path TEXT).
PATH_OPTIONS = {"out", "json", "model", "dataset", "init", "plots", "video", "camera-frames",
                "onnx", "episode-video"}


def python_type(option):
    if option["on_off"]:
        return 'bool | Literal["on", "off"]'
    if option["flag"]:
        return "bool"
    if option["name"] in PATH_OPTIONS:
        return PATH
    name = option["type"].split(":")[0].strip()
    if name not in TYPES:
        raise SystemExit(f"make_stubs.py: option --{option['name']} has CLI11 type "
                         f"{option['type']!r}: add it to TYPES")
    return TYPES[name]


def function_stub(function):
    command = _COMMANDS[function]
    options = [o for o in _pipeline.command_options(command) if not o["hidden"]]
    lines = [f"def {function}(", "    *,", "    progress: ProgressCallback | None = None,"]
    for o in sorted(options, key=lambda o: not o["required"]):
        key = o["name"].replace("-", "_")
        if o["required"]:
            lines.append(f"    {key}: {python_type(o)},")
        else:
            lines.append(f"    {key}: {python_type(o)} | None = None,")
    lines.append(") -> dict[str, Any]:")
    intro = textwrap.fill(
        "Keyword arguments are the command's options; left out (None), an option keeps the "
        "CLI's default. ``progress`` receives ProgressEvent dicts. Returns the command's JSON "
        "report as a dict.", 92)
    doc = [SUMMARY[function], "", intro, ""]
    for o in options:
        required = " (required)" if o["required"] else ""
        entry = f"{o['name'].replace('-', '_')}{required}: {o['help']}"
        doc.append(textwrap.fill(entry, 92, subsequent_indent="    "))
    body = "\n".join(doc)
    lines.append(textwrap.indent(f'"""{body}\n"""', "    "))
    lines.append("    ...")
    return "\n".join(lines)


def main():
    out = ["# Written by src/python/make_stubs.py from the CLI's options: do not edit.",
           "import os", "from typing import Any, Callable, Literal, Sequence, TypedDict", "",
           "class ProgressEvent(TypedDict):",
           "    label: str", "    done: int", "    total: int", "    unit: str",
           "    status: str", "    elapsed_s: float", "    final: bool", "",
           "ProgressCallback = Callable[[ProgressEvent], object]", "",
           "def command_line(function: str, options: dict[str, Any]) -> list[str]: ...", ""]
    for function in _COMMANDS:
        out += [function_stub(function), ""]
    with open(sys.argv[1], "w", encoding="utf-8") as f:
        f.write("\n".join(out))


if __name__ == "__main__":
    main()
