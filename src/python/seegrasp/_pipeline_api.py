"""generate(), train() and evaluate(): the CLI's commands from Python (docs/python.md).

Each keyword argument is the command's option of the same name (``lr_step`` is ``--lr-step``);
left out, an option keeps the CLI's default. ``True`` gives a flag, ``True``/``False`` an on/off
setting's ``on``/``off``, a list or tuple a comma list, a path a path. The result is the JSON report the command writes (``--json``), as a dict. The
commands run in this process with the GIL released; Ctrl-C stops them as SIGINT stops the CLI
(a dataset is not written, a training run keeps its last checkpoint) and raises
KeyboardInterrupt. ``progress`` is called with a dict (label, done, total, unit, status,
elapsed_s, final) at most every 0.1 s.
"""

import json
import os
import tempfile

_COMMANDS = {"generate": "generate", "train": "train", "evaluate": "eval"}
_options_cache = {}


def _pipeline():
    from . import _pipeline as module  # loads the simulator, HDF5, ...: only when asked
    return module


def _options(command):
    if command not in _options_cache:
        _options_cache[command] = {o["name"].replace("-", "_"): o
                                   for o in _pipeline().command_options(command)}
    return _options_cache[command]


def _argument(value):
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    if isinstance(value, (list, tuple)):
        return ",".join(_argument(v) for v in value)
    if isinstance(value, float):
        return repr(value)
    return str(value)


def command_line(function, options):
    """The CLI arguments ``function(**options)`` runs, e.g. ``["eval", "--episodes", "4"]``."""
    command = _COMMANDS[function]
    known = _options(command)
    argv = [command]
    for key, value in options.items():
        if key not in known:
            raise TypeError(f"{function}() got an unexpected keyword argument '{key}' "
                            f"(options: {', '.join(sorted(known))})")
        option = known[key]
        flag = "--" + option["name"]
        if value is None:
            continue
        if option["on_off"] and isinstance(value, bool):
            argv += [flag, "on" if value else "off"]  # False turns it off, as `--name off`
        elif option["flag"]:
            if not isinstance(value, bool):
                raise TypeError(f"{function}(): {key} is a flag: pass True or False")
            if value:
                argv.append(flag)
        else:
            argv += [flag, _argument(value)]
    return argv


def _run(function, progress, options):
    report = options.get("json")
    with tempfile.TemporaryDirectory(prefix="seegrasp-") as scratch:
        # The result is the report itself: a report on stdout ("-") is read from a file instead.
        if report is None or report == "-":
            options = dict(options, json=os.path.join(scratch, "report.json"))
        argv = command_line(function, options)
        _pipeline().run_command(argv, progress)
        with open(options["json"], encoding="utf-8") as f:
            return json.load(f)


def generate(*, progress=None, **options):
    """Expert demonstrations in simulation -> a dataset (``seegrasp generate``); returns its report."""
    return _run("generate", progress, options)


def train(*, progress=None, **options):
    """Trains the network on a dataset (``seegrasp train``); returns its summary."""
    return _run("train", progress, options)


def evaluate(*, progress=None, **options):
    """Closed-loop evaluation on the simulated Panda (``seegrasp eval``); returns its report."""
    return _run("evaluate", progress, options)
