"""A headless Chromium for looking at replay pages: the tests' browser, and screenshots.

It drives the Chromium the system's package manager installed (Debian: ``apt-get install
chromium chromium-driver``) through Selenium, pointed at that browser and driver so that nothing
is downloaded at run time. WebGL (the 3-D view) runs in software (SwiftShader).
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ballooncomp.core.errors import UserError

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
DRIVERS = ("chromedriver",)


def find_browser() -> tuple[str, str] | None:
    """The paths of a Chromium and its driver, or None where they are not installed."""
    browser = next((found for name in BROWSERS if (found := shutil.which(name))), None)
    driver = next((found for name in DRIVERS if (found := shutil.which(name))), None)
    try:
        import selenium  # noqa: F401
    except ImportError:
        return None
    return (browser, driver) if browser and driver else None


@contextmanager
def headless(width: int = 1400, height: int = 1000) -> Iterator[Any]:
    """A Selenium driver of headless Chromium that keeps the pages' console messages."""
    found = find_browser()
    if found is None:
        raise UserError(
            "no browser to drive: install Chromium and its driver (Debian: apt-get install "
            "chromium chromium-driver) and selenium (pip install selenium)"
        )
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    browser, driver_path = found
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for argument in (
        "--headless=new",
        "--no-sandbox",
        "--disable-dev-shm-usage",
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        f"--window-size={width},{height}",
    ):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    try:
        yield driver
    finally:
        driver.quit()


def open_page(driver: Any, page: Path, timeout: float = 30.0) -> None:
    """Open a replay page and wait until its script has drawn it."""
    from selenium.webdriver.support.ui import WebDriverWait

    driver.get(Path(page).resolve().as_uri())
    WebDriverWait(driver, timeout).until(
        lambda d: d.execute_script("return document.body.dataset.ready === 'true'")
    )


def screenshot(page: Path, png: Path, step: int | None = None) -> Path:
    """A screenshot of a replay page (at ``step``, default the last) as PNG, tall enough for
    its tables."""
    with headless(1400, 1350) as driver:
        open_page(driver, page)
        driver.execute_script(
            "const s = document.getElementById('step');"
            "window.replay.setStep(arguments[0] === null ? Number(s.max) : arguments[0]);",
            step,
        )
        driver.save_screenshot(str(png))
    return png
