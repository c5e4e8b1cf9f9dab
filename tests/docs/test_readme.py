"""The README as a tested tutorial: every ```bash and ```python block runs as written.

Each ``##`` section of the README is one test. Its blocks run in order, in a fresh copy of the
repository (git's tracked files in a temporary folder, so nothing is written into the tree), with the Python running
this test first on ``PATH`` (the activated virtual environment of the README's "Set up"):

- a ```bash block runs in one ``bash`` (``set -eo pipefail``), with the copy as working folder;
- a ```python block runs as a fresh ``python`` script in the same folder (blocks share nothing
  but the files they write);
- a ```text block right after one of them is its expected output: each of its lines must occur,
  in order, among the lines printed (stdout and stderr), with every number masked (timings and
  last digits may change) and ``…`` matching any text; a line that is only ``…`` marks left-out
  lines;
- blocks in other fences (```console, ```toml, ```text elsewhere) are not run.

Sizes: a ``<!-- quick: OLD => NEW; ... -->`` comment on the line before a block lists text
substitutions that shrink a long block (a count of values, periods). They are applied when
``GEARCTL_README_QUICK`` is ``1`` (the default here; ``0`` runs the blocks at full size), and each
must change digits only, so the tested command is the shown one with smaller numbers.

The two set-up commands are not run here (this test runs inside them): the test checks that they
are the ones ``.ci/run`` runs.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
QUICK_VARIABLE = "GEARCTL_README_QUICK"
SETUP = 'python3 -m venv .venv && . .venv/bin/activate && pip install ".[test]"'
TESTS = "python -m pytest -q -n 2"
TIMEOUT = 900  # seconds per block: a cold compile cache builds each model once
IGNORED = {".git", ".venv", "__pycache__", ".pytest_cache", ".ruff_cache", "build", "docs/_build"}

_FENCE = re.compile(r"^```(\w*)\s*$")
_QUICK = re.compile(r"^<!--\s*quick:(.*)-->\s*$")
# A number; its decimal point only when a digit follows (so "…299.so" keeps its ".so"), and an
# exponent only when digits follow it.
_NUMBER = re.compile(r"[-+]?(?:\d+(?:\.\d+)?|\.\d+)(?:[eE][-+]?\d+)?")


def blocks(text):
    """The fenced blocks of a Markdown text: (section, language, code, quick substitutions)."""
    out, section, lines = [], "", text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("## "):
            section = line[3:].strip()
        fence = _FENCE.match(line)
        if fence:
            m = _QUICK.match(lines[i - 1]) if i else None
            quick = [tuple(s.strip() for s in p.split("=>")) for p in m[1].split(";")] if m else []
            j = i + 1
            while not lines[j].startswith("```"):
                j += 1
            out.append((section, fence[1], "\n".join(lines[i + 1 : j]) + "\n", quick))
            i = j
        i += 1
    return out


def shrink(code, quick):
    """``code`` with its quick substitutions applied (each checked: present, digits only)."""
    for old, new in quick:
        assert old in code, f"quick substitution {old!r} not found in the block"
        assert re.sub(r"\d", "", old) == re.sub(r"\d", "", new), (old, new)
        code = code.replace(old, new)
    return code


def _mask(line):
    return " ".join(_NUMBER.sub("#", line).split())  # numbers masked, runs of blanks as one


def expect(expected, printed):
    """Each line of ``expected`` matches a later line of ``printed`` (numbers masked, ``…`` any text)."""
    lines = [_mask(x) for x in printed.splitlines()]
    k = 0
    for want in expected.splitlines():
        if want.strip() in ("", "…"):
            continue
        parts = [re.escape(_mask(p)) for p in want.split("…")]
        pattern = re.compile(".*".join(parts))
        while k < len(lines) and not pattern.search(lines[k]):
            k += 1
        assert k < len(lines), (
            f"expected output line not printed: {want!r}\n--- printed:\n{printed}"
        )
        k += 1


def sections():
    """The README's sections that hold runnable blocks, in order."""
    names = []
    for section, lang, _, _ in blocks(README.read_text(encoding="utf-8")):
        if lang in ("bash", "python") and section not in names:
            names.append(section)
    return names


def _copy(dest):
    """The files a fresh clone has (git's tracked files), else the tree without build output."""
    try:
        listed = subprocess.run(
            ["git", "-C", str(ROOT), "ls-files", "-z"], capture_output=True, check=True, timeout=60
        ).stdout.decode()
    except (OSError, subprocess.SubprocessError):
        listed = ""
    files = [f for f in listed.split("\0") if f]
    if not files:

        def ignore(folder, names):
            rel = Path(folder).relative_to(ROOT)
            return [
                n
                for n in names
                if n in IGNORED or str(rel / n) in IGNORED or n.endswith(".egg-info")
            ]

        shutil.copytree(ROOT, dest, symlinks=True, ignore=ignore)
        return
    for name in files:
        src, dst = ROOT / name, dest / name
        if src.is_file():
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)


def _env():
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    env.pop("GEARCTL_PROGRESS", None)
    return env


def test_readme_python_and_bash_blocks_are_found():
    found = blocks(README.read_text(encoding="utf-8"))
    langs = {lang for _, lang, _, _ in found}
    assert {"bash", "python", "text"} <= langs
    assert len(sections()) >= 12
    # Every runnable block is in a section, every quick list shrinks something.
    for section, lang, code, quick in found:
        assert section, code
        if quick:
            assert lang in ("bash", "python")
            shrink(code, quick)


def test_setup_commands_are_those_of_ci():
    text = README.read_text(encoding="utf-8")
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    setup = [code for section, lang, code, _ in blocks(text) if section.startswith("Set up")]
    assert setup and setup[0].splitlines()[0] == SETUP
    assert TESTS in setup[0].splitlines()
    assert SETUP in ci.splitlines() and TESTS in ci.splitlines()


def test_quick_substitutions_change_only_numbers():
    with pytest.raises(AssertionError):
        shrink("gearctl sweep wang2017 --values 0.5:2.5:201\n", [("2.5:201", "2.5,21")])
    assert shrink("--values 0.5:2.5:201\n", [("2.5:201", "2.5:21")]) == "--values 0.5:2.5:21\n"


def test_expected_output_matching():
    # a file name whose hash ends in a digit keeps its suffix (it depended on the hash)
    expect("gearctl_….so\ngearctl_….so.sha256", "gearctl_9eb9e299.so\ngearctl_9eb9e299.so.sha256\n")
    printed = (
        "wang2017: T = 5.23599, 300 + 100 periods (rk4, 0.068 s)\n  RMS of the DTE: 0.935629\n"
    )
    expect("wang2017: T = 5.23599, 300 + 100 periods (rk4, 0.1 s)\n…\n  RMS of the DTE: …", printed)
    with pytest.raises(AssertionError):
        expect("  RMS of the DTE: 1\nwang2017: T = 5", printed)  # order matters
    with pytest.raises(AssertionError):
        expect("  RMS of the output: 0.9", printed)


@pytest.mark.parametrize("section", sections())
def test_readme_section_runs_as_written(section, tmp_path):
    quick = os.environ.get(QUICK_VARIABLE, "1") != "0"
    clone = tmp_path / "gearctl"
    _copy(clone)
    env = _env()
    env[QUICK_VARIABLE] = "1" if quick else "0"
    printed = None
    for k, (sec, lang, code, subs) in enumerate(blocks(README.read_text(encoding="utf-8"))):
        if sec != section:
            continue
        if lang == "text" and printed is not None:
            expect(code, printed)
        printed = None
        if lang not in ("bash", "python"):
            continue
        if quick:
            code = shrink(code, subs)
        if lang == "bash":
            lines = [x for x in code.splitlines() if x.strip() not in (SETUP, TESTS)]
            cmd = ["bash", "-c", "set -eo pipefail\n" + "\n".join(lines)]
        else:
            # Not beside the clone: a script's folder leads sys.path, and the clone's folder
            # "gearctl" there would shadow the installed package as a namespace package.
            script = tmp_path / "blocks" / f"block{k}.py"
            script.parent.mkdir(exist_ok=True)
            script.write_text(code, encoding="utf-8")
            cmd = [sys.executable, str(script)]
        proc = subprocess.run(
            cmd,
            cwd=clone,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=TIMEOUT,
        )
        assert proc.returncode == 0, f"README block failed ({section}):\n{code}\n---\n{proc.stdout}"
        assert "Traceback" not in proc.stdout, proc.stdout
        printed = proc.stdout


BENCHMARKS = sorted((ROOT / "benchmarks").glob("*.py"))  # peers/run.py needs the bench extra


@pytest.mark.parametrize("script", BENCHMARKS, ids=lambda p: p.name)
def test_benchmark_help_prints_usage_and_exits(script):
    proc = subprocess.run(
        [sys.executable, str(script), "--help"],
        capture_output=True,
        text=True,
        timeout=120,
        env=_env(),
        cwd=ROOT,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith(f"usage: {script.name}")


def test_toml_blocks_are_quoted_from_the_template():
    template = (ROOT / "models" / "template.toml").read_text(encoding="utf-8").splitlines()
    quoted = [
        code for _, lang, code, _ in blocks(README.read_text(encoding="utf-8")) if lang == "toml"
    ]
    assert quoted
    for code in quoted:
        k = 0
        for line in code.splitlines():
            while k < len(template) and template[k] != line:
                k += 1
            assert k < len(template), (
                f"README's template line not in models/template.toml: {line!r}"
            )


def test_template_uses_every_field_of_a_model_file():
    import tomllib

    from gearctl.model import files, schema

    data = tomllib.loads((ROOT / "models" / "template.toml").read_text(encoding="utf-8"))
    assert set(data) == files._TOP  # every top-level field ([geometry] has its own section)
    used = set().union(*(row.keys() for row in data["parameters"]))
    assert used == schema.PARAMETER_KEYS
    model = files.load_model("template")
    assert model.name == "template" and model.meta["report"]["param"] == "Omega"
