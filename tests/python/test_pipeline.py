"""generate/train/evaluate from Python: the CLI's options and defaults, the CLI's JSON, progress
callbacks, and Ctrl-C (SIGINT) stopping a run as it stops the CLI."""

import os
import signal
import time

import numpy as np
import pytest

import seegrasp
from conftest import cli_error, read_json, run_cli, small_dataset  # noqa: F401  (a fixture)

# What differs between two runs of the same command: clocks, memory, the output's name, and
# the demonstrations a worker finished past the needed ones (discarded, timing-dependent).
VARYING = {"discarded_demos", "seconds", "pairs_per_s", "peak_rss_mib", "dataset", "merge_seconds", "run", "model",
           "last", "train_pairs_per_s", "overall_pairs_per_s", "step_s_median",
           "steady_pairs_per_s", "wall_s", "loader_wait_s", "validation_s", "checkpoint_s",
           "peak_rss_mb"}


def steady(report):
    return {k: v for k, v in report.items() if k not in VARYING}


def test_generate_reports_what_the_cli_reports(tmp_path):
    events = []
    ours = seegrasp.generate(dataset=tmp_path / "py.h5", pairs=60, image_size=64, seed=3,
                             threads=2, progress=events.append)
    run_cli("generate", "--dataset", tmp_path / "cli.h5", "--pairs", 60, "--image-size", 64,
            "--seed", 3, "--threads", 2, "--json", tmp_path / "cli.json")
    assert steady(ours) == steady(read_json(tmp_path / "cli.json"))
    assert ours["dataset"] == str(tmp_path / "py.h5")
    py, cli = seegrasp.dataset.open(tmp_path / "py.h5"), seegrasp.dataset.open(tmp_path / "cli.h5")
    np.testing.assert_array_equal(py.images(0), cli.images(0))
    assert events[-1]["final"] and events[-1]["label"] == "generate"
    assert events[-1]["done"] == ours["pairs"] and events[-1]["unit"] == "pairs"


def test_train_takes_the_clis_defaults_and_ends_with_its_weights(tmp_path, small_dataset):
    options = dict(preset="quick", steps=6, batch=8, threads=2)
    ours = seegrasp.train(dataset=small_dataset, out=tmp_path / "py", **options)
    run_cli("train", "--dataset", small_dataset, "--out", tmp_path / "cli", "--preset", "quick",
            "--steps", 6, "--batch", 8, "--threads", 2, "--json", tmp_path / "cli.json")
    cli = read_json(tmp_path / "cli.json")
    assert ours.keys() == cli.keys()
    assert steady(ours) == steady(cli)
    py_model = seegrasp.Model.load(ours["model"])
    cli_model = seegrasp.Model.load(cli["model"])
    for name, tensor in cli_model.weights().items():
        np.testing.assert_array_equal(py_model.weights()[name], tensor, err_msg=name)


def test_evaluate_returns_the_clis_report_on_the_same_episodes(tmp_path):
    events = []
    ours = seegrasp.evaluate(controller="expert", episodes=3, seed=4, threads=2,
                             progress=events.append)
    run_cli("eval", "--controller", "expert", "--episodes", 3, "--seed", 4, "--threads", 2,
            "--json", tmp_path / "cli.json")
    assert ours == read_json(tmp_path / "cli.json")
    assert ours["episodes"] == 3 and len(ours["per_episode"]) == 3
    assert events[-1] == {**events[-1], "label": "eval expert/static", "done": 3, "total": 3,
                          "final": True}


def test_a_list_argument_is_the_clis_comma_list(tmp_path):
    report = seegrasp.evaluate(controller="expert", episodes=1, tilt=[0, 10], gripper="virtual",
                               threads=2)
    assert report["sweep_parameter"] == "tilt_deg"
    assert [p["config"]["tilt_deg"] for p in report["sweep"]] == [0, 10]
    assert seegrasp.command_line("evaluate", {"tilt": [0, 10.5], "precision": True}) == [
        "eval", "--tilt", "0,10.5", "--precision"]
    assert seegrasp.command_line("evaluate", {"feed_forward": False, "align_fingers": False}) == [
        "eval", "--feed-forward", "off"]


def test_unknown_or_malformed_arguments_are_refused_as_the_cli_refuses_them():
    with pytest.raises(TypeError, match="unexpected keyword argument 'episdoes'"):
        seegrasp.evaluate(episdoes=3)
    with pytest.raises(TypeError, match="precision is a flag"):
        seegrasp.evaluate(precision="yes")
    with pytest.raises(seegrasp.ConfigError) as caught:
        seegrasp.evaluate(controller="expert", scenario="sideways", episodes=1)
    assert str(caught.value) == cli_error("eval", "--controller", "expert", "--scenario",
                                          "sideways", "--episodes", 1)


def test_an_exception_in_the_progress_callback_stops_the_run_and_is_raised(tmp_path):
    def fail(event):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        seegrasp.generate(dataset=tmp_path / "D.h5", pairs=5000, image_size=64, threads=2,
                          progress=fail)
    assert not (tmp_path / "D.h5").exists()


def interrupt_at(n):
    """A progress callback that sends this process SIGINT at its n-th call (Ctrl-C)."""
    calls = []

    def callback(event):
        calls.append(event)
        if len(calls) == n:
            os.kill(os.getpid(), signal.SIGINT)

    return callback


def test_ctrl_c_stops_training_keeping_its_checkpoint_and_resume_ends_as_an_uninterrupted_run(
        tmp_path, small_dataset):
    options = dict(preset="quick", steps=12, batch=8, threads=2, checkpoint_every=2)
    with pytest.raises(KeyboardInterrupt, match="keeps its last checkpoint"):
        seegrasp.train(dataset=small_dataset, out=tmp_path / "run", progress=interrupt_at(3),
                       **options)
    assert (tmp_path / "run" / "checkpoint.safetensors").exists()
    assert not (tmp_path / "run" / "model.safetensors").exists()
    resumed = seegrasp.train(dataset=small_dataset, out=tmp_path / "run", resume=True, **options)
    assert resumed["start_step"] > 0 and resumed["steps"] == 12
    whole = seegrasp.train(dataset=small_dataset, out=tmp_path / "whole", **options)
    a, b = seegrasp.Model.load(resumed["last"]), seegrasp.Model.load(whole["last"])
    for name, tensor in b.weights().items():
        np.testing.assert_array_equal(a.weights()[name], tensor, err_msg=name)


def test_ctrl_c_stops_generation_and_evaluation_writing_nothing(tmp_path):
    with pytest.raises(KeyboardInterrupt, match="nothing written"):
        seegrasp.generate(dataset=tmp_path / "D.h5", pairs=200000, image_size=64, threads=2,
                          progress=interrupt_at(1))
    assert not (tmp_path / "D.h5").exists()
    with pytest.raises(KeyboardInterrupt, match="nothing written"):
        seegrasp.evaluate(controller="expert", episodes=200, threads=2,
                          json=tmp_path / "e.json", progress=interrupt_at(1))
    assert not (tmp_path / "e.json").exists()
    # Python's own handler is back: a SIGINT now is an ordinary KeyboardInterrupt.
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)


def test_a_second_call_while_one_runs_is_refused(tmp_path):
    import threading
    started, results = threading.Event(), []

    def first():
        def hold(event):
            started.set()
            time.sleep(0.5)
        results.append(seegrasp.evaluate(controller="expert", episodes=2, threads=1,
                                         progress=hold))

    worker = threading.Thread(target=first)
    worker.start()
    assert started.wait(30)
    with pytest.raises(seegrasp.Error, match="another generate/train/evaluate is running"):
        seegrasp.evaluate(controller="expert", episodes=1)
    worker.join()
    assert results[0]["episodes"] == 2
