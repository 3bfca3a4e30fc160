"""Headless Debian Chromium driven by Selenium, for the dashboard's browser tests and benchmark.

Never downloads a browser or a driver: it uses ``/usr/bin/chromium`` and
``/usr/bin/chromedriver`` (Debian's ``chromium`` and ``chromium-driver``) or the same names
on ``PATH``; `available` says why not when they (or Selenium) are missing.
"""

from __future__ import annotations

import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path

FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-dev-shm-usage",
)


def _find(*names: str) -> str | None:
    for n in names:
        p = n if Path(n).is_absolute() and Path(n).is_file() else shutil.which(n)
        if p:
            return p
    return None


def binaries() -> tuple[str | None, str | None]:
    """Paths of chromium and chromedriver (None where missing)."""
    return _find("/usr/bin/chromium", "chromium", "chromium-browser"), _find("/usr/bin/chromedriver", "chromedriver")


def available() -> str | None:
    """None when a headless browser can be driven here, else the reason it cannot."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install 'flocke[test]')"
    browser, driver = binaries()
    if browser is None or driver is None:
        return "Debian chromium / chromium-driver not installed (scripts/install-system-deps.sh)"
    return None


@contextmanager
def chromium(width: int = 1400, height: int = 1000):
    """A Selenium WebDriver on a fresh headless Chromium profile; quits it on exit.

    Args:
        width, height: window size in CSS pixels (also the screenshot size).
    """
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    browser, driver = binaries()
    if browser is None or driver is None:
        raise RuntimeError(available() or "no browser")
    opts = webdriver.ChromeOptions()
    opts.binary_location = browser
    for flag in FLAGS:
        opts.add_argument(flag)
    opts.add_argument(f"--window-size={width},{height}")
    with tempfile.TemporaryDirectory(prefix="flocke-chromium-") as profile:
        opts.add_argument(f"--user-data-dir={profile}")
        d = webdriver.Chrome(options=opts, service=Service(executable_path=driver))
        try:
            d.set_page_load_timeout(60)
            yield d
        finally:
            d.quit()
