"""Headless Chromium (Debian's package) driven by Playwright, for the browser tests.

Playwright's own browser download is not used: the tests launch the system Chromium through
its executable path. Without it the browser tests are skipped with the reason, except under
CI (``CI=true``), where ``.ci/run`` installs it and a missing browser is an error
(:func:`needs.unavailable`).
"""

from __future__ import annotations

import shutil
from collections.abc import Iterator
from typing import Any

import pytest
from needs import unavailable

CHROMIUM_ARGS = [
    "--headless=new",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


def chromium_path() -> str | None:
    for name in ("chromium", "chromium-browser"):
        found = shutil.which(name)
        if found:
            return found
    return None


class UnhurriedBrowser:
    """A Playwright browser whose pages have no time limits of their own.

    Playwright gives every action and wait 30 s by default, which a heavily loaded machine
    can exceed; the test's own limit (pytest-timeout, ``pyproject.toml``) bounds them instead.
    """

    def __init__(self, browser: Any) -> None:
        self._browser = browser

    def new_page(self, **options: Any) -> Any:
        page = self._browser.new_page(**options)
        page.set_default_timeout(0)  # 0: no limit
        page.set_default_navigation_timeout(0)
        return page

    def __getattr__(self, name: str) -> Any:
        return getattr(self._browser, name)


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    path = chromium_path()
    if path is None:
        unavailable("Chromium is not installed", "apt-get install chromium (.ci/run does)")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=path, args=CHROMIUM_ARGS, timeout=0)
        yield UnhurriedBrowser(b)
        b.close()
