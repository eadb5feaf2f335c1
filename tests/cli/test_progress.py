import io

from pardem.cli.progress import Progress, format_duration


def test_batch_mode_prints_plain_lines_with_the_figures():
    out = io.StringIO()
    progress = Progress(1000, stream=out, interactive=False)
    progress.update(250, 0.0025, contacts=12, failures=0, force=True)
    progress.finish(1000, 0.01, contacts=40, failures=1)
    lines = out.getvalue().splitlines()
    assert len(lines) == 2 and "\r" not in out.getvalue()
    assert lines[0].startswith("[ 25.0%] t = 0.0025 s  step 250/1000")
    assert "contacts 12" in lines[0] and "solver failures 0" in lines[0]
    assert lines[1].startswith("[100.0%]") and "solver failures 1" in lines[1]


def test_terminal_mode_redraws_one_line():
    out = io.StringIO()
    progress = Progress(10, stream=out, interactive=True)
    progress.update(5, 0.5, 0, 0, force=True)
    progress.finish(10, 1.0, 0, 0)
    text = out.getvalue()
    assert text.count("\r") == 2 and text.endswith("\n") and text.count("\n") == 1


def test_durations():
    assert format_duration(3725) == "1:02:05"
    assert format_duration(float("inf")) == "--:--:--"
