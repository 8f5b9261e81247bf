"""Every error path: bad input raises ValueError with the command line's own message (the file
and line for a world file), a refused folder FolderError, and nothing is left half-written."""

import os
import re

import pytest

import amnav

QUIET = dict(progress=False, backend="cpu")


def cli_message(cli, *args):
    """The one line `amnav` prints for bad input, without its `amnav: error: ` prefix."""
    done = cli(*args, check=False)
    assert done.returncode == 2, done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("amnav: error: ")
    return line[len("amnav: error: "):]


def python_words(message):
    """The command line's message as Python words it: an option's flag (`--image-size:`) as its
    keyword (`image_size=:`), the rest the same."""
    m = re.match(r"--([a-z][a-z-]*): (.*)", message, re.S)
    return f"{m.group(1).replace('-', '_')}=: {m.group(2)}" if m else message


@pytest.mark.parametrize(
    "kwargs, flags",
    [
        ({"nonsense": 1}, ["--set", "nonsense=1"]),
        ({"max_decisions": 0}, ["--set", "max_decisions=0"]),
        ({"cone": 200.0}, ["--set", "cone=200.0"]),
        ({"memory": "bogus"}, ["--set", "memory=bogus"]),
        ({"learn": "maybe"}, ["--set", "learn=maybe"]),
        ({"trials": 0}, ["--trials", "0"]),
        ({"trials": 101}, ["--trials", "101"]),
        ({"seeds": 0}, ["--seeds", "0"]),
        ({"threads": 0}, ["--threads", "0"]),
        ({"threads": 100000}, ["--threads", "100000"]),
        ({"render": True, "image_size": 10}, ["--render", "--image-size", "10"]),
    ],
)
def test_bad_parameters_raise_the_clis_message(cli, tmp_path, kwargs, flags):
    kwargs = {"seeds": 4, **kwargs}
    args = ["run", "--world", "worlds/sparse6.toml", "--backend", "cpu", "--out", tmp_path / "out"]
    if "seeds" not in {f.lstrip("-") for f in flags}:
        args += ["--seeds", "4"]
    expected = python_words(cli_message(cli, *args, *flags))
    with pytest.raises(ValueError) as raised:
        amnav.run("sparse6", **{**QUIET, **kwargs})
    assert str(raised.value) == expected
    assert not (tmp_path / "out").exists()


def test_bad_preset_and_backend():
    with pytest.raises(ValueError, match=r"preset=: `fast` is not one of default, paper, expert"):
        amnav.run("sparse6", preset="fast", seeds=2, progress=False)
    with pytest.raises(ValueError, match=r"backend=: `tpu` is not one of auto, cpu, gpu"):
        amnav.run("sparse6", backend="tpu", seeds=2, progress=False)
    with pytest.raises(ValueError, match=r"no shipped world is called `sparse7`"):
        amnav.World.shipped("sparse7")
    with pytest.raises(ValueError, match=r"seed=: -1 is outside 0 to 4294967295"):
        amnav.run("sparse6", seeds=[1, -1], **QUIET)
    with pytest.raises(ValueError, match=r"trials=: 1.5 is not an integer"):
        amnav.run("sparse6", seeds=2, trials=1.5, **QUIET)


BAD_WORLD = """name = "broken"
arena = { width = 10, height = 10 }
start = { x = 1, y = 1, heading = 0 }
target = { x = 9, y = 9 }
circles = [ { x = 5, y = 5, r = -1 } ]
"""


def test_a_bad_world_file_names_the_file_and_line(cli, tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text(BAD_WORLD)
    with pytest.raises(ValueError) as raised:
        amnav.World.load(path)
    message = str(raised.value)
    assert message.startswith(f"{path}:5: "), message
    assert cli_message(cli, "world", "check", path) == message
    with pytest.raises(ValueError, match=r"^<text>:5: "):
        amnav.World.from_toml(BAD_WORLD)
    with pytest.raises(ValueError, match=r"^<text>:1: "):
        amnav.World.from_toml("this is not toml")
    with pytest.raises(OSError, match="missing.toml"):
        amnav.World.load(tmp_path / "missing.toml")


def test_a_name_is_resolved_as_the_command_line_resolves_it(cli, tmp_path, monkeypatch):
    """One resolver: from an empty folder a shipped world's name is that world, a shipped
    family's name without its worlds is refused as the command line refuses it (each in its
    words), and an unknown name is refused with the names there are."""
    monkeypatch.chdir(tmp_path)
    assert amnav.World.load("dense12").name == "dense12"
    with pytest.raises(ValueError) as raised:
        amnav.World.load("forest")
    said = "forest is a family: say which of its worlds, as "
    assert str(raised.value) == f"worlds=: {said}worlds='A..B'"
    assert cli_message(cli, "run", "--world", "forest") == f"--worlds: {said}--worlds A..B"
    with pytest.raises(ValueError, match=r"^worlds=: forest is a family: say which of its worlds"):
        amnav.run("forest", seeds=2, **QUIET)
    with pytest.raises(ValueError) as raised:
        amnav.World.load("forrest")
    assert str(raised.value) == cli_message(cli, "run", "--world", "forrest")
    assert "families: " in str(raised.value) and "forest" in str(raised.value)


def test_a_bad_family_index(repo):
    family = amnav.Family.load(repo / "worlds" / "families" / "forest.toml")
    with pytest.raises(ValueError, match="stop must be above start"):
        family.worlds(5, 5)
    with pytest.raises(ValueError, match="one family"):
        amnav.run([family.world(0), amnav.World.shipped("sparse6")], seeds=2, **QUIET)
    with pytest.raises(ValueError, match="worlds="):
        amnav.sweep(world=str(repo / "worlds" / "families" / "forest.toml"), worlds="9..3", progress=False)


def test_a_folder_amnav_did_not_make_is_refused(tmp_path):
    run = amnav.run("sparse6", seeds=3, trials=1, **QUIET)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my notes")
    for force in [False, True]:
        with pytest.raises(amnav.FolderError, match="notes.txt|not made by amnav|manifest"):
            run.save(mine, force=force)
    assert os.listdir(mine) == ["notes.txt"]
    # A folder of another run is refused, naming the difference, unless forced.
    run.save(tmp_path / "a")
    other = amnav.run("sparse6", seeds=4, trials=1, **QUIET)
    with pytest.raises(amnav.FolderError, match="seeds"):
        other.save(tmp_path / "a")
    other.save(tmp_path / "a", force=True)
    assert (tmp_path / "a" / "trials.csv").read_text().count("\n") == 1 + 4


def test_bad_sweep_input(tmp_path):
    with pytest.raises(ValueError, match="grid"):
        amnav.sweep(world="sparse6", grid={"nonsense": [1, 2]}, seeds=2, out=tmp_path / "s", progress=False)
    with pytest.raises(ValueError, match="chunk="):
        amnav.sweep(world="sparse6", grid={"eta": [0.1]}, seeds=2, chunk=0, out=tmp_path / "s", progress=False)
    with pytest.raises(ValueError, match="shard="):
        amnav.sweep(world="sparse6", grid={"eta": [0.1]}, seeds=2, shard="3/2", out=tmp_path / "s", progress=False)
    assert not (tmp_path / "s").exists()
