"""Progress lines for logs without a terminal."""

from __future__ import annotations

import io

from harness.cli.progress import ProgressLines, clock, progress_line
from harness.runner.run import Progress


def _progress(**changes: object) -> Progress:
    fields: dict = {
        "policy": "antipodal",
        "scene_id": "isolated/0011",
        "scene_causes": ("success",),
        "done_jobs": 12,
        "total_jobs": 75,
        "attempts": 12,
        "successes": 8,
        "causes": {"success": 8, "no_grasp": 3, "slipped": 1},
        "elapsed_s": 32.0,
        "remaining_jobs": 63,
        "run_jobs_done": 12,
    }
    fields.update(changes)
    return Progress(**fields)


def test_line_names_job_scene_causes_and_eta() -> None:
    assert progress_line(_progress()) == (
        "[12/75] antipodal isolated/0011: success | 8/12 succeeded (success 8, no_grasp 3, slipped 1) | "
        "elapsed 0:32, ETA 2:48"
    )


def test_rare_causes_are_summed_and_eta_unknown_before_a_job() -> None:
    causes = {"success": 5, "missed": 4, "slipped": 3, "dropped": 2, "unreachable": 1, "no_grasp": 1}
    line = progress_line(_progress(causes=causes, run_jobs_done=0))
    assert "(success 5, missed 4, slipped 3, dropped 2, other 2)" in line and line.endswith("ETA ?")


def test_lines_are_written_and_flushed_one_per_job() -> None:
    stream = io.StringIO()
    with ProgressLines(stream) as show:
        show(_progress())
        show(_progress(done_jobs=13))
    assert stream.getvalue().count("\n") == 2 and stream.getvalue().splitlines()[1].startswith("[13/75]")


def test_clock() -> None:
    assert (clock(0), clock(59.6), clock(61), clock(3723)) == ("0:00", "1:00", "1:01", "1:02:03")
