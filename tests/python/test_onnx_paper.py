"""The ONNX export of the full paper preset (99 M parameters, a 380 MB file): the checker, and
OpenCV's dnn against seegrasp's forward pass. A few seconds: ctest labels it slow."""

import onnx

import seegrasp
from test_onnx_export import TOLERANCE, max_parity_error


def test_the_paper_preset_passes_the_checker_and_matches_opencv(tmp_path):
    model = seegrasp.Model.random("paper", seed=21)
    path = tmp_path / "paper.onnx"
    model.export_onnx(path)
    onnx.checker.check_model(str(path), full_check=True)
    error = max_parity_error(model, path, pairs=2)
    print(f"ONNX parity paper: max abs error {error:.3g}")
    assert error <= TOLERANCE
