"""The plain renderer (hybridroute.cli.render_plain) against rich itself, the implementation it
reproduces: the same blocks drawn by rich on a colourless console of the same width must give
the same characters, for the shipped specs' simulation summaries and for generated text; and
rich draws whatever the plain renderer declines."""

from __future__ import annotations

import io
import random

import pytest
from conftest import reduced, shipped_specs
from rich.console import Console

from hybridroute.analysis.simulate import simulate
from hybridroute.cli import render_plain, render_simulate
from hybridroute.cli.render_plain import Grid, Lines, Table
from hybridroute.numeric.compile import compiled_model


def drawn_by_rich(blocks, width: int, monkeypatch) -> str:
    buffer = io.StringIO()
    with monkeypatch.context() as m:
        m.setattr(render_simulate, "console", lambda stderr=False: Console(file=buffer, width=width, highlight=False))
        render_simulate.print_rich(blocks)
    return buffer.getvalue()


@pytest.mark.parametrize("spec", shipped_specs(), ids=lambda p: p.stem)
def test_simulation_summaries_are_what_rich_draws(spec, monkeypatch):
    result = simulate(compiled_model(reduced(spec)))
    blocks = render_simulate.simulation_blocks(result, solve_hint="hybridroute family x.yaml --solve xi")
    for width in (200, 120, 100, 80, 60, 40):  # narrower than the panel: declined, rich folds it
        ours = render_plain.render(blocks, width)
        if ours is not None:
            assert ours == drawn_by_rich(blocks, width, monkeypatch), width
    # the widths of a log (LOG_WIDTH) and of a wide terminal's COLUMNS are drawn here, not by rich,
    # unless the summary's panel itself is wider (a long s- row: six coordinates of slip_hzd_tail),
    # which rich folds: a panel is its two columns, their gap of 2, and a border and padding of 2 each side
    grid = next(b for b in blocks if isinstance(b, render_plain.Grid))
    panel = max(len(k) for k, _ in grid.rows) + 2 + max(len(v) for _, v in grid.rows) + 4
    for width in (120, 200):
        assert (render_plain.render(blocks, width) is not None) == (panel <= width), (width, panel)


#: characters that exercise the rules: spaces to break at, runs to fold, rich's one-cell Latin and
#: Greek, a no-break space (whitespace to Python's regex, as to rich's), a pipe and brackets
ALPHABET = "abcxyz     -.,()|=*§θΦé\u00a0"


def _words(rng: random.Random) -> str:
    return " ".join("".join(rng.choice(ALPHABET) for _ in range(rng.randint(0, 30)))
                    for _ in range(rng.randint(0, 10)))


def _block(rng: random.Random):
    kind = rng.randrange(4)
    if kind == 0:
        return Lines(tuple((_words(rng) + rng.choice(["", "\n", "\n\n"]), rng.choice(["", "bold"]))
                           for _ in range(rng.randint(1, 3))), soft_wrap=rng.random() < 0.2)
    if kind == 1:
        return Grid(_words(rng)[:40], tuple((_words(rng)[:30], _words(rng)[:40]) for _ in range(rng.randint(1, 5))))
    if kind == 2:
        return Table(_words(rng), (("lambda (DP)", "left"), ("|lambda|", "right")),
                     tuple((_words(rng)[:30], _words(rng)[:20]) for _ in range(rng.randint(1, 4))))
    return Lines(((f"wrote {_words(rng)}", ""),), markup=True)


def test_generated_blocks_are_what_rich_draws(monkeypatch):
    rng = random.Random(20261215)  # fixed: the same cases on every run
    compared = declined = 0
    for _ in range(1500):
        block, width = _block(rng), rng.randint(10, 130)
        ours = render_plain.render([block], width)
        if ours is None:
            declined += 1
            continue
        compared += 1
        assert ours == drawn_by_rich([block], width, monkeypatch), (block, width)
    # most cases are drawn (wrapping, folding, centring and padding were all compared) and some declined
    assert compared > 1000 and declined > 50


@pytest.mark.parametrize("block", [
    Lines((("a [bold]tag[/bold]", ""),), markup=True),  # markup: rich would style it
    Lines((("wrote :smile:", ""),), markup=True),  # an emoji code
    Lines((("≥ 2", ""),)),  # a character whose width rich looks up in its tables
    Grid("t", (("key", "x" * 200),)),  # wider than the console: rich folds the cell
    Grid("a [red]title", (("k", "v"),)),
    Table("t", (("a", "left"),), ()),  # no rows
])
def test_what_the_plain_renderer_leaves_to_rich(block):
    assert render_plain.render([block], 120) is None


class _Stream(io.StringIO):
    def __init__(self, tty: bool, encoding: str = "utf-8") -> None:
        super().__init__()
        self._tty, self._encoding = tty, encoding

    def isatty(self) -> bool:
        return self._tty

    @property
    def encoding(self) -> str:  # type: ignore[override]
        return self._encoding


def test_rich_draws_on_terminals_forced_colours_and_other_encodings(monkeypatch):
    for name in ("FORCE_COLOR", "TTY_COMPATIBLE", "COLUMNS"):
        monkeypatch.delenv(name, raising=False)
    assert render_plain.plain_width(_Stream(tty=False), 120) == 120
    assert render_plain.plain_width(_Stream(tty=True), 120) is None
    assert render_plain.plain_width(_Stream(tty=False, encoding="ascii"), 120) is None
    assert render_plain.plain_width(_Stream(tty=False), None) is None
    monkeypatch.setenv("FORCE_COLOR", "1")
    assert render_plain.plain_width(_Stream(tty=False), 120) is None
    monkeypatch.delenv("FORCE_COLOR")
    monkeypatch.setenv("TTY_COMPATIBLE", "1")
    assert render_plain.plain_width(_Stream(tty=False), 120) is None
    # and rich indeed writes colours there, which the plain text could not reproduce
    assert "\x1b[" in _rich_with_env()


def _rich_with_env() -> str:
    buffer = io.StringIO()
    Console(file=buffer, width=40).print("x", style="bold")
    return buffer.getvalue()
