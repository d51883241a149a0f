"""report.html: one self-contained page (figures, tables, the paper's numbers, a video with its
sound), opened in a real headless Chromium (Debian's package, installed by `make sysdeps`)."""

import re
import shutil
import subprocess

import numpy as np
import pytest

from dexdrummer.report import ReportError, write_report
from tests.test_report_figures import _cfg, _run

CHROMIUM = ("chromium", "chromium-browser")

# Injected into a copy of the page: marks <body> once every image has decoded and the video's
# metadata is read (readyState >= 1, a duration), so --dump-dom shows whether the browser could.
READY_SCRIPT = """<script>
function dexdrummerCheck() {
  const images = Array.from(document.images), video = document.querySelector("video");
  if (images.length && images.every(i => i.complete && i.naturalWidth > 0) && video && video.readyState >= 1
      && video.duration > 0) {
    document.body.dataset.mediaReady = images.length + " images, video " + video.duration.toFixed(1) + " s";
  } else {
    setTimeout(dexdrummerCheck, 50);
  }
}
window.addEventListener("load", dexdrummerCheck);
</script>
"""


def _chromium() -> str:
    for name in CHROMIUM:
        if path := shutil.which(name):
            return path
    pytest.fail("no Chromium (chromium or chromium-browser) on PATH: run `make sysdeps` as root (it installs "
                "Debian's chromium) to open report.html in a headless browser")


def _tiny_video(path, seconds=1.0, fps=10):
    """A real performance-style video: H.264 frames through imageio's ffmpeg, as VideoRecorder
    writes them, and a tone as the AAC sound track, muxed by the project's own ``mux``."""
    import imageio.v2 as imageio

    from dexdrummer.performance.audio import SAMPLE_RATE, write_wav
    from dexdrummer.performance.video import VideoStats, mux

    silent = path.with_name(path.stem + ".silent.mp4")
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = imageio.get_writer(silent, format="FFMPEG", fps=fps, codec="libx264", pixelformat="yuv420p",
                                macro_block_size=8, ffmpeg_log_level="error")
    for i in range(int(seconds * fps)):
        frame = np.zeros((96, 128, 3), np.uint8)
        frame[:, : 8 + 12 * i] = (200, 120, 40)  # a bar that grows: frames that differ
        writer.append_data(frame)
    writer.close()
    t = np.arange(int(seconds * SAMPLE_RATE)) / SAMPLE_RATE
    wav = write_wav(path.with_suffix(".wav"), 0.3 * np.sin(2 * np.pi * 440 * t)[:, None].repeat(2, axis=1))
    return mux(VideoStats(path, silent, int(seconds * fps), fps, 128, 96, ("top",), 0.0, 0.0), wav)


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    """The arm-control ablation's three controls, the residual run's last evaluation with a video."""
    sweep = tmp_path_factory.mktemp("html") / "arm"
    for control, f1 in (("planner_only", 0.8), ("residual", 0.97), ("scratch", 0.5)):
        _run(sweep, f"c_{control}_0", _cfg("arm_control", 0, "ccccdddd", control=control), [0.3, f1])
    _tiny_video(sweep / "c_residual_0" / "eval" / "step_1000.mp4")
    write_report(sweep)
    return sweep / "report"


def test_the_page_is_self_contained_and_holds_the_papers_numbers(report):
    page = (report / "report.html").read_text()
    sources = re.findall(r'src="([^"]*)"', page)
    assert len(sources) == 3 and all(s.startswith(("data:image/png;base64,", "data:video/mp4;base64,"))
                                     for s in sources)  # two figures and the video, nothing outside the file
    assert "<td>arm control</td><td>scratch</td><td>F1</td><td class=\"num\">0.5</td>" in page
    assert "<code>c_residual_0/eval/step_1000.mp4</code>" in page and "with its sound" in page


def test_without_a_video_the_page_says_so(tmp_path):
    sweep = tmp_path / "novideo"
    _run(sweep, "c_0", _cfg("arm_control", 0, "ccccdddd", control="residual"), [0.9])
    write_report(sweep)
    page = (sweep / "report" / "report.html").read_text()
    assert "<video" not in page and "No video was recorded" in page
    with pytest.raises(ReportError, match="video=.*no_such.mp4: no such file"):
        write_report(sweep, video=tmp_path / "no_such.mp4")


def test_chromium_shows_the_tables_figures_and_video(report, tmp_path):
    import imageio.v2 as imageio

    chromium = _chromium()
    page = tmp_path / "checked.html"
    page.write_text((report / "report.html").read_text().replace("</body>", READY_SCRIPT + "</body>"))
    flags = [chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--window-size=1280,2000",
             "--virtual-time-budget=10000"]
    dom = subprocess.run([*flags, "--dump-dom", page.as_uri()], capture_output=True, text=True, timeout=120).stdout
    assert 'data-media-ready="2 images, video 1.0 s"' in dom, dom[:300] or "chromium printed no DOM"
    assert dom.count("<table>") == 2 and "The paper's numbers beside ours" in dom

    shot = tmp_path / "shot.png"
    subprocess.run([*flags, f"--screenshot={shot}", page.as_uri()], capture_output=True, timeout=120, check=True)
    pixels = imageio.imread(shot)[..., :3]
    assert pixels.shape[:2] == (2000, 1280)
    drawn = (pixels < 200).any(axis=2).mean()  # text, rules, figures and the video: not a white page
    assert drawn > 0.03 and pixels.std() > 20
