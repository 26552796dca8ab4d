"""Progress and step times as a person sees them: a line at each tenth off a terminal, a redrawn bar on one."""

from __future__ import annotations

import io

from synergrasp.progress import Console, format_duration


def test_off_a_terminal_a_line_is_printed_at_each_tenth():
    lines: list[str] = []
    console = Console(write=lines.append)
    with console.progress("grasps", 20) as bar:
        for _ in range(20):
            bar.update()
    assert [line.split()[1] for line in lines] == ["5"] + [str(10 * k) for k in range(1, 11)]  # each tenth reached
    assert lines[5].startswith("  grasps:  50 % (10/20, ")


def test_the_time_left_and_a_note_follow_the_counts_on_and_off_a_terminal():
    lines, stream = [], io.StringIO()
    for console in (Console(write=lines.append), Console(stream, terminal=True)):
        with console.progress("objects", 4) as bar:
            bar.note = "12.5 grasps/s"
            bar.update(2)
    assert lines[0].startswith("  objects:  50 % (2/4, ") and lines[0].endswith(" left, 12.5 grasps/s)")
    drawn = stream.getvalue().split("\r")[-1].rstrip()
    assert drawn.startswith(f"objects [{'#' * 15}{' ' * 15}] 2/4 ") and drawn.endswith(" left, 12.5 grasps/s")


def test_the_callback_form_sets_the_total_and_never_passes_it():
    lines: list[str] = []
    with Console(write=lines.append).progress("mixtures") as bar:
        bar(3, 4)
        bar(9, 4)
    assert bar.done == 4 and bar.total == 4
    assert [line.split()[1] for line in lines] == ["75", "100"]


def test_on_a_terminal_the_bar_is_redrawn_in_place_and_ends_with_a_newline():
    stream = io.StringIO()
    with Console(stream, terminal=True).progress("validate", 4) as bar:
        for _ in range(4):
            bar.update()
    text = stream.getvalue()
    assert text.startswith("\rvalidate [") and text.endswith("\n") and text.count("\n") == 1
    assert text.rstrip().split("\r")[-1].startswith(f"validate [{'#' * 30}] 4/4")


def test_nothing_is_printed_before_the_first_item_is_done():
    lines: list[str] = []
    with Console(write=lines.append).progress("exact checks", 100):
        pass
    assert lines == []


def test_quiet_prints_nothing_but_still_times_the_steps():
    stream = io.StringIO()
    console = Console(stream, quiet=True, terminal=True)
    with console.step("map"):
        with console.progress("placements", 2) as bar:
            bar.update(2)
    console("hello")
    assert stream.getvalue() == ""
    assert [name for name, _ in console.steps] == ["map"] and console.steps[0][1] >= 0
    assert console.step_table()[-1].split()[0] == "total"


def test_durations_read_as_seconds_then_minutes():
    assert format_duration(42.4) == "42 s"
    assert format_duration(185) == "3 min 05 s"
    assert format_duration(-1) == "0 s"
