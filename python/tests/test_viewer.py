"""The viewer page in a real browser: Debian's chromium, headless, driven by selenium."""
import json
import shutil
import time

import pytest

from conftest import ROOT, run_cli

CHROMIUM, DRIVER = shutil.which("chromium"), shutil.which("chromedriver")


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """The flagship's viewer page, rendered small, open in headless chromium."""
    assert CHROMIUM and DRIVER, ("the browser test needs Debian's chromium and chromium-driver "
                                 "(scripts/setup installs them); they are missing, so the viewer is untested")
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError as e:
        pytest.fail(f"the browser test needs Debian's python3-selenium (scripts/setup installs it): {e}")
    out = tmp_path_factory.mktemp("viewer")
    stats = out / "stats.json"
    run_cli("render", ROOT / "studies" / "brain-spect-mr.json", "--size", "200x200", "--viewer", "--no-gif",
            "--stats", stats, "--out", out / "frames")
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1000,1000",
                "--allow-file-access-from-files"):
        options.add_argument(arg)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=options)
    driver.get((out / "frames" / "index.html").as_uri())
    yield driver, out
    driver.quit()


def frame(driver):
    return driver.execute_script("return window.tvcastViewer.frame")


def shown(driver):
    img = driver.find_element("id", "frame")
    return img.get_attribute("src").rsplit("/", 1)[-1], driver.find_element("id", "time").text


def wait_for(condition, seconds=5.0):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(0.05)
    return False


def test_the_page_loads_every_frame_with_no_console_error(page):
    driver, _ = page
    assert driver.title == "brain-spect-mr \u2014 tvcast viewer"
    assert driver.execute_script("return window.tvcastViewer.frames") == 12
    assert wait_for(lambda: driver.execute_script(
        "return Array.from(document.images).every(i => i.complete && i.naturalWidth === 200)"))
    errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "WARNING")]
    assert errors == [], errors
    # The colour bars and the settings (with --stats' timings) are on the page.
    text = driver.find_element("tag name", "body").text
    assert "spect (counts)" in text and "300" in text and "2800" in text
    assert "coh-sl3" in text and "pre-processing" in text


def test_play_advances_the_frame_and_pause_stops_it(page):
    driver, _ = page
    driver.execute_script("document.getElementById('slider').value = 0; "
                          "document.getElementById('slider').dispatchEvent(new Event('input'))")
    driver.find_element("id", "play").click()
    assert wait_for(lambda: frame(driver) >= 2), "playing did not advance the frame"
    driver.find_element("id", "play").click()
    stopped = frame(driver)
    time.sleep(0.6)  # more than two frames at 4 frames per second
    assert frame(driver) == stopped and not driver.execute_script("return window.tvcastViewer.playing")


def test_the_slider_seeks_to_the_frame_whose_time_it_shows(page):
    driver, out = page
    stats = json.loads((out / "stats.json").read_text())
    assert len(stats["frames"]) == 12
    side = json.loads((ROOT / "data" / "simulated" / "brain-spect.json").read_text())
    for k in (7, 3, 11):
        driver.execute_script(f"const s = document.getElementById('slider'); s.value = {k}; "
                              "s.dispatchEvent(new Event('input'))")
        src, label = shown(driver)
        assert src == f"frame_{k:04d}.png"
        assert label == f"frame {k + 1} of 12, t = {side['FrameTimesStart'][k]:.0f} s"


def test_arrow_keys_step(page):
    from selenium.webdriver.common.keys import Keys

    driver, _ = page
    driver.execute_script("const s = document.getElementById('slider'); s.value = 4; s.dispatchEvent(new Event('input'))")
    body = driver.find_element("tag name", "body")
    body.send_keys(Keys.ARROW_RIGHT)
    assert frame(driver) == 5 and shown(driver)[0] == "frame_0005.png"
    body.send_keys(Keys.ARROW_LEFT)
    body.send_keys(Keys.ARROW_LEFT)
    assert frame(driver) == 3
    driver.find_element("id", "next").click()
    assert frame(driver) == 4
