"""After `cmake --install`: the package imports from the prefix's site folder alone, finds the
installed libraries through its RPATH, and carries its stubs."""

import os
import subprocess
import sys
from pathlib import Path

PREFIX = Path(os.environ["SEEGRASP_INSTALL_PREFIX"])
SITE = PREFIX / os.environ["SEEGRASP_PYTHON_SITE"]
BUILD = os.environ["SEEGRASP_BINARY_DIR"]

PROGRAM = """
import seegrasp, seegrasp.dataset
print(seegrasp.__file__)
model = seegrasp.Model.random("quick", seed=1)
print(len(model.onnx_bytes()) > 0, seegrasp.dataset.open.__name__, seegrasp.evaluate.__name__)
"""


def test_the_installed_package_imports_without_the_build_tree(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_LIBRARY_PATH")}
    env["PYTHONPATH"] = str(SITE)
    done = subprocess.run([sys.executable, "-c", PROGRAM], capture_output=True, text=True,
                          env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.split("\n")
    assert Path(lines[0]).resolve() == (SITE / "seegrasp" / "__init__.py").resolve()
    assert lines[1] == "True open evaluate"


def test_the_extensions_find_the_installed_libraries_not_the_build_trees():
    package = SITE / "seegrasp"
    extensions = sorted(package.glob("_*.so"))
    assert {p.name.split(".")[0] for p in extensions} == {"_seegrasp", "_dataset", "_pipeline"}
    for extension in extensions:
        dynamic = subprocess.run(["readelf", "-d", str(extension)], capture_output=True,
                                 text=True, check=True).stdout
        runpath = [l for l in dynamic.splitlines() if "RUNPATH" in l or "RPATH" in l]
        assert runpath and "$ORIGIN" in runpath[0], dynamic
        assert BUILD not in dynamic
    for stub in ("__init__.pyi", "dataset.pyi", "_pipeline_api.pyi", "py.typed"):
        assert (package / stub).exists(), stub
