"""scripts/bench's page: REPORT.md's tables and charts and a frame per study, self-contained."""
import re
import sys

from conftest import ROOT

sys.path.insert(0, str(ROOT / "bench"))
from report_page import write_report_page  # noqa: E402


def test_the_report_page_has_the_tables_charts_and_frames_and_fetches_nothing(tmp_path):
    md = "# Report\n\n## Table 2\n\n| method | gain |\n|---|---|\n| bf-sl1 | 1.000 |\n| coh-sl3 | 0.510 |\n\n" \
         "![scaling](charts/scaling-image.png)\n"
    path = write_report_page(str(tmp_path), md, [("fireball", "frames/fireball/frame_0004.png", "fireball, frame 5 of 10")])
    page = open(path, encoding="utf-8").read()
    assert "<table>" in page and "<td>coh-sl3</td>" in page and "<td>0.510</td>" in page
    assert '<img alt="scaling" src="charts/scaling-image.png"' in page or 'src="charts/scaling-image.png"' in page
    assert 'src="frames/fireball/frame_0004.png"' in page and "fireball, frame 5 of 10" in page
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page)  # nothing from the network
    assert "<style>" in page and not (tmp_path / "REPORT.html.partial").exists()
