"""Every option of ``run`` and ``sweep`` is declared once (amnav's ``options.rs``): the command
line's help and the Python signature both carry each, with the same default."""

import inspect
import os
import re
import subprocess

import amnav
from amnav import _amnav

BIN = os.environ.get("AMNAV_BIN", "amnav")


def _help_blocks(command):
    """`amnav COMMAND --help` as {flag or positional name: its block of text}."""
    text = subprocess.run([BIN, command, "--help"], capture_output=True, text=True, check=True).stdout
    blocks, name = {"usage": next(l for l in text.splitlines() if l.startswith("Usage:"))}, None
    for line in text.splitlines():
        m = re.match(r"^\s{2,6}(?:-\w, )?--([a-z-]+)|^\s{2}\[([A-Z_]+)\]", line)
        if m:
            name = m.group(1) or m.group(2).lower()
            blocks[name] = ""
        elif name is not None:
            blocks[name] += line + "\n"
    return blocks


def _as_flags(help_text):
    """A help text as Python words its options (`seeds=`, `set='trials=N'`), in the command
    line's words (`--seeds`, `--set trials=N`)."""
    flag = lambda name: "--" + name.replace("_", "-")
    text = re.sub(r"\b([a-z_]+)='([^']*)'", lambda m: f"{flag(m.group(1))} {m.group(2)}", help_text)
    return re.sub(r"\b([a-z_]+)=(?=[\s,.;:)]|$)", lambda m: flag(m.group(1)), text)


def test_help_words_its_options_for_each_front_end():
    helps = {name: text for name, _, _, text, *_ in _amnav.RUN_FIELDS}
    assert helps["frozen"].endswith("(with train_worlds=)")
    assert "(the same as set='trials=N';" in helps["trials"]
    assert _as_flags(helps["trials"]).startswith("Trials per instance (the same as --set trials=N;")
    assert "--" not in "".join(helps.values())


def _python_default(kind, text):
    if kind == "flag":
        return False
    if text is None:
        return None
    return int(text) if text.isdigit() else text


def _check(command, fields, function, first, required):
    blocks = _help_blocks(command)
    signature = inspect.signature(function).parameters
    assert len(fields) > 10
    for name, kind, default, help_text, *_ in fields:
        flag = name.replace("_", "-")
        assert flag in blocks, f"amnav {command} --help has no --{flag}"
        block = blocks[flag]
        # The help is the declared one, as both front ends show it.
        assert " ".join(_as_flags(help_text).split()[:8]) in " ".join(block.split()), (name, block)
        shown = re.search(r"\[default: ([^\]]+)\]", block)
        if default is None:
            assert shown is None or name == "swarm", (name, shown)
        else:
            assert shown is not None and shown.group(1) == default, (name, block)
        assert name in signature, f"amnav.{function.__name__} has no {name}="
        if name == first and required:
            # Required on both sides: `--world` in the usage line, and no default in Python.
            assert f"--{flag} <" in blocks["usage"], blocks["usage"]
            assert signature[name].default is inspect.Parameter.empty
            continue
        assert signature[name].default == _python_default(kind, default), (name, signature[name].default)
    # The first option is positional in Python, every other one a keyword.
    assert list(signature)[0] == first
    assert all(signature[n].kind is inspect.Parameter.KEYWORD_ONLY for n, *_ in fields if n != first)


def test_every_run_option_is_declared_once():
    _check("run", _amnav.RUN_FIELDS, amnav.run, "world", required=True)
    assert amnav.DEFAULT_IMAGE_SIZE == int(dict((n, d) for n, _, d, *_ in _amnav.RUN_FIELDS)["image_size"])


def test_every_sweep_option_is_declared_once():
    _check("sweep", _amnav.SWEEP_FIELDS, amnav.sweep, "file", required=False)


def test_runs_new_keywords_work(tmp_path):
    family = os.path.join(os.path.dirname(__file__), "..", "..", "worlds", "families", "forest.toml")
    # worlds= draws a family's worlds, as --worlds; seed= is one seed; set= is --set.
    run = amnav.run(family, worlds="0..2", seed=3, set=["max_decisions=400"], trials=1, backend="cpu", progress=False)
    assert list(run.records["seed"]) == [3, 3]
    assert list(run.records["world"]) == [0, 1]
    assert max(run.records["decisions"]) <= 400
    # train_worlds= runs a curriculum, as --train-worlds.
    c = amnav.run(family, worlds="10..11", train_worlds="0..2", seeds=2, backend="cpu", progress=False)
    assert isinstance(c, amnav.Curriculum)
    for bad, message in [
        (dict(seed=1, seeds=2), "seed=:"),
        (dict(frozen=True), "frozen=:"),
        (dict(train_worlds="0..2", worlds="3..4", render=True), "render=:"),
        # A curriculum carries one robot's memory: robots are refused there, in one line.
        (dict(train_worlds="0..2", worlds="3..4", robots=2), "robots=: a curriculum runs one robot a world"),
        (dict(train_worlds="0..2", worlds="3..4", shared_memory=True), "shared_memory=: a curriculum"),
        (dict(train_worlds="0..2", worlds="3..4", arrived="leave"), "arrived=: a curriculum"),
        # A setting that is not KEY=VALUE is refused in one line, in a run and in a curriculum.
        (dict(worlds="0..1", set=["nonsense"]), "set=:"),
        # A family without worlds= is refused as the command line refuses it.
        (dict(), "worlds=: "),
        (dict(train_worlds="0..2", worlds="3..4", set=["nonsense"]), "set=:"),
    ]:
        try:
            amnav.run(family, backend="cpu", progress=False, **bad)
        except ValueError as e:
            assert message in str(e), e
        else:
            raise AssertionError(f"{bad} was not refused")


def test_the_stubs_are_the_native_modules():
    # mypy's stubtest imports amnav._amnav and checks _amnav.pyi against it: every name, class,
    # signature and default the stub declares is the module's, and the stub misses none.
    import sys

    done = subprocess.run([sys.executable, "-m", "mypy.stubtest", "amnav._amnav"], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "Success: no issues found in 1 module" in done.stdout


def test_the_package_type_checks():
    # mypy over the package's own sources (python/amnav, with the native module's stub): every
    # annotation holds, without an error to ignore. pyproject.toml's [tool.mypy] names the
    # libraries that ship no types.
    import sys

    package = os.path.join(os.path.dirname(__file__), "..")
    done = subprocess.run([sys.executable, "-m", "mypy", "-p", "amnav"], cwd=package, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout[-4000:] + done.stderr[-2000:]
    assert "Success: no issues found in 5 source files" in done.stdout, done.stdout


def test_the_options_page_names_each_calls_own_keywords():
    # docs/options.md (generated from the tables) gives each option's Python keyword: every one
    # it names is a keyword of that call, and run's and sweep's are all of theirs.
    page = (os.path.join(os.path.dirname(__file__), "..", "..", "docs", "options.md"))
    sections = re.split(r"^## `amnav (\w+)`.*$", open(page).read(), flags=re.M)
    found = {}
    for command, body in zip(sections[1::2], sections[2::2]):
        rows = [line.split(" | ") for line in body.splitlines() if line.startswith("| ") and "=`" in line]
        found[command] = [re.fullmatch(r"`(\w+)=`", cells[1]).group(1) for cells in rows if cells[1].startswith("`")]
    assert set(found) == {"run", "sweep", "render", "check"}
    assert "presets" in found["check"] and "frame_size" not in found["render"]
    for command, keywords in found.items():
        signature = inspect.signature(getattr(amnav, command)).parameters
        for keyword in keywords:
            assert keyword in signature, f"amnav.{command} has no {keyword}="
    for command, fields in [("run", _amnav.RUN_FIELDS), ("sweep", _amnav.SWEEP_FIELDS)]:
        assert found[command] == [name for name, *_ in fields]


def test_checks_set_is_the_command_lines():
    # set= reaches the check's parameters, as --set does (refused before any GPU is opened).
    try:
        amnav.check(["sparse6"], seeds=2, set=["etta=0.1"])
    except ValueError as e:
        assert "parameter `etta`: unknown key" in str(e), e
    else:
        raise AssertionError("set=['etta=0.1'] was not refused")


def test_check_and_render_take_their_tables_keywords():
    # check() and render() spell their signatures out (typed for mypy): each takes exactly the
    # keywords its table gives Python, with the table's defaults, and render's positional is
    # the table's.
    for function, fields in [(amnav.check, _amnav.CHECK_FIELDS), (amnav.render, _amnav.RENDER_FIELDS)]:
        parameters = inspect.signature(function).parameters
        keywords = {n: p.default for n, p in parameters.items() if p.kind is inspect.Parameter.KEYWORD_ONLY}
        declared = {kw: _python_default(kind, default) for _, kind, default, _, _, kw in fields if kw and kind != "positional"}
        assert keywords == declared, function.__name__
        positional = [kw for _, kind, _, _, _, kw in fields if kind == "positional"]
        assert positional == [n for n, p in parameters.items() if p.kind is inspect.Parameter.POSITIONAL_OR_KEYWORD][: len(positional)]


def test_curriculums_keywords_are_runs():
    # curriculum() is amnav.run's curriculum form: each of its keywords is one of run's options,
    # with run's default, but for the seeds' (100, as the table's help for seeds says).
    run = {name: (kind, default, help_text) for name, kind, default, help_text, *_ in _amnav.RUN_FIELDS}
    parameters = inspect.signature(amnav.curriculum).parameters
    own = {"progress"}
    for name, parameter in parameters.items():
        if parameter.kind is not inspect.Parameter.KEYWORD_ONLY or name in own:
            continue
        assert name in run, f"curriculum's {name}= is no option of amnav.run"
        kind, default, help_text = run[name]
        if name == "seeds":
            assert parameter.default == 100 and "100 for a curriculum" in help_text
        elif parameter.default is not inspect.Parameter.empty:
            assert parameter.default == _python_default(kind, default), name
