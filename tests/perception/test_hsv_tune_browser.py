"""``ballcatch hsv-tune`` driven in headless Chromium (selenium + Debian's chromedriver):
a slider changes the served mask, Save writes the preset."""

import json
import subprocess
import sys
import time
import urllib.request

import cv2
import numpy as np
import pytest

from ballcatch.perception.color import ColorDetector
from ballcatch.perception.hsv import HSVRange

pytestmark = pytest.mark.browser


@pytest.fixture
def server(kinect, tmp_path):
    frame = tmp_path / "frame.png"
    f = kinect.render(np.array([0.2, 2.0, 1.0]), np.random.default_rng(0))
    cv2.imwrite(str(frame), f.bgr)
    preset = tmp_path / "preset.json"
    proc = subprocess.Popen([sys.executable, "-m", "ballcatch", "hsv-tune", str(frame),
                             "--port", "0", "--preset-out", str(preset)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert "http://127.0.0.1:" in line, (line, proc.stderr.read() if proc.poll() else "")
        url = line.split("at ", 1)[1].split(" ", 1)[0]
        yield url, f.bgr, preset
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.fixture
def browser(tmp_path):
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
              "--disable-background-networking", "--disable-component-update", "--disable-sync",
              "--disable-dev-shm-usage", f"--user-data-dir={tmp_path / 'chromium-profile'}"):
        opts.add_argument(a)
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        yield driver
    finally:
        driver.quit()


def wait_for(predicate, timeout=20.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError("timed out waiting for the page")


def fetch_png(url):
    with urllib.request.urlopen(url, timeout=10) as r:
        return cv2.imdecode(np.frombuffer(r.read(), np.uint8), cv2.IMREAD_UNCHANGED)


def test_slider_changes_mask_and_save_writes_preset(server, browser):
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    url, bgr, preset = server
    browser.get(url)
    wait_for(lambda: browser.find_element(By.TAG_NAME, "body").get_attribute("data-seq"))
    count0 = int(wait_for(lambda: browser.find_element(By.ID, "count").text.strip("?")))
    src0 = browser.find_element(By.ID, "mask").get_attribute("src")
    mask0 = fetch_png(src0)
    assert count0 == int(np.count_nonzero(mask0)) > 50  # the ball is in the initial mask

    # V low to its maximum: only V = 255 pixels remain
    browser.find_element(By.ID, "v1").send_keys(Keys.END)
    wait_for(lambda: browser.find_element(By.ID, "v1_out").text == "255")
    wait_for(lambda: browser.find_element(By.ID, "mask").get_attribute("src") != src0)
    src1 = browser.find_element(By.ID, "mask").get_attribute("src")
    count1 = int(wait_for(lambda: (t := browser.find_element(By.ID, "count").text) != str(count0)
                          and t))
    mask1 = fetch_png(src1)
    assert count1 < count0 and not np.array_equal(mask0, mask1)
    # the served mask is the colour detector's mask for the slider values
    expected = ColorDetector(hsv=HSVRange(50, 160, 91, 190, 255, 255)).mask(bgr)
    assert np.array_equal(mask1, expected)

    browser.find_element(By.ID, "save").click()
    wait_for(lambda: browser.find_element(By.ID, "status").text.startswith("saved"))
    saved = json.loads(preset.read_text())
    assert saved["h"] == [50, 160] and saved["s"] == [91, 190] and saved["v"] == [255, 255]
