"""The documentation is tested: every command and code block of README.md and the guide under
docs/ runs, and every output a page quotes is compared with what the command prints, the
timings aside. A renamed flag or a changed default fails here instead of in a reader's shell.

A block is read by its fence's language:

- `console`: `$ COMMAND` lines (a trailing backslash continues one), each followed by the
  stdout it prints, compared line for line. `...` in a quoted line stands for any text;
  durations (`1.60 s`), rates (`8.50M decisions/s`) and the thread count are not compared.
- `sh`: commands, one a line (`#` starts a comment); each must succeed.
- `python`: run by this interpreter; it must succeed.
- `toml`: a world or family file, which `amnav world check` must accept; after
  `<!-- test: file PATH -->`, a copy of that file, which must hold the same lines.
- `text`: after `<!-- test: synopsis -->`, a command synopsis: every `--flag` of an
  `amnav SUB` line must be in `amnav SUB --help`.
- `rust`: a doctest: src/lib.rs includes the page, so `cargo test` compiles and runs it.

A marker, an HTML comment on the line before a fence, changes how it runs:
`<!-- test: replace `A` with `B` -->` runs it with A replaced by B (smaller; only where no
output is quoted), `<!-- test: gpu -->` needs a GPU adapter, `<!-- test: slurm -->` the live
Slurm of test_cluster.py, `<!-- test: cluster -->` marks the scripts test_cluster.py runs, and
`<!-- test: skip REASON -->` leaves a block out, with its reason in the listing. A fence of
any other language fails the test, so that nothing is left out unseen.

Each page runs in a working folder of its own, which links the repository's worlds/, sweeps/
and python/; `amnav` there is the release binary, and `python` this interpreter.
"""

import os
import pathlib
import re
import subprocess
import sys
from dataclasses import dataclass, field
from typing import List, Optional, Tuple

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]
BINARY = pathlib.Path(os.environ.get("AMNAV_BIN", REPO / "target" / "release" / "amnav")).resolve()
PAGES = ["README.md"] + sorted(
    str(p.relative_to(REPO)) for p in (REPO / "docs").rglob("*.md") if p.parent.name != "paper"
)
KNOWN = {"console", "sh", "python", "toml", "text", "rust", "bash", "yaml"}


@dataclass
class Block:
    page: str
    line: int
    language: str
    body: str
    markers: List[str] = field(default_factory=list)

    def where(self) -> str:
        return f"{self.page}:{self.line}"

    def marker(self, name: str) -> Optional[str]:
        for m in self.markers:
            if m == name or m.startswith(name + " "):
                return m[len(name):].strip()
        return None


def blocks(page: str) -> List[Block]:
    """The fenced blocks of `page`, each with the markers on the lines just before it."""
    lines = (REPO / page).read_text().split("\n")
    found, markers, i = [], [], 0
    while i < len(lines):
        line = lines[i]
        marker = re.fullmatch(r"<!-- test: (.*) -->", line.strip())
        if marker:
            markers.append(marker.group(1))
        elif line.startswith("```"):
            language = line[3:].strip()
            end = next(j for j in range(i + 1, len(lines)) if lines[j].startswith("```"))
            found.append(Block(page, i + 1, language, "\n".join(lines[i + 1 : end]) + "\n", markers))
            markers, i = [], end
        elif line.strip():
            markers = []
        i += 1
    return found


def commands(text: str) -> List[str]:
    """The lines of a `sh` block as commands: comments dropped, continuations joined."""
    out, pending = [], ""
    for line in text.splitlines():
        line = re.sub(r"(^|\s)#.*$", "", line).rstrip()
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        line = pending + line
        pending = ""
        if line.strip():
            out.append(line.strip())
    return out


def console(text: str) -> List[Tuple[str, List[str]]]:
    """A console block's commands, each with the output lines quoted after it."""
    out: List[Tuple[str, List[str]]] = []
    lines = text.rstrip("\n").split("\n")
    i = 0
    while i < len(lines):
        assert lines[i].startswith("$ "), f"a console block's line {i + 1} is not a `$ ` command: {lines[i]!r}"
        command = lines[i][2:]
        while command.endswith("\\"):
            i += 1
            command = command[:-1] + " " + lines[i].strip()
        i += 1
        quoted = []
        while i < len(lines) and not lines[i].startswith("$ "):
            quoted.append(lines[i])
            i += 1
        out.append((command, quoted))
    return out


def normalise(line: str) -> str:
    """A printed line with what differs between runs of the same command taken out."""
    line = re.sub(r"\d+(\.\d+)?[KMG]? decisions/s", "<rate> decisions/s", line)
    line = re.sub(r"\b\d+(\.\d+)? (s|ms)\b", r"<time> \2", line)
    return re.sub(r"\b\d+ threads?\b", "<n> threads", line)


def matches(quoted: str, printed: str) -> bool:
    pattern = ".*".join(re.escape(part) for part in normalise(quoted).split("..."))
    return re.fullmatch(pattern, normalise(printed)) is not None


class Page:
    """A page's working folder, and how its commands run there."""

    def __init__(self, folder: pathlib.Path):
        self.folder = folder
        for name in ("worlds", "sweeps", "python"):
            (folder / name).symlink_to(REPO / name)
        bin_dir = folder / ".bin"
        bin_dir.mkdir()
        (bin_dir / "amnav").symlink_to(BINARY)
        (bin_dir / "python").symlink_to(sys.executable)
        (bin_dir / "python3").symlink_to(sys.executable)
        self.bin_dir = bin_dir

    def run(self, block: Block, command: List[str], what: str) -> subprocess.CompletedProcess:
        # The environment as it is now: a fixture (Slurm's) may have set a variable since.
        env = dict(os.environ, PATH=f"{self.bin_dir}{os.pathsep}{os.environ['PATH']}")
        done = subprocess.run(command, cwd=self.folder, env=env, capture_output=True, text=True, timeout=900)
        assert done.returncode == 0, (
            f"{block.where()}: {what} failed ({done.returncode}):\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
        )
        return done

    def shell(self, block: Block, command: str) -> subprocess.CompletedProcess:
        return self.run(block, ["bash", "-c", command], f"`{command}`")


def replaced(block: Block) -> str:
    body = block.body
    for marker in block.markers:
        found = re.fullmatch(r"replace `([^`]*)` with `([^`]*)`", marker)
        if found:
            assert found.group(1) in body, f"{block.where()}: the block has no `{found.group(1)}` to replace"
            body = body.replace(found.group(1), found.group(2))
    return body


def check_console(page: Page, block: Block) -> int:
    ran = 0
    for command, quoted in console(block.body):
        if quoted:
            assert body_unreplaced(block), f"{block.where()}: a block that quotes output runs as it is written"
        printed = page.shell(block, command).stdout.rstrip("\n").split("\n")
        if quoted:
            assert len(printed) == len(quoted) and all(matches(q, p) for q, p in zip(quoted, printed)), (
                f"{block.where()}: `{command}` printed\n" + "\n".join(printed) + "\nbut the page quotes\n" + "\n".join(quoted)
            )
        ran += 1
    return ran


def body_unreplaced(block: Block) -> bool:
    return not any(m.startswith("replace ") for m in block.markers)


def check_synopsis(page: Page, block: Block) -> int:
    checked = 0
    current = None
    for line in block.body.splitlines():
        code = line.split("#", 1)[0]
        start = re.match(r"amnav( (world check|[a-z]+))?", code)
        if start:
            current = start.group(1) or ""
        if current is None:
            continue
        flags = re.findall(r"--[a-z][a-z-]*", code)
        if flags:
            helptext = page.run(block, [str(BINARY), *current.split(), "--help"], f"amnav {current} --help").stdout
            for flag in flags:
                assert re.search(rf"{flag}\b", helptext), f"{block.where()}: `amnav {current}` has no {flag} (its --help)"
                checked += 1
    assert checked, f"{block.where()}: a synopsis with no flags"
    return checked


def check_toml(page: Page, block: Block) -> None:
    copy = block.marker("file")
    if copy is not None:
        def lines(text):
            return [l.split("#", 1)[0].rstrip() for l in text.splitlines() if l.split("#", 1)[0].strip()]

        assert lines(block.body) == lines((REPO / copy).read_text()), f"{block.where()}: the block is not {copy}"
        return
    path = page.folder / f"block-{block.line}.toml"
    path.write_text(block.body)
    page.run(block, [str(BINARY), "world", "check", str(path)], "amnav world check of the block")


@pytest.mark.parametrize("name", PAGES)
def test_page(name, tmp_path, request, capsys):
    page = Page(tmp_path)
    ran, left = {}, []

    def count(kind, n=1):
        ran[kind] = ran.get(kind, 0) + n

    for block in blocks(name):
        assert block.language in KNOWN, f"{block.where()}: a ```{block.language or '(no language)'} block the tests do not know"
        reason = block.marker("skip")
        if reason is not None:
            left.append(f"line {block.line} ({reason})")
            continue
        if block.marker("gpu") is not None:
            request.getfixturevalue("gpu")
        if block.marker("slurm") is not None:
            request.getfixturevalue("slurm")
        if block.marker("cluster") is not None:
            assert block.language in ("bash", "yaml"), block.where()
            count("run by test_cluster.py")
            continue
        assert block.language != "bash" and block.language != "yaml", (
            f"{block.where()}: a ```{block.language} block runs only as a cluster script (`<!-- test: cluster -->`)"
        )
        if block.language == "console":
            count("console commands", check_console(page, block))
        elif block.language == "sh":
            for command in commands(replaced(block)):
                page.shell(block, command)
                count("sh commands")
        elif block.language == "python":
            script = tmp_path / f"block-{block.line}.py"
            script.write_text(replaced(block))
            page.run(block, [sys.executable, str(script)], "the Python block")
            count("python blocks")
        elif block.language == "toml":
            check_toml(page, block)
            count("toml files")
        elif block.language == "text":
            assert block.marker("synopsis") is not None, f"{block.where()}: a ```text block is a synopsis only"
            count("synopsis flags", check_synopsis(page, block))
        elif block.language == "rust":
            lib = (REPO / "src" / "lib.rs").read_text()
            assert f'include_str!("../{name}")' in lib, f"{block.where()}: src/lib.rs must include {name} as a doctest"
            count("rust doctests (cargo test)")
    with capsys.disabled():
        listing = ", ".join(f"{n} {kind}" for kind, n in ran.items()) or "nothing to run"
        print(f"\n  {name}: {listing}" + (f"; left out: {'; '.join(left)}" if left else ""))
