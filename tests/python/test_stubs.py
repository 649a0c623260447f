"""The type stubs (.pyi) describe what the package really has: every public name, every method
and property of every class, every option of the pipeline functions."""

import ast
import inspect
from pathlib import Path

import seegrasp
import seegrasp.dataset
from seegrasp import _pipeline, _seegrasp

PACKAGE = Path(seegrasp.__file__).parent


def stub(name):
    return ast.parse((PACKAGE / name).read_text(encoding="utf-8"))


def stub_classes(tree):
    """{class name: set of its public members (methods, properties, attributes)}."""
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            members = set()
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    members.add(item.name)
                elif isinstance(item, ast.AnnAssign):
                    members.add(item.target.id)
                elif isinstance(item, ast.Assign):
                    members.update(t.id for t in item.targets)
            out[node.name] = {m for m in members if not m.startswith("_")}
    return out


def stub_names(tree):
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.ImportFrom):
            names.update(a.asname or a.name for a in node.names)
    return names


def runtime_members(cls):
    if isinstance(getattr(cls, "__members__", None), dict):  # an enum: its values
        return set(cls.__members__)
    return {n for n in dir(cls) if not n.startswith("_")}


def test_every_public_name_of_the_package_has_a_stub():
    tree = stub("__init__.pyi")
    names = stub_names(tree)
    public = {n for n in _seegrasp.__all__ if not n.startswith("_")}
    assert public <= names, public - names
    for name in ("Error", "FileError", "FormatError", "ConfigError", "generate", "train",
                 "evaluate", "command_line", "dataset"):
        assert name in names and hasattr(seegrasp, name), name


def test_every_class_stub_lists_exactly_the_runtime_members():
    for file, module in (("__init__.pyi", _seegrasp), ("dataset.pyi", seegrasp.dataset)):
        for name, members in stub_classes(stub(file)).items():
            assert runtime_members(getattr(module, name)) == members, (file, name)


def test_the_pipeline_stubs_take_exactly_the_cli_options():
    tree = stub("_pipeline_api.pyi")
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    for function, command in (("generate", "generate"), ("train", "train"),
                              ("evaluate", "eval")):
        stubbed = {a.arg for a in functions[function].args.kwonlyargs} - {"progress"}
        options = {o["name"].replace("-", "_") for o in _pipeline.command_options(command)
                   if not o["hidden"]}
        assert stubbed == options, function
        assert ast.get_docstring(functions[function])
        assert inspect.signature(getattr(seegrasp, function)).parameters["progress"]
