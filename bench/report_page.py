"""The benchmark report as one self-contained page: REPORT.md's tables and charts, and a frame of
each benched study (rendered by tvcast), with its style inline and nothing from the network."""
import html
import os

import markdown  # Debian's python3-markdown

STYLE = """
body { margin: 0; background: #fafafa; color: #1d1d1d; font: 15px/1.5 system-ui, sans-serif; }
main { max-width: 1100px; margin: 0 auto; padding: 24px; }
h1 { font-size: 26px; } h2 { margin-top: 36px; border-bottom: 1px solid #ddd; } h3 { margin-top: 24px; }
table { border-collapse: collapse; margin: 10px 0 18px; font-size: 13px; font-variant-numeric: tabular-nums; }
th, td { border: 1px solid #d6d6d6; padding: 3px 8px; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #efefef; }
img { max-width: 100%; height: auto; }
code { background: #eee; padding: 0 3px; border-radius: 3px; }
.frames { display: flex; flex-wrap: wrap; gap: 16px; }
.frames figure { margin: 0; width: 256px; }
.frames img { width: 256px; height: 256px; background: #000; border-radius: 4px; }
.frames figcaption { font-size: 13px; color: #555; }
"""


def frame_gallery(frames):
    """frames: [(study name, image path relative to the page, caption)]."""
    items = "".join('<figure><img src="%s" alt="%s"><figcaption>%s</figcaption></figure>' % (
        html.escape(src), html.escape(name), html.escape(caption)) for name, src, caption in frames)
    return '<h2 id="frames">A frame of each study</h2><div class="frames">%s</div>' % items


def write_report_page(out, markdown_text, frames, title="tvcast benchmark report"):
    """Writes out/REPORT.html beside REPORT.md; returns its path."""
    body = markdown.markdown(markdown_text, extensions=["tables", "fenced_code"], output_format="html5")
    # The frames after the report's opening paragraph (the machine and the command).
    cut = body.find("</p>")
    cut = cut + len("</p>") if cut >= 0 else 0
    body = body[:cut] + frame_gallery(frames) + body[cut:]
    page = ("<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>%s</title>\n"
            "<style>%s</style>\n</head>\n<body>\n<main>\n%s\n</main>\n</body>\n</html>\n") % (
        html.escape(title), STYLE, body)
    path = os.path.join(out, "REPORT.html")
    with open(path + ".partial", "w", encoding="utf-8") as f:
        f.write(page)
    os.replace(path + ".partial", path)
    return path
