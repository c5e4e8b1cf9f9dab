"""``gearctl --help``: its examples run as written; each command's help opens with what it
computes; one range syntax (START:STOP:COUNT sampled, START:STOP followed) in every command."""

import re
import shlex

import numpy as np
import pytest

from gearctl.cli import main
from gearctl.cli.parser import (
    DESCRIPTIONS,
    EPILOG,
    UsageError,
    build_parser,
    interval,
    sampled_values,
    sweep_values,
)

COMMANDS = sorted(DESCRIPTIONS)


def _help(capsys, *argv):
    with pytest.raises(SystemExit) as info:
        main([*argv, "--help"])
    assert info.value.code == 0
    return capsys.readouterr().out


def _examples():
    """The example commands of the epilog, continuation lines joined, comments dropped."""
    lines, out = EPILOG.split("ranges (")[0].splitlines(), []
    for line in lines:
        line = line.split("  #")[0].strip()
        if out and out[-1].endswith("\\"):
            out[-1] = out[-1][:-1].strip() + " " + line
        elif line.startswith("gearctl "):
            out.append(line)
    return out


def test_top_level_help_has_examples_and_the_range_syntax(capsys):
    text = _help(capsys)
    assert "examples (built-in models" in text and "ranges (one syntax in every command)" in text
    assert "START:STOP:COUNT  COUNT values from START to STOP, both ends included" in text
    assert "START:STOP        an interval, followed from START" in text
    assert "--values=-1:2:31" in text
    # the command list keeps its one-line summaries
    assert "    orbit        periodic orbit (stable or not) by shooting or collocation," in text
    assert "    sweep        bifurcation diagram / frequency response: sweep a parameter" in text


def test_every_example_parses_on_a_built_in_model():
    examples = _examples()
    assert len(examples) >= 6
    names = {"wang2017", "zajicek2017"}
    for example in examples:
        argv = shlex.split(example)[1:]
        args = build_parser().parse_args(argv)  # raises UsageError on a malformed example
        assert args.command and args.model in names, example


def test_the_orbit_examples_run_as_written(capsys):
    ran = [e for e in _examples() if e.startswith("gearctl orbit")]
    assert len(ran) == 3
    for example in ran:
        assert main(shlex.split(example)[1:] + ["--json"]) == 0, example
        capsys.readouterr()


@pytest.mark.parametrize("command", COMMANDS)
def test_each_command_help_opens_with_what_it_computes(capsys, command):
    text = _help(capsys, command)
    usage, _, rest = text.partition("\n\n")
    assert usage.startswith(f"usage: gearctl {command}")
    first = DESCRIPTIONS[command]
    assert rest.startswith(first.splitlines()[0]), rest[:200]
    assert first in text  # the paragraph as written (raw: its line breaks kept)
    assert len(first.split()) >= 30  # a paragraph, not a one-liner


def test_descriptions_cite_the_papers_by_author_and_year():
    assert "Zajicek & Dupal 2017" in DESCRIPTIONS["stability"]
    assert "Zajicek & Dupal 2017" in DESCRIPTIONS["steady"]
    assert "Wang et al. 2017" in DESCRIPTIONS["control"]
    assert "Keller 1977" in DESCRIPTIONS["continue"]
    # users know papers, not the internal "seed 000" names (--seed is the noise's seed)
    assert not re.search(r"seed\s*\d", " ".join(DESCRIPTIONS.values()) + EPILOG)


def test_sampled_values_forms():
    assert sampled_values("0.5:2.5:201") == np.linspace(0.5, 2.5, 201).tolist()
    assert sampled_values("-1:2:4") == [-1.0, 0.0, 1.0, 2.0]
    assert sampled_values("2:1:3") == [2.0, 1.5, 1.0]  # downwards, as linspace
    assert sampled_values("1.2") == [1.2] and sampled_values("1,-2.5") == [1.0, -2.5]
    assert sweep_values is sampled_values  # the old name, one function


def test_interval_form():
    assert interval("2.5:0.5") == (2.5, 0.5) and interval("-1:2") == (-1.0, 2.0)


@pytest.mark.parametrize(
    "argv, attr, value",
    [
        (["sweep", "wang2017", "--param", "eps", "--values", "-1:2:4"], "values", [-1, 0, 1, 2]),
        (["sweep", "wang2017", "--param", "eps", "--values=-1:2:4"], "values", [-1, 0, 1, 2]),
        (["sweep", "wang2017", "--param", "eps", "--values", "-1,2"], "values", [-1, 2]),
        (
            [
                "sweep",
                "wang2017",
                "--param",
                "Omega",
                "--values",
                "1:2:3",
                "--poincare-at",
                "1:2:3",
            ],
            "poincare_at",
            [1, 1.5, 2],
        ),
        (
            ["sweep", "wang2017", "--param", "Omega", "--values", "1:2:3", "--poincare-at", "1.5"],
            "poincare_at",
            [1.5],
        ),
        (["continue", "wang2017", "--param", "eps", "--values", "-1:2"], "values", (-1, 2)),
        (["continue", "wang2017", "--param", "eps", "--values=-1:2"], "values", (-1, 2)),
        (
            ["continue", "wang2017", "--param", "eps", "--values", "1:2", "--values2", "-1:1:3"],
            "values2",
            [-1, 0, 1],
        ),
        (
            [
                *("stability", "zajicek2017", "--param", "Omega", "--values", "-1:1:3"),
                *("--param2", "kappa", "--values2", "-0.5,0"),
            ],
            "values2",
            [-0.5, 0],
        ),
        (["simulate", "wang2017", "--x0", "-0.5,0"], "x0", [-0.5, 0]),
        (["simulate", "wang2017", "--x0", "-1e-3,0"], "x0", [-1e-3, 0]),
        (["orbit", "wang2017", "--guess", "-0.5,0"], "guess", [-0.5, 0]),
        (["sweep", "wang2017", "--param", "x", "--values", "1", "--x0", "-1,0"], "x0", [[-1, 0]]),
    ],
)
def test_negative_starts_are_values(argv, attr, value):
    args = build_parser().parse_args(argv)
    got = getattr(args, attr)
    assert np.allclose(got, value) and type(got) is type(value), (got, value)


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["sweep", "wang2017", "--param", "Omega", "--values", "1:2"],
            "--values: expected START:STOP:COUNT (e.g. 0.5:2.5:201) or V1,V2,..., got '1:2'; "
            "START:STOP is an interval, which only 'continue --values' follows",
        ),
        (
            ["continue", "wang2017", "--param", "Omega", "--values", "1:2:3"],
            "--values: expected START:STOP (e.g. 2.5:0.5), got '1:2:3'; continuation follows "
            "the branch, it takes no COUNT",
        ),
        (
            ["sweep", "wang2017", "--param", "Omega", "--values", "1:2:3", "--poincare-at", "a"],
            "--poincare-at: expected comma-separated numbers",
        ),
        (["sweep", "wang2017", "--param", "Omega", "--values", "1:2:0"], "COUNT must be"),
        (["continue", "wang2017", "--param", "Omega", "--values", "1:1"], "must differ"),
        (["simulate", "wang2017", "-x"], "unrecognized arguments: -x"),
    ],
)
def test_range_errors_say_which_form(capsys, argv, message):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith("error: ")
    assert message in err, err


def test_an_option_still_needs_its_value():
    with pytest.raises(UsageError, match="--x0: expected one argument"):
        build_parser().parse_args(["simulate", "wang2017", "--x0"])


@pytest.mark.parametrize("command", ["sweep", "stability", "continue"])
def test_option_help_explains_the_forms(capsys, command):
    text = " ".join(_help(capsys, command).split())
    if command == "continue":
        assert "--values START:STOP the interval followed" in text
        assert "--values -1:2 or --values=-1:2" in text
        assert "--values2 START:STOP:COUNT" in text
    assert "START:STOP:COUNT (COUNT values, both ends included) or V1,V2,..." in text
