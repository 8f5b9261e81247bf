"""What a hostile but fair user tries from Python: B9 of the probe (``Family.worlds`` without a
limit, deaf to Ctrl-C) and the arguments whose errors named the wrong thing or leaked
internals. Every refusal is a ValueError (or MemoryError) in the command line's words."""

import time

import pytest

import amnav

FOREST = "worlds/families/forest.toml"


def test_b9_family_worlds_refuses_more_than_the_cli_at_once(repo):
    family = amnav.Family.load(repo / FOREST)
    started = time.monotonic()
    with pytest.raises(ValueError, match=r"0\.\.1000001 names 1000001 worlds, more than 1000000"):
        family.worlds(0, 1000001)
    assert time.monotonic() - started < 1.0
    with pytest.raises(ValueError, match=r"-1 is outside the world indices 0 to 4294967295"):
        family.worlds(-1, 2)
    assert [w.name for w in family.worlds(3, 5)] == ["forest-3", "forest-4"]


def test_b9_family_worlds_stops_on_ctrl_c(repo, ctrl_c):
    family = amnav.Family.load(repo / "worlds/families/dense-forest.toml")
    # How long 2,000 worlds take here, to show that the interrupted call stopped long before
    # its 1,000,000 were drawn.
    started = time.monotonic()
    family.worlds(0, 2000)
    per_world = (time.monotonic() - started) / 2000
    started = time.monotonic()
    with ctrl_c(0.5), pytest.raises(KeyboardInterrupt):
        family.worlds(0, 1000000)
    stopped_after = time.monotonic() - started
    assert stopped_after < 0.25 * per_world * 1000000, (stopped_after, per_world)
    # And the next call draws as before.
    assert len(family.worlds(0, 2)) == 2


def test_arguments_are_refused_in_the_command_lines_words(tmp_path):
    sparse6 = amnav.World.shipped("sparse6")
    with pytest.raises(ValueError, match=r"seeds=: 5\.0 is neither a count \(an integer\) nor a sequence of seeds"):
        amnav.run(sparse6, seeds=5.0, progress=False)
    with pytest.raises(ValueError, match=r"seeds=: 1000000000000 is more than the 4294967296 seeds there are"):
        amnav.run(sparse6, seeds=10**12, progress=False)
    with pytest.raises(ValueError, match=r"animate=: 'yes' is neither True, False nor \(frame_size, fps, swarm\)"):
        amnav.run(sparse6, seeds=2, animate="yes", progress=False)
    with pytest.raises(ValueError, match=r"image_size=: 10000000000 is outside 200 to 8000 pixels"):
        amnav.run(sparse6, seeds=2, render=True, image_size=10**10, progress=False)
    with pytest.raises(ValueError, match=r"seeds=: -2 is negative"):
        amnav.check(["sparse6"], seeds=-2)
    # A count is checked against the memory before a seed is listed: at once.
    started = time.monotonic()
    with pytest.raises(MemoryError, match=r"a batch of 4000000000 instances x 3 trials needs about"):
        amnav.run(sparse6, seeds=4_000_000_000, progress=False)
    assert time.monotonic() - started < 5.0
    done = amnav.run(sparse6, seeds=2, trials=1, backend="cpu", progress=False)
    folder = tmp_path / "run"
    done.save(folder)
    with pytest.raises(ValueError, match=r"image_size=: 10000000000 is outside 200 to 8000 pixels"):
        amnav.render(folder, image_size=10**10)


def test_check_takes_names_and_files_as_worlds(repo, gpu):
    by_name = amnav.check(["sparse6"], seeds=2, trials=1, presets=["default"])
    by_file = amnav.check([repo / "worlds/sparse6.toml"], seeds=2, trials=1, presets=["default"])
    assert by_name["identical"] and by_file["identical"]
    assert by_name["instances"] == by_file["instances"] == 2


def test_an_os_error_keeps_its_cause(tmp_path):
    # As `amnav: error: cannot read nowhere.toml: No such file or directory (os error 2)`.
    with pytest.raises(OSError, match=r"cannot read .*nowhere\.toml: No such file or directory"):
        amnav.World.load(tmp_path / "nowhere.toml")
    with pytest.raises(OSError, match=r"cannot read .*nowhere\.toml: No such file or directory"):
        amnav.Family.load(tmp_path / "nowhere.toml")
