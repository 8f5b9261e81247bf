"""Long calls: the GIL is released while a batch runs, progress reaches a callback, Ctrl-C
stops the run within its part as KeyboardInterrupt, and a sweep resumes into its folder."""

import threading
import time

import numpy as np
import pandas as pd
import pytest

import amnav

# Long enough to be interrupted: whole dense12 trials, a few seconds on two cores.
LONG = dict(seeds=4000, trials=3, backend="cpu")


def test_the_gil_is_released_while_a_batch_runs():
    done = threading.Event()
    result = {}

    def work():
        result["run"] = amnav.run("sparse6", seeds=600, trials=3, backend="cpu", progress=False)
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1  # Python code on this thread runs only while the batch has let the GIL go.
        time.sleep(0.001)
    worker.join()
    assert result["run"].decisions > 0
    assert ticks > 20, ticks


def test_progress_reaches_a_callback():
    seen = []
    run = amnav.run("sparse6", seeds=300, trials=2, backend="cpu", progress=lambda d, t: seen.append((d, t)))
    assert seen, "the callback was never called"
    assert {t for _, t in seen} == {300}
    assert seen[-1] == (300, 300)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    assert len(run.records["seed"]) == 600


def test_a_failing_callback_stops_the_run():
    def fail(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        amnav.run("dense12", progress=fail, **LONG)


def test_ctrl_c_raises_keyboard_interrupt_within_the_part(ctrl_c):
    seen = []
    with ctrl_c(0.5), pytest.raises(KeyboardInterrupt):
        amnav.run("dense12", progress=lambda d, t: seen.append(d), **LONG)
    # It stopped with instances left: the run did not go on to its end.
    assert seen and seen[-1] < 4000, seen[-1:]
    # And the next call runs normally.
    assert amnav.run("sparse6", seeds=2, trials=1, backend="cpu", progress=False).decisions > 0


def test_tqdm_bar_when_installed(capsys):
    pytest.importorskip("tqdm")
    amnav.run("sparse6", seeds=50, trials=1, backend="cpu", progress=True)
    err = capsys.readouterr().err
    assert "amnav run" in err and "50/50" in err, err


def test_sweep_resumes_into_its_folder(cli, tmp_path):
    kwargs = dict(world="sparse6", grid={"eta": [0.1, 0.2], "sensor_range": "0.3:0.5:0.2"}, seeds=12,
                  trials=2, backend="cpu", progress=False)
    first = amnav.sweep(out=tmp_path / "py", **kwargs)
    assert first.finished and first.cells == 4 and first.skipped == 0
    cells = first.to_pandas()
    # A row per cell and trial.
    assert len(cells) == 8
    assert list(cells["cell"]) == [0, 0, 1, 1, 2, 2, 3, 3]
    assert list(cells["eta"]) == [0.1] * 4 + [0.2] * 4
    assert list(cells["sensor_range"]) == [0.3, 0.3, 0.5, 0.5] * 2
    assert cells["eta"].dtype == np.float64
    again = amnav.sweep(out=tmp_path / "py", **kwargs)
    assert again.skipped == 4
    # The same cells as the command line's sweep.
    cli("sweep", "--world", "sparse6", "--grid", "eta=0.1,0.2", "--grid", "sensor_range=0.3:0.5:0.2",
        "--seeds", 12, "--trials", 2, "--backend", "cpu", "--out", tmp_path / "cli")
    for name in ["cells.csv", "trials.csv"]:
        assert (tmp_path / "cli" / name).read_bytes() == (tmp_path / "py" / name).read_bytes(), name
    theirs = pd.read_csv(tmp_path / "cli" / "cells.csv")
    pd.testing.assert_frame_equal(cells, theirs)


@pytest.mark.parametrize("api", ["vulkan", "gl"])
def test_check_and_adapters(gpu, api):
    assert gpu["api"] and gpu["adapter"]
    apis = {a["api"].lower() for a in amnav.adapters()}
    if api not in apis:
        pytest.fail(f"no {api} adapter among {apis} (install mesa-vulkan-drivers, libegl1 libegl-mesa0 libgl1-mesa-dri)")
    report = amnav.check([amnav.World.shipped("trap")], seeds=10, presets=["default", "paper"], trials=2,
                         gpu_api=api)
    assert report == {
        "identical": True,
        "instances": 20,
        "trials": 40,
        "adapter": report["adapter"],
        "difference": None,
    }
    assert f"({api}, ".lower() in report["adapter"].lower(), report["adapter"]
    run = amnav.run("sparse6", seeds=6, trials=1, backend="gpu", gpu_api=api, progress=False)
    assert run.backend["api"].lower() == api
    with pytest.raises(ValueError, match="gpu_api=: `glide` is not one of"):
        amnav.run("sparse6", seeds=6, trials=1, backend="gpu", gpu_api="glide", progress=False)


def test_render_draws_what_the_data_allows(tmp_path):
    plain = amnav.run("sparse6", seeds=8, trials=2, backend="cpu", trace=1, progress=False)
    drawn = plain.render(tmp_path / "plain", image_size=400)
    names = {p.rsplit("/", 1)[-1] for p in drawn.written}
    # The heat map and the contact sheet are counted only by a run that asks for them.
    assert "paths.png" in names and "learning.png" in names and "heatmap.png" not in names
    full = amnav.run("sparse6", seeds=8, trials=2, backend="cpu", render=True, image_size=400, progress=False)
    full.save(tmp_path / "full")
    drawn = amnav.render(tmp_path / "full", image_size=400)
    assert drawn.not_drawn == {}
    assert {p.rsplit("/", 1)[-1] for p in drawn.written} >= {"heatmap.png", "paths.png", "learning.png"}
    # Animated, as `amnav run --animate`: the swarm needs the run to have sampled it.
    assert "swarm.png" in plain.render(tmp_path / "plain", image_size=400, animate=True).not_drawn
    moving = amnav.run("sparse6", seeds=8, trials=2, backend="cpu", image_size=400, progress=False,
                       animate=(200, 10, 8))
    drawn = moving.render(tmp_path / "moving", image_size=400, animate=(200, 10, 8))
    assert drawn.not_drawn == {}
    names = {p.rsplit("/", 1)[-1] for p in drawn.written}
    assert {"swarm.png", "trajectory.png"} <= names
    assert moving.summary["swarm"]["count"] == 8
