"""Headless Chromium for the page tests: Debian's package, never a downloaded browser.

``CHROMIUM`` and ``FLAGS`` drive it from the command line (tests/test_report.py);
:func:`browser_context` drives it through its DevTools protocol with the Python
``playwright`` package pointed at that executable (tests/test_view.py).
"""

import shutil
from contextlib import contextmanager

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
NO_CHROMIUM = "headless Chromium not installed (Debian: chromium)"


def playwright_missing() -> str | None:
    """Why the playwright-driven tests cannot run, or None."""
    if CHROMIUM is None:
        return NO_CHROMIUM
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "the playwright package is not installed (pip install -e '.[test]')"
    return None


@contextmanager
def browser_context(user_data_dir, width: int = 1000, height: int = 700):
    """A persistent Chromium context (its own ``--user-data-dir``) with FLAGS."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(user_data_dir), executable_path=CHROMIUM, headless=True,
            args=[f for f in FLAGS if f != "--headless"],
            viewport={"width": width, "height": height})
        try:
            yield ctx
        finally:
            ctx.close()
